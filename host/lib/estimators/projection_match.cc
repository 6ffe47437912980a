#include "host/lib/estimators/projection_match.h"

#include <limits>

namespace vsn {

namespace {

// Index of the nearest of `n` items by squared distance d2(i), and whether
// the runner-up is farther by at least margin2; -1 when n == 0.
template <typename Dist>
int NearestClear(int n, const Dist& d2, double margin2, double* best_d2, bool* clear) {
  int best = -1;
  double d1 = std::numeric_limits<double>::infinity();
  double d_second = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) {
    const double d = d2(i);
    if (d < d1) {
      d_second = d1;
      d1 = d;
      best = i;
    } else if (d < d_second) {
      d_second = d;
    }
  }
  *best_d2 = d1;
  *clear = d_second - d1 >= margin2;
  return best;
}

}  // namespace

std::vector<int> MatchProjections(const std::vector<Eigen::Vector2d>& projections,
                                  const std::vector<char>& valid,
                                  const std::vector<Eigen::Vector2d>& blobs,
                                  const ProjectionMatchOptions& options) {
  const int nm = static_cast<int>(projections.size());
  const int nb = static_cast<int>(blobs.size());
  const double gate2 = options.gate_px * options.gate_px;
  const double margin2 = options.margin_px * options.margin_px;
  std::vector<int> match(nm, -1);
  const double inf = std::numeric_limits<double>::infinity();
  for (int k = 0; k < nm; ++k) {
    if (!valid[k]) continue;
    double d1 = 0;
    bool clear = false;
    const int j = NearestClear(
        nb, [&](int i) { return (blobs[i] - projections[k]).squaredNorm(); }, margin2, &d1, &clear);
    if (j < 0 || d1 >= gate2 || !clear) continue;
    // The blob's own nearest marker must be k, as clearly.
    double e1 = 0;
    bool mutual_clear = false;
    const int back = NearestClear(
        nm, [&](int l) { return valid[l] ? (blobs[j] - projections[l]).squaredNorm() : inf; },
        margin2, &e1, &mutual_clear);
    if (back == k && mutual_clear) match[k] = j;
  }
  return match;
}

}  // namespace vsn
