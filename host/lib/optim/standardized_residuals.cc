#include "host/lib/optim/standardized_residuals.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "host/lib/optim/frame_fit.h"

namespace vsn {

std::vector<StandardizedResidual> StandardizeResiduals(const BundleState& state) {
  const size_t n = state.obs.size();
  std::vector<StandardizedResidual> out(n);
  // observations of each frame (active cameras only)
  std::vector<std::vector<int>> by_frame(state.frames.size());
  for (size_t i = 0; i < n; ++i) {
    const BundleObservation& o = state.obs[i];
    if (state.camera_active[o.camera] && state.frames[o.frame_index].active)
      by_frame[o.frame_index].push_back(static_cast<int>(i));
  }
  std::vector<Eigen::Matrix<double, 2, 5>> jac;
  std::vector<Eigen::Vector2d> res;
  std::vector<char> ok;
  std::vector<BundleObservation> fobs;
  for (size_t f = 0; f < state.frames.size(); ++f) {
    const std::vector<int>& idx = by_frame[f];
    if (idx.empty()) continue;
    const int p = FrameParameterCount(state.frames[f]);
    // A block with many observations: every one carries about the average
    // leverage p / (its scalars), and the exact value is not worth 5
    // projections per observation (wands seen by many cameras).
    int used = 0;
    for (int i : idx) used += state.obs[i].inlier ? 1 : 0;
    if (used >= 2 * p) {
      const double keep = 1.0 - double(p) / (2 * used);
      for (int i : idx) {
        const auto pred = Predict(state, state.obs[i]);
        if (!pred) continue;
        StandardizedResidual& s = out[i];
        s.valid = true;
        const Eigen::Vector2d r = state.obs[i].uv - *pred;
        const double scale = 1 / std::sqrt(state.obs[i].inlier ? keep : 2.0 - keep);
        s.dof = 2;
        s.z[0] = r.x() * scale;
        s.z[1] = r.y() * scale;
        s.d2 = s.z[0] * s.z[0] + s.z[1] * s.z[1];
      }
      continue;
    }
    fobs.clear();
    for (int i : idx) fobs.push_back(state.obs[i]);
    FrameResiduals(state, state.frames[f], fobs, &res, &jac, &ok);
    // information of the block from its used observations (a point's
    // unused columns padded with a unit diagonal: fixed-size algebra)
    Eigen::Matrix<double, 5, 5> N = Eigen::Matrix<double, 5, 5>::Zero();
    for (size_t j = 0; j < idx.size(); ++j)
      if (ok[j] && state.obs[idx[j]].inlier) N += jac[j].transpose() * jac[j];
    for (int k = p; k < 5; ++k) N(k, k) = 1;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 5, 5>> es(N);
    const double top = es.eigenvalues().maxCoeff();
    const bool invertible = top > 0 && es.eigenvalues().minCoeff() > 1e-12 * top;
    Eigen::Matrix<double, 5, 5> Ninv = Eigen::Matrix<double, 5, 5>::Zero();
    if (invertible)
      Ninv = es.eigenvectors() * es.eigenvalues().cwiseInverse().asDiagonal() *
             es.eigenvectors().transpose();
    for (size_t j = 0; j < idx.size(); ++j) {
      if (!ok[j]) continue;
      StandardizedResidual& s = out[idx[j]];
      s.valid = true;
      const Eigen::Matrix2d H = jac[j] * Ninv * jac[j].transpose();
      // used: residual covariance I - H; not used: prediction error I + H
      const Eigen::Matrix2d V = state.obs[idx[j]].inlier
                                    ? Eigen::Matrix2d(Eigen::Matrix2d::Identity() - H)
                                    : Eigen::Matrix2d(Eigen::Matrix2d::Identity() + H);
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> ev(V);
      for (int k = 0; k < 2; ++k) {
        const double lambda = ev.eigenvalues()[k];
        if (!(lambda > 1e-3)) continue;  // a direction the block fits exactly
        const double zk = ev.eigenvectors().col(k).dot(res[j]) / std::sqrt(lambda);
        s.z[s.dof++] = zk;
        s.d2 += zk * zk;
      }
    }
  }
  return out;
}

double RobustSigmaOf(const std::vector<StandardizedResidual>& residuals) {
  std::vector<double> a;
  a.reserve(2 * residuals.size());
  for (const StandardizedResidual& s : residuals)
    for (int k = 0; k < s.dof; ++k) a.push_back(std::abs(s.z[k]));
  if (a.empty()) return 0;
  const size_t mid = a.size() / 2;
  std::nth_element(a.begin(), a.begin() + mid, a.end());
  return 1.4826 * a[mid];
}

}  // namespace vsn
