// Continuous refinement (host/lib/track/calib_refine.h, drift_filter.h) on
// simulated rigid-body tracking in paper8 with two cameras drifting at 0.05
// deg/min (vsnsim's drift, the rate) for 40 s. The markers are given
// with their true identities (no tracker: the test is of the estimator, and
// fast under ASan). After every window the drift filter's estimate against
// the truth at the window's time, under the bound of the data the filter has
// used: the same filter's covariance recursion run on the information the
// windows give at the truth (RefineJobCovariance at the true poses and
// points, each window's prior the bound's own prediction). Asserted: the
// drifting cameras' error (6-D, RMS over the windows after the first 10 s)
// within 1.3x that bound, and all cameras'; the poses in use (the estimate
// taken when significant, RefineSignificant, as the monitor does) follow the
// drift (their error stays below half the drift); the world frame: the
// centres' centroid held (< 0.01 mm) and the mean rotation of the cameras
// that do not drift within 1.3x its bound.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <Eigen/Cholesky>

#include "host/lib/track/calib_refine.h"
#include "host/lib/track/drift_filter.h"
#include "tools/vsnsim/rigid_body.h"
#include "tools/vsnsim/sim.h"
#include "tests/cmocka_cxx.h"  // last

namespace {

constexpr double kSigma = 0.2;
constexpr int kFrames = 4000;   // 40 s at 100 Hz
constexpr int kWarmup = 1000;   // triggers before the errors are counted
constexpr double kRate = 0.05;  // deg per minute
const int kDrifting[] = {2, 5};
constexpr double kRad = 180 / M_PI;

bool Drifting(int c) {
  return c == kDrifting[0] || c == kDrifting[1];
}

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
  std::vector<vsn::Rigid3d> in_use;  // the calibration in use (starts at the truth of trigger 0)
  std::vector<Eigen::Vector3d> centres;
  for (const auto& c : scene.cameras) {
    cams.push_back(c.camera);
    in_use.push_back(c.cam_from_world);
    centres.push_back(c.cam_from_world.Center());
  }
  vsn::CalibRefineOptions opt;
  opt.threaded = false;
  vsn::CalibRefiner refiner(cams, centres, std::vector<char>(M, 1), opt);
  vsn::DriftFilter bound;  // the filter's covariance on the truth's information
  const std::vector<char> all(M, 1);
  std::vector<int> versions(M, 0);
  double nees_drift = 0, nees_all = 0, world_rot2 = 0, world_bound2 = 0, centroid_mm = 0;
  double err_deg2 = 0, bound_deg2 = 0, use_max_deg = 0, use_max_still_deg = 0;
  int n_drift = 0, n_all = 0, windows = 0, counted = 0, applied = 0, applied_still = 0;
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
    if (!refiner.Step(f.trigger, t_us, in_use, versions, kSigma, &r)) continue;
    if (!r.ok)
      fail_msg("window at trigger %lld: %s", static_cast<long long>(f.trigger), r.why.c_str());
    windows++;
    // The bound's recursion: the same window at the truth (the poses at the
    // window's time, the true points: the markers were given at the truth).
    const double t_s = r.job->t_s;
    const int64_t trig = std::llround(t_s * 100);
    vsn::RefineJob truth = *r.job;
    for (int c = 0; c < M; ++c) truth.poses[c] = vsn::sim::CameraPoseAt(scene, c, trig);
    if (!bound.initialized()) {
      Eigen::MatrixXd P0 = Eigen::MatrixXd::Zero(6 * M, 6 * M);
      for (int c = 0; c < M; ++c)
        P0.block<6, 6>(6 * c, 6 * c) = vsn::DriftFilter::TangentCovariance(
            truth.poses[c], opt.prior_deg / kRad, opt.prior_mm * 1e-3);
      bound.Init(truth.poses, P0, t_s, opt.drift);
    }
    bound.Predict(t_s);
    truth.prior_cov = bound.PoseCovariance();
    std::vector<char> active;
    std::vector<Eigen::Matrix<double, 6, 6>> cov;
    Eigen::MatrixXd joint;
    assert_true(vsn::RefineJobCovariance(truth, opt, &active, &cov, &error, &joint));
    assert_true(bound.Update(active, truth.poses, joint));
    // The filter's estimate at the window's time against the truth.
    const vsn::DriftFilter& est = refiner.filter();
    assert_true(std::abs(est.time_s() - t_s) < 1e-9);
    // The poses in use: the estimate now taken when it changed beyond its
    // noise (as the monitor does); their error against the truth now.
    for (int c = 0; c < M; ++c) {
      if (vsn::RefineSignificant(in_use[c], r.filtered_poses[c], r.filtered_cov[c],
                                 opt.significance_chi2)) {
        in_use[c] = r.filtered_poses[c];
        (Drifting(c) ? applied : applied_still)++;
      }
      const double e = vsn::PoseTangent(vsn::sim::CameraPoseAt(scene, c, f.trigger), in_use[c])
                           .head<3>()
                           .norm() *
                       kRad;
      if (f.trigger >= kWarmup) {
        if (Drifting(c))
          use_max_deg = std::max(use_max_deg, e);
        else
          use_max_still_deg = std::max(use_max_still_deg, e);
      }
    }
    if (trig < kWarmup) continue;
    counted++;
    Eigen::Vector3d mean_rot = Eigen::Vector3d::Zero(), centroid = Eigen::Vector3d::Zero();
    Eigen::Matrix3d mean_cov = Eigen::Matrix3d::Zero();
    const Eigen::MatrixXd P = bound.PoseCovariance();
    int still = 0;
    for (int c = 0; c < M; ++c) {
      const Eigen::Matrix<double, 6, 1> d = vsn::PoseTangent(truth.poses[c], est.poses()[c]);
      const Eigen::Matrix<double, 6, 6> B = bound.CameraCovariance(c);
      const double nees = d.dot(B.ldlt().solve(d));
      nees_all += nees;
      n_all++;
      centroid += est.poses()[c].Center() - truth.poses[c].Center();
      if (Drifting(c)) {
        nees_drift += nees;
        n_drift++;
        err_deg2 += d.head<3>().squaredNorm();
        bound_deg2 += B.topLeftCorner<3, 3>().trace();
      } else {
        mean_rot += d.head<3>();
        for (int e = 0; e < M; ++e)
          if (!Drifting(e)) mean_cov += P.block<3, 3>(6 * c, 6 * e);
        still++;
      }
    }
    mean_rot /= still;
    world_rot2 += mean_rot.squaredNorm();
    world_bound2 += mean_cov.trace() / (still * still);  // the mean's bound (joint)
    centroid_mm = std::max(centroid_mm, centroid.norm() / M * 1e3);
  }
  const double ratio = std::sqrt(nees_drift / (6.0 * n_drift));
  const double ratio_all = std::sqrt(nees_all / (6.0 * n_all));
  const double world = std::sqrt(world_rot2 / counted),
               world_bound = std::sqrt(world_bound2 / counted);
  std::printf(
      "# %d windows (%d counted, after %.0f s), drift %.2f deg/min on cam2 and cam5 (%.4f deg at "
      "the end): the filter's rotation error RMS %.5f deg (bound %.5f deg); error / bound (RMS, "
      "6-D) %.2f for the drifting cameras, %.2f for all\n",
      windows, counted, kWarmup / 100.0, kRate, kRate * kFrames / 100.0 / 60.0,
      std::sqrt(err_deg2 / n_drift) * kRad, std::sqrt(bound_deg2 / n_drift) * kRad, ratio,
      ratio_all);
  std::printf(
      "# poses in use: %d corrections of the drifting cameras, %d of the others; rotation error "
      "at most %.5f deg (drifting), %.5f deg (the others)\n",
      applied, applied_still, use_max_deg, use_max_still_deg);
  std::printf(
      "# world frame: centroid of the centres moved by at most %.6f mm; mean rotation of the 6 "
      "cameras that do not drift %.5f deg RMS (its bound %.5f deg)\n",
      centroid_mm, world * kRad, world_bound * kRad);
  assert_true(counted >= 12);
  assert_true(ratio <= 1.3);
  assert_true(ratio_all <= 1.3);
  assert_true(applied >= 2);
  // Followed: without corrections the drifting cameras' error would reach the whole drift.
  assert_true(use_max_deg < 0.5 * kRate * kFrames / 100.0 / 60.0);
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
