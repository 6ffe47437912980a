// Helpers of the real-recording calibration tests (test_calibrate_real,
// test_calibrate_outliers, test_calibrate_weak): the Cramer-Rao bound of the
// same data (crb.h) and the ML residual level sigma * sqrt(1 - p/n).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <tuple>

#include "host/lib/calib/calibrate.h"
#include "host/lib/calib/crb.h"
#include "tests/host/calib_test_util.h"

namespace realtest {

// RMS over the non-reference cameras of the centre errors and of the bound
// (both in the reference camera's frame).
struct Versus {
  double error_rms = 0, bound_rms = 0;
  std::vector<double> error, bound;  // per camera (m)
  vsn::CrbResult crb;
};

// The bound of the same data: every labelled wand observation of frames the
// estimator can use (kAny), the unpaired points, at the true intrinsics;
// `free` intrinsics as in the estimator's final pass.
inline Versus AgainstBound(const vsn::CalibrationResult& r, const vsn::sim::SimResult& sim,
                           const vsn::sim::Scene& scene, double sigma,
                           const std::string& free = "none") {
  const auto& truth = sim.truth;
  std::vector<vsn::MarkerObservation> labelled;
  for (const auto& b : truth.blobs)
    if (b.marker >= 0 && b.marker < sim.dataset.wand.markers)
      labelled.push_back({b.frame, b.camera, b.marker, b.uv});
  std::sort(labelled.begin(), labelled.end(), [](const auto& a, const auto& b) {
    return std::tie(a.frame, a.camera, a.marker) < std::tie(b.frame, b.camera, b.marker);
  });
  vsn::CrbProblem pb;
  for (const auto& c : scene.cameras) pb.cameras.push_back(c.camera);  // the true intrinsics
  pb.cam_from_world = truth.cam_from_world;
  pb.wand = sim.dataset.wand;
  pb.frames = truth.wand_frames;
  pb.markers = truth.wand_markers;
  pb.obs = vsn::SelectCrbObservations(labelled, sim.dataset.wand.markers, vsn::CrbFrames::kAny);
  for (size_t i = 0; i < truth.points.size(); ++i) {
    pb.point_ids.push_back(static_cast<int64_t>(i));
    pb.points.push_back(truth.points[i]);
  }
  pb.point_obs = sim.dataset.points;
  vsn::CrbOptions co;
  co.sigma = sigma;
  co.reference = r.reference_camera;
  Versus v;
  std::string err;
  if (!vsn::ParseFreeIntrinsics(free, &co.intrinsics) || !vsn::ComputeCrb(pb, co, &v.crb, &err)) {
    std::fprintf(stderr, "crb: %s\n", err.c_str());
    return {-1, -1, {}, {}, {}};
  }
  v.error = calibtest::CentreErrorsInRef(r, sim);
  v.bound = v.crb.center_rms;
  int n = 0;
  for (int c = 0; c < r.num_cameras; ++c) {
    std::printf("    cam%d error %.3f mm bound %.3f mm obs %d\n", c, v.error[c] * 1e3,
                v.bound[c] * 1e3, r.cameras[c].observations);
    if (c == r.reference_camera || v.error[c] < 0) continue;
    v.error_rms += v.error[c] * v.error[c];
    v.bound_rms += v.bound[c] * v.bound[c];
    ++n;
  }
  v.error_rms = std::sqrt(v.error_rms / std::max(n, 1));
  v.bound_rms = std::sqrt(v.bound_rms / std::max(n, 1));
  return v;
}

inline bool Run(const vsn::sim::Scene& scene, vsn::sim::SimResult* sim, vsn::CalibrationResult* r) {
  std::string err;
  if (!vsn::sim::Simulate(scene, sim, &err)) {
    std::fprintf(stderr, "simulate: %s\n", err.c_str());
    return false;
  }
  vsn::CalibrateOptions opt;
  if (!vsn::Calibrate(sim->dataset, opt, r, &err)) {
    std::fprintf(stderr, "calibrate: %s\n", err.c_str());
    return false;
  }
  return true;
}

// The per-coordinate RMS against the ML value sigma sqrt(1 - p/n).
inline double RmsRatio(const vsn::CalibrationResult& r, double sigma) {
  const double ml = sigma * std::sqrt(1.0 - double(r.num_parameters) / r.num_residuals);
  return r.reprojection_rms_coord / ml;
}

inline vsn::sim::Scene Preset(const std::string& spec) {
  vsn::sim::Scene scene;
  std::string e;
  if (!vsn::sim::PresetScene(spec, &scene, &e)) std::fprintf(stderr, "preset: %s\n", e.c_str());
  return scene;
}

}  // namespace realtest
