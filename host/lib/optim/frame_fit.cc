#include "host/lib/optim/frame_fit.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>

namespace vsn {

int FrameParameterCount(const WandFrame& frame) {
  return frame.is_point ? 3 : 5;
}

WandFrame PerturbFrame(const WandFrame& frame, int k, double h) {
  WandFrame g = frame;
  if (k < 3) {
    g.point[k] += h;
  } else {
    const Eigen::Vector3d t1 = frame.dir.unitOrthogonal();
    const Eigen::Vector3d t = k == 3 ? t1 : Eigen::Vector3d(frame.dir.cross(t1));
    g.dir = (frame.dir + h * t).normalized();
  }
  return g;
}

int FrameResiduals(const BundleState& state, const WandFrame& frame,
                   const std::vector<BundleObservation>& obs, std::vector<Eigen::Vector2d>* errors,
                   std::vector<Eigen::Matrix<double, 2, 5>>* jacobians, std::vector<char>* ok) {
  const int p = FrameParameterCount(frame);
  const double scale = std::max(1.0, frame.point.norm());
  errors->assign(obs.size(), Eigen::Vector2d::Zero());
  jacobians->assign(obs.size(), Eigen::Matrix<double, 2, 5>::Zero());
  ok->assign(obs.size(), 0);
  auto predict = [&](const WandFrame& f, const BundleObservation& o) {
    const Eigen::Vector3d x =
        f.is_point ? f.point : Eigen::Vector3d(f.point + state.offsets[o.marker] * f.dir);
    return Project(state.cameras[o.camera], state.cam_from_ref[o.camera], x);
  };
  int n = 0;
  for (size_t j = 0; j < obs.size(); ++j) {
    const auto pred = predict(frame, obs[j]);
    if (!pred) continue;
    (*errors)[j] = obs[j].uv - *pred;
    bool good = true;
    for (int k = 0; k < p && good; ++k) {
      const double h = 1e-7 * (k < 3 ? scale : 1.0);
      const auto plus = predict(PerturbFrame(frame, k, h), obs[j]);
      good = plus.has_value();
      if (good) (*jacobians)[j].col(k) = (*plus - *pred) / h;
    }
    (*ok)[j] = good;
    n += good ? 1 : 0;
  }
  return n;
}

double FitFrame(const BundleState& state, const std::vector<BundleObservation>& obs,
                WandFrame* frame, int iterations) {
  const double inf = std::numeric_limits<double>::infinity();
  const int p = FrameParameterCount(*frame);
  if (2 * static_cast<int>(obs.size()) <= p) return inf;
  std::vector<Eigen::Vector2d> e;
  std::vector<Eigen::Matrix<double, 2, 5>> J;
  std::vector<char> ok;
  auto cost_of = [&](const WandFrame& f) {
    if (FrameResiduals(state, f, obs, &e, &J, &ok) != static_cast<int>(obs.size())) return inf;
    double c = 0;
    for (const Eigen::Vector2d& r : e) c += r.squaredNorm();
    return c;
  };
  double cost = cost_of(*frame);
  if (!std::isfinite(cost)) return inf;
  double lambda = 1e-6;
  for (int it = 0; it < iterations; ++it) {
    // fixed size: a point's unused columns are zero, their diagonal 1
    Eigen::Matrix<double, 5, 5> N = Eigen::Matrix<double, 5, 5>::Zero();
    Eigen::Matrix<double, 5, 1> g = Eigen::Matrix<double, 5, 1>::Zero();
    for (size_t j = 0; j < obs.size(); ++j) {
      N += J[j].transpose() * J[j];
      g += J[j].transpose() * e[j];
    }
    for (int k = p; k < 5; ++k) N(k, k) = 1;
    bool improved = false;
    for (int tries = 0; tries < 5 && !improved; ++tries) {
      Eigen::Matrix<double, 5, 5> A = N;
      A.diagonal() *= 1 + lambda;
      const Eigen::Matrix<double, 5, 1> step = A.ldlt().solve(g);
      if (!step.allFinite()) return inf;
      WandFrame f = *frame;
      for (int k = 0; k < 3; ++k) f.point[k] += step[k];
      if (p == 5) f = PerturbFrame(PerturbFrame(f, 3, step[3]), 4, step[4]);
      const double c = cost_of(f);
      if (c < cost) {
        improved = true;
        const bool tiny = cost - c < 1e-10 * (1 + cost);
        *frame = f;
        cost = c;
        lambda = std::max(lambda / 10, 1e-9);
        if (tiny) return cost;
      } else {
        lambda *= 100;
      }
    }
    if (!improved) break;
    // J and e hold the accepted frame's values (the last evaluation)
  }
  return cost;
}

}  // namespace vsn
