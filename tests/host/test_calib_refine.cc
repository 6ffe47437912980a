// Continuous refinement (host/lib/track/calib_refine.h) on simulated rigid-body
// tracking in paper8 with two cameras drifting at 0.05 deg/min (vsnsim's
// drift, the rate; 15 s: the refiner's windows and periods are the
// defaults, so a faster drift over a shorter run would change what is
// tested). The markers are given with their true identities (no tracker: the
// test is of the estimator, and fast under ASan). Every window's estimate of
// the drifting cameras against the truth at the window's mean time: RMS
// within 1.3x the bound of the window's data (the gauge-constrained
// covariance at the true poses and points, RefineJobCovariance); the world
// frame (the centres' centroid, and the mean rotation of the cameras that do
// not drift) against its bound.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <Eigen/Cholesky>

#include "host/lib/track/calib_refine.h"
#include "tools/vsnsim/rigid_body.h"
#include "tools/vsnsim/sim.h"
#include "tests/cmocka_cxx.h"  // last

namespace {

constexpr double kSigma = 0.2;
constexpr int kFrames = 1500;
constexpr double kRate = 0.05;  // deg per minute
const int kDrifting[] = {2, 5};

void test_drift_followed_within_bound(void** /*state*/) {
  vsn::sim::Scene scene;
  std::string error;
  if (!vsn::sim::PresetScene("paper8", &scene, &error)) fail_msg("%s", error.c_str());
  for (int c : kDrifting) {
    vsn::sim::CameraMotion m;
    m.camera = c;
    m.deg_per_min = kRate;
    scene.camera_motions.push_back(m);
  }
  vsn::sim::RigidBodyOptions ro;
  ro.num_frames = kFrames;
  ro.pixel_noise = kSigma;
  ro.seed = 7;
  vsn::sim::RigidBodyRun run;
  if (!vsn::sim::SimulateRigidBody(scene, ro, &run, &error)) fail_msg("%s", error.c_str());
  const int M = static_cast<int>(scene.cameras.size());
  std::vector<vsn::Camera> cams;
  std::vector<vsn::Rigid3d> poses;  // the current calibration (starts at the truth of trigger 0)
  std::vector<Eigen::Vector3d> centres;
  for (const auto& c : scene.cameras) {
    cams.push_back(c.camera);
    poses.push_back(c.cam_from_world);
    centres.push_back(c.cam_from_world.Center());
  }
  vsn::CalibRefineOptions opt;
  opt.threaded = false;
  vsn::CalibRefiner refiner(cams, centres, std::vector<char>(M, 1), opt);
  const std::vector<char> all(M, 1);
  std::vector<int> versions(M, 0);
  double nees_drift = 0, nees_all = 0, world_rot2 = 0, world_bound2 = 0, centroid_mm = 0;
  double err_deg2 = 0, bound_deg2 = 0;
  int n_drift = 0, n_all = 0, windows = 0, applied = 0;
  for (const auto& f : run.frames) {
    vsn::TrackFrame tf;
    tf.trigger = f.trigger;
    for (size_t k = 0; k < f.markers.size(); ++k) {
      vsn::TrackedMarker m;
      m.id = static_cast<int>(k);
      m.position = f.markers[k];
      for (int c = 0; c < M; ++c) {
        if (!f.present[c]) continue;
        for (size_t b = 0; b < f.uv[c].size(); ++b)
          if (f.label[c][b] == static_cast<int>(k)) {
            m.cameras.push_back(c);
            m.uv.push_back(f.uv[c][b]);
            break;
          }
      }
      if (m.cameras.size() >= 2) tf.markers.push_back(m);
    }
    const int64_t t_us = f.trigger * 10000;
    refiner.Add(tf, all, t_us);
    vsn::RefineResult r;
    if (!refiner.Step(f.trigger, t_us, poses, versions, kSigma, &r)) continue;
    assert_true(r.ok);
    windows++;
    // The bound: the same window at the truth (the poses at each camera's
    // mean time, the true points: the markers were given at the truth).
    vsn::RefineJob truth = *r.job;
    for (int c = 0; c < M; ++c)
      truth.poses[c] = vsn::sim::CameraPoseAt(scene, c, std::llround(r.mean_trigger[c]));
    std::vector<char> active;
    std::vector<Eigen::Matrix<double, 6, 6>> bound;
    assert_true(vsn::RefineJobCovariance(truth, opt, &active, &bound, &error));
    Eigen::Vector3d mean_rot = Eigen::Vector3d::Zero(), centroid = Eigen::Vector3d::Zero();
    double rot_bound2 = 0;
    int still = 0, n_cams = 0;
    for (int c = 0; c < M; ++c) {
      if (!active[c] || !r.active[c]) continue;  // too few observations in this window
      const Eigen::Matrix<double, 6, 1> d = vsn::RefineTangent(truth.poses[c], r.poses[c]);
      const double nees = d.dot(bound[c].ldlt().solve(d));
      nees_all += nees;
      n_all++;
      centroid += r.poses[c].Center() - truth.poses[c].Center();
      n_cams++;
      const bool drifting = c == kDrifting[0] || c == kDrifting[1];
      if (drifting) {
        nees_drift += nees;
        n_drift++;
        err_deg2 += d.head<3>().squaredNorm();
        bound_deg2 += bound[c].topLeftCorner<3, 3>().trace();
      } else {
        mean_rot += d.head<3>();
        rot_bound2 += bound[c].topLeftCorner<3, 3>().trace();
        still++;
      }
      // The refined pose taken when it changed beyond its noise (as the monitor does).
      const Eigen::Matrix<double, 6, 1> step = vsn::RefineTangent(poses[c], r.poses[c]);
      if (step.dot(r.cov[c].ldlt().solve(step)) > opt.significance_chi2) {
        poses[c] = r.poses[c];
        applied++;
      }
    }
    if (still == 0) continue;
    mean_rot /= still;
    world_rot2 += mean_rot.squaredNorm();
    // The mean's bound if the cameras' errors were independent.
    world_bound2 += rot_bound2 / (still * still);
    centroid_mm = std::max(centroid_mm, centroid.norm() / std::max(1, n_cams) * 1e3);
  }
  const double ratio = std::sqrt(nees_drift / (6.0 * n_drift));
  const double ratio_all = std::sqrt(nees_all / (6.0 * n_all));
  const double rad = 180 / M_PI;
  const double world = std::sqrt(world_rot2 / windows),
               world_bound = std::sqrt(world_bound2 / windows);
  std::printf(
      "# %d windows, drift %.2f deg/min on cam2 and cam5 (%.4f deg at the end): their rotation "
      "error RMS %.5f deg (bound %.5f deg); error / bound (RMS, 6-D) %.2f for the drifting "
      "cameras, %.2f for all; %d corrections taken\n",
      windows, kRate, kRate * kFrames / 100.0 / 60.0, std::sqrt(err_deg2 / n_drift) * rad,
      std::sqrt(bound_deg2 / n_drift) * rad, ratio, ratio_all, applied);
  std::printf(
      "# world frame: centroid of the centres moved by at most %.5f mm; mean rotation of the 6 "
      "cameras that do not drift %.5f deg RMS (bound of that mean, the cameras independent: "
      "%.5f deg)\n",
      centroid_mm, world * rad, world_bound * rad);
  assert_true(windows >= 5);
  assert_true(ratio <= 1.3);
  assert_true(centroid_mm < 0.01);
  assert_true(world <= 1.3 * world_bound);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_drift_followed_within_bound),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
