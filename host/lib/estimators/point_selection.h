// The paper's Algorithm 1: well-spread correspondences for a camera pair by
// k-means++ seeding. Each common observation is an augmented 4-D vector
// (u1, v1, u2, v2) of its pixels in both cameras; the first centre is drawn
// uniformly, every next one with probability proportional to its squared
// distance to the nearest centre chosen so far (D^2 sampling, drawn by a
// roulette wheel over the cumulative sums). The centres themselves, data
// points, are the selection. Seeded with std::mt19937_64: reproducible.
//
// Pre-sample (for speed, beyond the paper): the seeding costs O(n k) distance
// evaluations, 12 M for 40 000 common frames and k = 300. When n exceeds
// max_candidates_per_k * k, the seeding runs on a uniformly random subset of
// that many candidates (a partial Fisher-Yates shuffle from the same seeded
// generator, so still reproducible), which bounds the cost at
// O(max_candidates_per_k k^2) whatever n. A region holding a fraction p of
// the points keeps about p * max_candidates_per_k * k candidates on average:
// only regions sparser than n / (max_candidates_per_k k) points are left to
// chance. Inputs with no more points than the cap select exactly as before.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace vsn {

struct PointSelectionOptions {
  int k = 300;                    // number of points to select (all when there are fewer)
  uint64_t seed = 1;              // std::mt19937_64 seed
  int max_candidates_per_k = 20;  // pre-sample cap: at most this many * k candidates (<= 0: all)
};

// Indices into `x` of the selected points, in the order chosen; all indices
// (0..n-1) when n <= k. O(n k), or O(n + max_candidates_per_k k^2) with the
// pre-sample.
std::vector<int> SelectPointsKMeansPP(const std::vector<Eigen::Vector4d>& x,
                                      const PointSelectionOptions& opt);

// A uniformly random subset of the same size (the baseline), sorted.
std::vector<int> SelectPointsRandom(int n, const PointSelectionOptions& opt);

// Coverage of a selection: the mean distance (pixels in the 4-D space) from
// every point to its nearest selected point (lower = better spread).
double SelectionCoverage(const std::vector<Eigen::Vector4d>& x, const std::vector<int>& selected);

}  // namespace vsn
