// Helpers of the calibration tests: full-wand views from the simulator's
// labelled truth, pairwise results from the truth (perturbed), and camera
// centre errors in the reference camera's frame (the BA's gauge).
#pragma once

#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "host/lib/calib/calibrate.h"
#include "host/lib/calib/observations.h"
#include "tools/vsnsim/sim.h"

namespace calibtest {

inline bool Sim(const std::string& spec, vsn::sim::Scene* scene, vsn::sim::SimResult* out) {
  std::string err;
  if (!vsn::sim::PresetScene(spec, scene, &err) || !vsn::sim::Simulate(*scene, out, &err)) {
    std::fprintf(stderr, "sim %s: %s\n", spec.c_str(), err.c_str());
    return false;
  }
  return true;
}

// Camera-frames where every wand marker has exactly one truth-labelled blob.
inline vsn::WandObservations TruthFullViews(const vsn::sim::SimResult& sim) {
  const int nm = sim.dataset.wand.markers;
  std::map<std::pair<int64_t, int>, std::vector<const vsn::sim::Truth::LabelledBlob*>> by_cf;
  for (const auto& b : sim.truth.blobs) by_cf[{b.frame, b.camera}].push_back(&b);
  vsn::WandObservations w;
  w.num_cameras = static_cast<int>(sim.dataset.cameras.size());
  w.num_markers = nm;
  for (const auto& [key, list] : by_cf) {
    std::vector<int> count(nm, 0);
    std::vector<Eigen::Vector2d> uv(nm);
    for (const auto* b : list) {
      if (b->marker >= 0 && b->marker < nm) {
        ++count[b->marker];
        uv[b->marker] = b->uv;
      }
    }
    bool full = true;
    for (int k = 0; k < nm; ++k) full = full && count[k] == 1;
    if (!full) continue;
    for (int k = 0; k < nm; ++k) w.obs.push_back({key.first, key.second, k, uv[k]});
  }
  return w;
}

// Pairwise results from the truth, every pair with >= min_common frames,
// the relative pose perturbed (rotation ~ rot_deg, translation ~ trans_m).
inline std::vector<vsn::PairCalibration> TruthPairs(const vsn::sim::SimResult& sim,
                                                    const vsn::WandObservations& w, double rot_deg,
                                                    double trans_m, int min_common = 15) {
  const int m = static_cast<int>(sim.dataset.cameras.size());
  std::map<int64_t, std::vector<int>> cams_of_frame;
  for (const auto& o : w.obs)
    if (o.marker == 0) cams_of_frame[o.frame].push_back(o.camera);
  Eigen::MatrixXi common = Eigen::MatrixXi::Zero(m, m);
  for (const auto& [f, cams] : cams_of_frame)
    for (size_t i = 0; i < cams.size(); ++i)
      for (size_t j = i + 1; j < cams.size(); ++j) ++common(cams[i], cams[j]);
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0, 1);
  std::vector<vsn::PairCalibration> pairs;
  for (int a = 0; a < m; ++a) {
    for (int b = a + 1; b < m; ++b) {
      const int nc = common(a, b) + common(b, a);
      if (nc == 0) continue;
      vsn::PairCalibration p;
      p.cam_a = a;
      p.cam_b = b;
      p.num_common_frames = nc;
      p.num_used_frames = nc;
      p.ok = nc >= min_common;
      if (!p.ok) p.why = "too few common frames";
      const vsn::Rigid3d truth =
          sim.truth.cam_from_world[b] * sim.truth.cam_from_world[a].Inverse();
      const Eigen::Vector3d w_rot(n(rng), n(rng), n(rng));
      const Eigen::Quaterniond dq(
          Eigen::AngleAxisd(rot_deg * M_PI / 180 * w_rot.norm() / 1.7, w_rot.normalized()));
      p.b_from_a =
          vsn::Rigid3d(dq * truth.rotation,
                       truth.translation + trans_m * Eigen::Vector3d(n(rng), n(rng), n(rng)));
      p.rms_px = 0.3 + 0.01 * (a + b);
      pairs.push_back(p);
    }
  }
  return pairs;
}

// The back half of the calibration (CalibrateFromPairs) on simulator scene
// `spec` with truth-labelled full views and truth pairs perturbed by
// (rot_deg, trans_m). False (with a message) when any step fails.
inline bool CalibrateFromTruth(const std::string& spec, double rot_deg, double trans_m,
                               const vsn::CalibrateOptions& opt, vsn::sim::SimResult* sim,
                               vsn::CalibrationResult* r) {
  vsn::sim::Scene scene;
  if (!Sim(spec, &scene, sim)) return false;
  const auto views = TruthFullViews(*sim);
  const auto pairs = TruthPairs(*sim, views, rot_deg, trans_m);
  std::string err;
  if (!vsn::CalibrateFromPairs(sim->dataset, views, pairs, opt, r, &err)) {
    std::fprintf(stderr, "calibrate %s: %s\n", spec.c_str(), err.c_str());
    return false;
  }
  return true;
}

// Centre of camera c in the reference camera's frame, estimated and true.
inline std::vector<double> CentreErrorsInRef(const vsn::CalibrationResult& r,
                                             const vsn::sim::SimResult& sim) {
  const int ref = r.reference_camera;
  const vsn::Rigid3d ref_from_world_true = sim.truth.cam_from_world[ref];
  std::vector<double> err;
  for (int c = 0; c < r.num_cameras; ++c) {
    if (!r.cameras[c].calibrated) {
      err.push_back(-1);
      continue;
    }
    const vsn::Rigid3d est = r.state.cam_from_ref[c];
    const vsn::Rigid3d tru = sim.truth.cam_from_world[c] * ref_from_world_true.Inverse();
    err.push_back((est.Center() - tru.Center()).norm());
  }
  return err;
}

// Centre errors in the world frame (triangle world frame).
inline std::vector<double> CentreErrorsInWorld(const vsn::CalibrationResult& r,
                                               const vsn::sim::SimResult& sim) {
  std::vector<double> err;
  for (int c = 0; c < r.num_cameras; ++c) {
    err.push_back(
        r.cameras[c].calibrated
            ? (r.cameras[c].cam_from_world.Center() - sim.truth.cam_from_world[c].Center()).norm()
            : -1);
  }
  return err;
}

inline double Max(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, x);
  return m;
}

}  // namespace calibtest
