#include "host/lib/estimators/point_selection.h"

#include <algorithm>
#include <limits>
#include <numeric>
#include <random>

namespace vsn {

namespace {

// k-means++ seeding (D^2 sampling) of k of the n = x.size() > k points.
std::vector<int> SeedKMeansPP(const std::vector<Eigen::Vector4d>& x, int k, std::mt19937_64& rng) {
  const int n = static_cast<int>(x.size());
  std::vector<int> out;
  std::vector<double> d2(n, std::numeric_limits<double>::infinity());  // to the nearest centre
  std::vector<double> cum(n);
  std::vector<char> chosen(n, 0);
  int c = std::uniform_int_distribution<int>(0, n - 1)(rng);
  for (;;) {
    out.push_back(c);
    chosen[c] = 1;
    if (static_cast<int>(out.size()) == k) break;
    // update D^2 with the new centre and build the roulette wheel (a centre's
    // own D^2 is 0: chosen points have zero-width slots)
    const Eigen::Vector4d xc = x[c];
    for (int i = 0; i < n; ++i) d2[i] = std::min(d2[i], (x[i] - xc).squaredNorm());
    double total = 0;
    for (int i = 0; i < n; ++i) {
      total += d2[i];
      cum[i] = total;
    }
    if (!(total > 0)) {
      // every remaining point coincides with a centre: take them in order
      for (int i = 0; i < n && static_cast<int>(out.size()) < k; ++i)
        if (!chosen[i]) out.push_back(i), chosen[i] = 1;
      break;
    }
    const double r = std::uniform_real_distribution<double>(0.0, total)(rng);
    c = static_cast<int>(std::upper_bound(cum.begin(), cum.end(), r) - cum.begin());
    if (c >= n) c = n - 1;
    while (chosen[c]) --c;  // r on a zero-width slot: step back to a live one
  }
  return out;
}

}  // namespace

std::vector<int> SelectPointsKMeansPP(const std::vector<Eigen::Vector4d>& x,
                                      const PointSelectionOptions& opt) {
  const int n = static_cast<int>(x.size());
  std::vector<int> out;
  if (n <= opt.k) {
    out.resize(n);
    std::iota(out.begin(), out.end(), 0);
    return out;
  }
  if (opt.k <= 0) return out;
  std::mt19937_64 rng(opt.seed);
  const int64_t cap = static_cast<int64_t>(opt.max_candidates_per_k) * opt.k;
  if (opt.max_candidates_per_k <= 0 || n <= cap) return SeedKMeansPP(x, opt.k, rng);
  // pre-sample: a uniformly random subset of `cap` candidates (partial
  // Fisher-Yates), in index order, then the seeding on them
  std::vector<int> idx(n);
  std::iota(idx.begin(), idx.end(), 0);
  const int nc = static_cast<int>(cap);
  for (int i = 0; i < nc; ++i)
    std::swap(idx[i], idx[std::uniform_int_distribution<int>(i, n - 1)(rng)]);
  idx.resize(nc);
  std::sort(idx.begin(), idx.end());
  std::vector<Eigen::Vector4d> xc(nc);
  for (int i = 0; i < nc; ++i) xc[i] = x[idx[i]];
  out = SeedKMeansPP(xc, opt.k, rng);
  for (int& o : out) o = idx[o];
  return out;
}

std::vector<int> SelectPointsRandom(int n, const PointSelectionOptions& opt) {
  std::vector<int> idx(n);
  std::iota(idx.begin(), idx.end(), 0);
  if (n <= opt.k) return idx;
  std::mt19937_64 rng(opt.seed);
  for (int i = 0; i < opt.k; ++i)
    std::swap(idx[i], idx[std::uniform_int_distribution<int>(i, n - 1)(rng)]);
  idx.resize(std::max(0, opt.k));
  std::sort(idx.begin(), idx.end());
  return idx;
}

double SelectionCoverage(const std::vector<Eigen::Vector4d>& x, const std::vector<int>& selected) {
  if (x.empty() || selected.empty()) return 0.0;
  double sum = 0;
  for (const auto& p : x) {
    double best = std::numeric_limits<double>::infinity();
    for (int s : selected) best = std::min(best, (p - x[s]).squaredNorm());
    sum += std::sqrt(best);
  }
  return sum / x.size();
}

}  // namespace vsn
