#include "host/lib/calib/metrics.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>

namespace vsn {

ReprojectionStats ComputeReprojection(const BundleState& state) {
  const size_t m = state.cameras.size();
  ReprojectionStats s;
  s.per_camera.assign(m, 0);
  s.count.assign(m, 0);
  s.partial.assign(m, 0);
  double total = 0;
  for (const BundleObservation& o : state.obs) {
    if (!state.Used(o)) continue;
    const auto p = Predict(state, o);
    if (!p) continue;
    const double d2 = (*p - o.uv).squaredNorm();
    s.per_camera[o.camera] += d2;
    s.count[o.camera] += 1;
    if (o.partial) s.partial[o.camera] += 1;
    total += d2;
    s.total += 1;
  }
  for (size_t c = 0; c < m; ++c)
    s.per_camera[c] = s.count[c] ? std::sqrt(s.per_camera[c] / s.count[c]) : 0.0;
  s.rms = s.total ? std::sqrt(total / s.total) : 0.0;
  return s;
}

double WandLengthRms(const BundleState& state, double wand_length, int* num_frames) {
  double sum = 0;
  int n = 0;
  for (const WandLengthError& e : WandLengthErrors(state, wand_length, 0)) {
    sum += e.error * e.error;
    ++n;
  }
  if (num_frames) *num_frames = n;
  return n ? std::sqrt(sum / n) : 0.0;
}

std::vector<WandLengthError> WandLengthErrors(const BundleState& state, double wand_length,
                                              double sigma_px, const std::vector<char>& use) {
  const int nm = static_cast<int>(state.offsets.size());
  // Observations per (frame, marker).
  std::vector<std::vector<int>> by_fm(state.frames.size() * nm);
  for (size_t i = 0; i < state.obs.size(); ++i) {
    const BundleObservation& o = state.obs[i];
    if (state.Used(o)) by_fm[o.frame_index * nm + o.marker].push_back(static_cast<int>(i));
  }
  std::vector<WandLengthError> out;
  for (size_t f = 0; f < state.frames.size(); ++f) {
    if (state.frames[f].is_point) continue;
    Eigen::Vector3d X[2];
    Eigen::Matrix3d info[2];
    WandLengthError le;
    le.frame_index = static_cast<int>(f);
    bool ok = true;
    const int ends[2] = {0, nm - 1};
    for (int e = 0; e < 2 && ok; ++e) {
      const auto& list = by_fm[f * nm + ends[e]];
      std::vector<const Camera*> cams;
      std::vector<Rigid3d> poses;
      std::vector<Eigen::Vector2d> uv;
      for (int i : list) {
        const BundleObservation& o = state.obs[i];
        if (!use.empty() && (o.camera >= static_cast<int>(use.size()) || !use[o.camera])) continue;
        cams.push_back(&state.cameras[o.camera]);
        poses.push_back(state.cam_from_ref[o.camera]);
        uv.push_back(o.uv);
        le.cameras.push_back(o.camera);
      }
      ok = TriangulatePoint(cams, poses, uv, &X[e], 5, sigma_px > 0 ? &info[e] : nullptr);
    }
    if (!ok) continue;
    const double len = (X[1] - X[0]).norm();
    le.error = len - wand_length;
    if (sigma_px > 0 && len > 0) {
      // var(|X1 - X0|) = u' (C0 + C1) u, C = sigma^2 info^-1, u the direction
      const Eigen::Vector3d u = (X[1] - X[0]) / len;
      double var = 0;
      for (const Eigen::Matrix3d& I : info) {
        const Eigen::LDLT<Eigen::Matrix3d> ldlt(I);
        if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) {
          var = -1;
          break;
        }
        var += u.dot(ldlt.solve(u));
      }
      if (var > 0 && std::isfinite(var)) le.predicted_sd = sigma_px * std::sqrt(var);
    }
    std::sort(le.cameras.begin(), le.cameras.end());
    le.cameras.erase(std::unique(le.cameras.begin(), le.cameras.end()), le.cameras.end());
    out.push_back(std::move(le));
  }
  return out;
}

std::vector<double> TriangleErrors(const std::vector<Camera>& cameras,
                                   const std::vector<Rigid3d>& cam_from_world,
                                   const std::vector<char>& calibrated,
                                   const std::vector<MarkerObservation>& triangle_obs,
                                   const TriangleSpec& triangle) {
  std::vector<double> errors(4, -1.0);
  for (int k = 0; k < 4; ++k) {
    std::vector<const Camera*> cams;
    std::vector<Rigid3d> poses;
    std::vector<Eigen::Vector2d> uv;
    for (const MarkerObservation& o : triangle_obs) {
      if (o.marker != k || o.camera < 0 || o.camera >= static_cast<int>(cameras.size()) ||
          !calibrated[o.camera])
        continue;
      cams.push_back(&cameras[o.camera]);
      poses.push_back(cam_from_world[o.camera]);
      uv.push_back(o.uv);
    }
    Eigen::Vector3d X;
    if (TriangulatePoint(cams, poses, uv, &X, 10)) {
      errors[k] = (X - triangle.Centre(k)).norm();
    }
  }
  return errors;
}

}  // namespace vsn
