// The calibration monitor (host/lib/track/calib_monitor.h) on simulated rigid-body
// tracking in paper8 (vsnsim's bumps): detection delay, the recovered pose
// against the Cramer-Rao bound of resection from the same markers, tracking
// accuracy after the recovery, two cameras at once, and no false alarm
// without a bump.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "host/lib/track/calib_monitor.h"
#include "host/lib/estimators/resection.h"
#include "host/lib/track/track.h"
#include "tools/vsnsim/rigid_body.h"
#include "tools/vsnsim/sim.h"
#include "tests/cmocka_cxx.h"  // last

namespace {

using vsn::CalibMonitor;
using vsn::CalibState;
using vsn::sim::CameraMotion;
using vsn::sim::RigidBodyOptions;
using vsn::sim::RigidBodyRun;
using vsn::sim::Scene;

constexpr double kSigma = 0.2;  // pixel noise, px per axis
constexpr int kFrames = 1200;   // 12 s at 100 Hz
constexpr int64_t kBumpTrigger = 300;
constexpr int kMaxDelay = 25;  // triggers from the bump to "suspect" (stated bound: 0.25 s)

Scene Paper8() {
  Scene s;
  std::string error;
  if (!vsn::sim::PresetScene("paper8", &s, &error)) fail_msg("%s", error.c_str());
  return s;
}

struct Run {
  std::vector<vsn::CalibEvent> history;
  std::vector<vsn::CameraCalibStatus> status;
  std::vector<double> err2;  // per trigger: summed squared 3-D errors of the output markers
  std::vector<int> count;    // ... and their number
  double Rms(int64_t from, int64_t to) const {
    double s = 0;
    int n = 0;
    for (int64_t k = from; k < to && k < static_cast<int64_t>(err2.size()); ++k)
      s += err2[k], n += count[k];
    return std::sqrt(s / std::max(1, n));
  }
};

Run Track(const Scene& scene, uint64_t seed, double spurious = 0, double drop = 0,
          int frames = kFrames) {
  RigidBodyOptions ro;
  ro.num_frames = frames;
  ro.pixel_noise = kSigma;
  ro.spurious_rate = spurious;
  ro.drop_rate = drop;
  ro.seed = seed;
  RigidBodyRun run;
  std::string error;
  if (!vsn::sim::SimulateRigidBody(scene, ro, &run, &error)) fail_msg("%s", error.c_str());
  std::vector<vsn::Camera> cams;
  std::vector<vsn::Rigid3d> poses;
  for (const auto& c : scene.cameras) {
    cams.push_back(c.camera);
    poses.push_back(c.cam_from_world);  // the calibration: the poses before any motion
  }
  vsn::Tracker tracker(cams, poses, std::vector<bool>(cams.size(), true));
  vsn::CalibrationResult calib;
  calib.num_cameras = static_cast<int>(cams.size());
  calib.usable = true;
  calib.sigma_px = kSigma;
  for (size_t c = 0; c < cams.size(); ++c) {
    vsn::CameraCalibration cc;
    cc.calibrated = true;
    cc.camera = cams[c];
    cc.cam_from_world = poses[c];
    calib.cameras.push_back(cc);
  }
  CalibMonitor monitor(&tracker, calib);
  Run out;
  vsn::TrackFrame tf;
  for (const auto& f : run.frames) {
    tracker.Process(f.trigger, f.present, f.uv, &tf);
    monitor.Process(tf, f.present, f.uv, 0);
    double e2 = 0;
    for (const auto& m : tf.markers) {
      double best = 1e9;
      for (const auto& x : f.markers) best = std::min(best, (m.position - x).squaredNorm());
      e2 += best;
    }
    out.err2.push_back(e2);
    out.count.push_back(static_cast<int>(tf.markers.size()));
  }
  out.history = monitor.history();
  out.status = monitor.status();
  return out;
}

int64_t FirstTrigger(const Run& r, int camera, CalibState to) {
  for (const auto& e : r.history)
    if (e.camera == camera && e.to == to) return e.trigger;
  return -1;
}

// The recovered pose of `camera` against the truth: its NEES under the
// Cramer-Rao bound of resection from the same points, sigma^2 (sum J^T J)^-1
// with J = PoseJacobian at the true pose (the points taken as exact).
double Nees(const Scene& scene, const Run& r, int camera, double* rot_err_deg,
            double* rot_bound_deg) {
  const vsn::CameraCalibStatus& st = r.status[camera];
  const vsn::Rigid3d truth = vsn::sim::CameraPoseAt(scene, camera, kFrames - 1);
  Eigen::Matrix<double, 6, 6> info = Eigen::Matrix<double, 6, 6>::Zero();
  for (const Eigen::Vector3d& X : st.recovered_points) {
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 6> J;
    if (vsn::PoseJacobian(scene.cameras[camera].camera, truth, X, &uv, &J))
      info += J.transpose() * J;
  }
  const Eigen::Matrix<double, 6, 6> crb = kSigma * kSigma * info.inverse();
  const Eigen::Matrix<double, 6, 1> d = vsn::PoseDifference(truth, st.recovered_pose);
  *rot_err_deg = d.head<3>().norm() * 180 / M_PI;
  *rot_bound_deg = std::sqrt(crb.topLeftCorner<3, 3>().trace()) * 180 / M_PI;
  return d.dot(crb.inverse() * d);
}

void test_bump_detected_and_recovered(void** /*state*/) {
  struct Case {
    int camera;
    double deg, mm;
  };
  const Case cases[] = {{1, 0.2, 5}, {3, 0.5, 5}, {5, 2.0, 5}};
  double sum_nees = 0;
  int n = 0;
  for (const Case& k : cases) {
    Scene scene = Paper8();
    CameraMotion m;
    m.camera = k.camera;
    m.trigger = kBumpTrigger;
    m.deg = k.deg;
    m.mm = k.mm;
    scene.camera_motions.push_back(m);
    const Run r = Track(scene, 11);
    const int64_t suspect = FirstTrigger(r, k.camera, CalibState::kSuspect);
    const int64_t bumped = FirstTrigger(r, k.camera, CalibState::kBumped);
    const int64_t recovering = FirstTrigger(r, k.camera, CalibState::kRecovering);
    int64_t ok = -1;
    for (const auto& e : r.history)
      if (e.camera == k.camera && e.from == CalibState::kRecovering && e.to == CalibState::kOk)
        ok = e.trigger;
    double rot_err = 0, rot_bound = 0;
    const double nees = ok >= 0 ? Nees(scene, r, k.camera, &rot_err, &rot_bound) : 1e9;
    // Tracking after the recovery, against the same triggers tracked without a bump.
    static const Run control = Track(Paper8(), 11);  // one seed: one control run
    const int64_t from = ok + 10;
    const double before = r.Rms(50, kBumpTrigger), after = r.Rms(from, kFrames);
    const double control_after = control.Rms(from, kFrames);
    std::printf(
        "# cam%d bumped %.1f deg %.0f mm at %lld: suspect +%lld, bumped +%lld, recovering +%lld, "
        "ok +%lld triggers; rotation error %.4f deg (CRB %.4f), NEES/6 %.2f; tracking RMS "
        "%.3f mm before, %.3f mm after (no bump: %.3f mm)\n",
        k.camera, k.deg, k.mm, static_cast<long long>(kBumpTrigger),
        static_cast<long long>(suspect - kBumpTrigger),
        static_cast<long long>(bumped - kBumpTrigger),
        static_cast<long long>(recovering - kBumpTrigger),
        static_cast<long long>(ok - kBumpTrigger), rot_err, rot_bound, nees / 6, before * 1e3,
        after * 1e3, control_after * 1e3);
    assert_true(suspect >= kBumpTrigger && suspect <= kBumpTrigger + kMaxDelay);
    assert_true(bumped > suspect && recovering > bumped && ok > recovering);
    assert_true(r.status[k.camera].state == CalibState::kOk);
    // Nothing else flagged.
    for (const auto& e : r.history) {
      if (e.camera != k.camera)
        std::printf("#   also: cam%d %s -> %s at %lld\n", e.camera, vsn::CalibStateName(e.from),
                    vsn::CalibStateName(e.to), static_cast<long long>(e.trigger));
      assert_int_equal(e.camera, k.camera);
    }
    assert_true(after <= 1.10 * control_after);
    sum_nees += nees;
    n++;
  }
  // The recovered poses' error over the runs: RMS within 1.3x the bound.
  const double ratio = std::sqrt(sum_nees / (6.0 * n));
  std::printf("# recovered pose error / Cramer-Rao bound (RMS over %d runs): %.2f\n", n, ratio);
  assert_true(ratio <= 1.3);
}

void test_two_cameras_at_once(void** /*state*/) {
  Scene scene = Paper8();
  for (int c : {2, 6}) {
    CameraMotion m;
    m.camera = c;
    m.trigger = kBumpTrigger;
    m.deg = 0.5;
    m.mm = 5;
    scene.camera_motions.push_back(m);
  }
  const Run r = Track(scene, 5);
  for (int c : {2, 6}) {
    const int64_t suspect = FirstTrigger(r, c, CalibState::kSuspect);
    std::printf("# two at once: cam%d suspect +%lld, recovering +%lld, state %s\n", c,
                static_cast<long long>(suspect - kBumpTrigger),
                static_cast<long long>(FirstTrigger(r, c, CalibState::kRecovering) - kBumpTrigger),
                vsn::CalibStateName(r.status[c].state));
    for (const auto& e : r.history)
      std::printf("#   cam%d %s -> %s at %lld\n", e.camera, vsn::CalibStateName(e.from),
                  vsn::CalibStateName(e.to), static_cast<long long>(e.trigger));
    assert_true(suspect >= kBumpTrigger && suspect <= kBumpTrigger + kMaxDelay);
    assert_true(r.status[c].state == CalibState::kOk);
    assert_true(r.status[c].recoveries >= 1);
  }
}

void test_no_bump_no_alarm(void** /*state*/) {
  // 10 s of 8 cameras with spurious blobs and lost observations: at the
  // designed 1e-3 false alarms per camera-hour the expected count is 2e-5.
  const Run r = Track(Paper8(), 21, 1.0, 0.05, 1000);
  std::printf(
      "# no bump, 8 cameras x 10 s: %zu state changes (designed rate 1e-3 per "
      "camera-hour)\n",
      r.history.size());
  assert_int_equal(r.history.size(), 0);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_bump_detected_and_recovered),
      cmocka_unit_test(test_two_cameras_at_once),
      cmocka_unit_test(test_no_bump_no_alarm),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
