// Small robust statistics shared by the solver stages (one home for the
// median).
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

namespace vsn {

// The median of v taken as its middle element: for an even size the upper of
// the two middle values (0 when empty). Takes v by value (partially sorts it).
inline double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  return v[mid];
}

// The median of v averaging the two middle values for an even size (0 when
// empty).
inline double MedianAveraged(std::vector<double> v) {
  if (v.empty()) return 0;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  double m = v[mid];
  if (v.size() % 2 == 0)
    m = 0.5 * (m + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid)));
  return m;
}

}  // namespace vsn
