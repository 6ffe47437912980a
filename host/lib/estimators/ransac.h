// Generic RANSAC (COLMAP's shape) with MSAC scoring, an adaptive number of
// trials and LO-RANSAC's local optimisation (least-squares refits on the
// inliers) of every new best model.
//
// An Estimator provides:
//   using X_t, Y_t, M_t;                       // data pair and model types
//   static constexpr int kMinNumSamples;       // minimal sample size
//   static std::vector<M_t> Estimate(const std::vector<X_t>&, const std::vector<Y_t>&);
//       // zero or more models from >= kMinNumSamples pairs (least squares when more)
//   static void Residuals(const std::vector<X_t>&, const std::vector<Y_t>&, const M_t&,
//                         std::vector<double>* residuals);  // >= 0, in max_error's units
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

namespace vsn {

struct RansacOptions {
  double max_error = 0.0;     // inlier threshold, in the estimator's residual units (must be > 0)
  double confidence = 0.999;  // probability of drawing one all-inlier sample, for the trial bound
  int min_trials = 20;        // at least this many samples
  int max_trials = 2000;      // at most this many samples
  uint64_t seed = 1;          // std::mt19937_64 seed: the same seed gives the same result
  bool refit = true;          // local optimisation of every new best model (refits on its inliers)
  int refit_passes = 4;       // refits per local optimisation (thresholds 3, 2, 1.5, 1 x max_error)
  // The data come in consecutive blocks of this many (one wand frame's
  // markers under one labelling) that are right or wrong together: a sample
  // is ceil(kMinNumSamples / sample_block) distinct blocks, taken whole, and
  // the trial bound counts blocks. With a 2-marker wand whose end labels are
  // unknown, half the blocks are wrong labellings: 4 blocks are all right
  // with probability 1/16, 8 separate correspondences only 1/256 (the
  // 2000-trial cap on every run). The data size must be a multiple.
  int sample_block = 1;
};

template <typename Estimator>
struct RansacReport {
  bool success = false;
  int num_trials = 0;
  int num_inliers = 0;
  std::vector<char> inlier_mask;  // per datum
  typename Estimator::M_t model{};
};

// Number of trials for an inlier ratio w and sample size s.
inline int RansacNumTrials(double w, int s, double confidence, int min_trials, int max_trials) {
  const double p = std::pow(w, s);
  if (p >= 1.0) return min_trials;
  if (p <= 0.0) return max_trials;
  // log1p: for a tiny p (few inliers, w^s ~ 1e-21), log(1 - p) rounds to 0
  // and the bound came out -inf, i.e. min_trials: RANSAC stopped after 20
  // samples on its first poor model
  const double log_miss = std::log1p(-p);
  if (!(log_miss < 0)) return max_trials;
  const double n = std::log(1.0 - confidence) / log_miss;
  if (!(n < max_trials)) return max_trials;
  return std::max(min_trials, static_cast<int>(std::ceil(n)));
}

template <typename Estimator>
RansacReport<Estimator> Ransac(const std::vector<typename Estimator::X_t>& X,
                               const std::vector<typename Estimator::Y_t>& Y,
                               const RansacOptions& opt) {
  using X_t = typename Estimator::X_t;
  using Y_t = typename Estimator::Y_t;
  using M_t = typename Estimator::M_t;
  constexpr int s = Estimator::kMinNumSamples;
  RansacReport<Estimator> rep;
  const int n = static_cast<int>(X.size());
  const int block = std::max(1, opt.sample_block);
  const int num_blocks = n / block;
  const int sample_blocks = (s + block - 1) / block;  // blocks per sample
  // (num_blocks >= sample_blocks implies n >= s)
  if (Y.size() != X.size() || !(opt.max_error > 0) || n % block != 0 || num_blocks < sample_blocks)
    return rep;

  const double t2 = opt.max_error * opt.max_error;
  // MSAC: sum of squared residuals truncated at the threshold (lower is better).
  std::vector<double> res;
  auto score = [&](const M_t& m, int* inliers) {
    Estimator::Residuals(X, Y, m, &res);
    double cost = 0;
    int k = 0;
    for (double r : res) {
      const double r2 = r * r;
      if (r2 < t2) {
        cost += r2;
        ++k;
      } else {
        cost += t2;
      }
    }
    *inliers = k;
    return cost;
  };

  auto mask_of = [&](const M_t& m, double thr2) {
    Estimator::Residuals(X, Y, m, &res);
    std::vector<char> mask(n);
    for (int i = 0; i < n; ++i) mask[i] = res[i] * res[i] < thr2;
    return mask;
  };
  // LO-RANSAC's local optimisation: least-squares refits on the inliers of a
  // shrinking threshold (3, 2, 1.5, 1 x max_error), each kept when it scores
  // better. Minimal-sample models are noisy (the 8-point on a narrow field of
  // view especially); the refit on every inlier is not.
  std::vector<X_t> xi;
  std::vector<Y_t> yi;
  auto local_opt = [&](M_t* model, double* cost, int* inliers) {
    static constexpr double kScale[] = {3.0, 2.0, 1.5, 1.0};
    for (int pass = 0; pass < opt.refit_passes; ++pass) {
      const double sc = kScale[std::min(pass, 3)];
      const std::vector<char> mask = mask_of(*model, t2 * sc * sc);
      xi.clear();
      yi.clear();
      for (int i = 0; i < n; ++i) {
        if (!mask[i]) continue;
        xi.push_back(X[i]);
        yi.push_back(Y[i]);
      }
      if (static_cast<int>(xi.size()) <= s) break;
      for (const M_t& m : Estimator::Estimate(xi, yi)) {
        int k = 0;
        const double c = score(m, &k);
        if (c < *cost) {
          *cost = c;
          *model = m;
          *inliers = k;
        }
      }
    }
  };

  std::mt19937_64 rng(opt.seed);
  std::vector<int> idx(num_blocks);
  for (int i = 0; i < num_blocks; ++i) idx[i] = i;
  std::vector<X_t> xs(sample_blocks * block);
  std::vector<Y_t> ys(sample_blocks * block);
  double best_cost = std::numeric_limits<double>::infinity();
  int best_inliers = 0;
  int trials_needed = opt.max_trials;
  int trial = 0;
  for (; trial < trials_needed && trial < opt.max_trials; ++trial) {
    // partial Fisher-Yates: the first sample_blocks entries of idx are the
    // sample's blocks
    for (int i = 0; i < sample_blocks; ++i) {
      std::uniform_int_distribution<int> pick(i, num_blocks - 1);
      std::swap(idx[i], idx[pick(rng)]);
      for (int j = 0; j < block; ++j) {
        xs[i * block + j] = X[idx[i] * block + j];
        ys[i * block + j] = Y[idx[i] * block + j];
      }
    }
    for (const M_t& m : Estimator::Estimate(xs, ys)) {
      int k = 0;
      double cost = score(m, &k);
      if (cost < best_cost) {
        M_t model = m;
        if (opt.refit && k > s) local_opt(&model, &cost, &k);
        best_cost = cost;
        best_inliers = k;
        rep.model = model;
        rep.success = true;
        trials_needed = RansacNumTrials(static_cast<double>(k) / n, sample_blocks, opt.confidence,
                                        opt.min_trials, opt.max_trials);
      }
    }
  }
  rep.num_trials = trial;
  if (!rep.success) return rep;
  rep.inlier_mask = mask_of(rep.model, t2);
  rep.num_inliers = best_inliers;
  return rep;
}

}  // namespace vsn
