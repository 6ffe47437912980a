// Free-running, unsynchronized cameras (issue 22): blobs.csv's t column,
// vsnsim's free-running cameras, and calibrate --unsynchronized
// (host/lib/calib/unsync.h) against the truth, nearest-frame pairing and the
// synchronized path.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "host/lib/calib/calibrate.h"
#include "host/lib/dataset/dataset.h"
#include "host/lib/calib/unsync.h"
#include "tests/host/calib_test_util.h"

#include "tests/cmocka_cxx.h"  // last

namespace {

// Under ASan (`make MODE=asan`, about 20x slower) the two calibration cases
// run on 400 frames instead of 600 (their bounds 1.22x wider; the
// assertions against the bound are the same).
#if defined(__SANITIZE_ADDRESS__) || defined(VSN_TEST_SMALL)
constexpr const char* kFrames = "frames=400";
#else
constexpr const char* kFrames = "frames=600";
#endif

std::vector<vsn::Camera> TwoCameras() {
  vsn::Camera c;
  c.model = vsn::CameraModelId::kPlumbBob;
  c.width = 640;
  c.height = 480;
  c.params = {500, 500, 320, 240, 0, 0, 0, 0, 0};
  return {c, c};
}

void test_blobs_csv_time(void**) {
  const auto cams = TwoCameras();
  std::vector<vsn::BlobObservation> b;
  std::string err;
  bool has_time = true;
  // Four columns: triggered cameras, t = 0.
  assert_true(
      vsn::ParseBlobsCsv("frame,camera,u,v\n0,0,1,2\n", "b.csv", cams, &b, &err, &has_time));
  assert_false(has_time);
  // Five: t per row, one per camera-frame, increasing.
  const std::string good =
      "frame,camera,u,v,t\n0,0,1,2,10.5\n0,0,3,4,10.5\n0,1,1,2,-1.25\n1,0,5,6,10.51\n";
  assert_true(vsn::ParseBlobsCsv(good, "b.csv", cams, &b, &err, &has_time));
  assert_true(has_time);
  assert_int_equal(b.size(), 4);
  assert_true(b[2].camera == 1 && b[2].t == -1.25);
  assert_true(b[3].frame == 1 && b[3].t == 10.51);
  struct Bad {
    const char* text;
    const char* want;
  } bad[] = {
      {"frame,camera,u,v,t\n0,0,1,2\n", "b.csv:2: expected frame,camera,u,v,t"},
      {"frame,camera,u,v,t\n0,0,1,2,x\n", "b.csv:2: t must be a number"},
      {"frame,camera,u,v,t\n0,0,1,2,nan\n", "b.csv:2: t is not finite"},
      {"frame,camera,u,v,t\n0,0,1,2,1\n0,0,3,4,1.5\n", "b.csv:3: t differs from line 2"},
      {"frame,camera,u,v,t\n1,0,1,2,1\n0,1,1,2,0\n0,0,3,4,1.5\n",
       "b.csv:2: t of camera 0's frame 1"},
  };
  for (const Bad& x : bad) {
    assert_false(vsn::ParseBlobsCsv(x.text, "b.csv", cams, &b, &err));
    std::printf("  %s\n", err.c_str());
    assert_true(err.rfind(x.want, 0) == 0);
  }
  // The writer's 5-column form reads back.
  const std::string path = "/tmp/vsn_test_unsync_blobs.csv";
  assert_true(vsn::ParseBlobsCsv(good, "b.csv", cams, &b, &err));
  assert_true(vsn::WriteBlobsCsv(path, b, &err, true));
  std::vector<vsn::BlobObservation> back;
  assert_true(vsn::ReadBlobsCsv(path, cams, &back, &err, &has_time));
  assert_true(has_time);
  assert_int_equal(back.size(), b.size());
  for (size_t i = 0; i < b.size(); ++i) assert_true(std::abs(back[i].t - b[i].t) < 1e-9);
  std::remove(path.c_str());
}

// The reference camera's clock from camera c's: truth board time
// (1 + rho) tau + o per camera, so t_ref = (1 + rate) t_c + offset.
vsn::ClockMap TrueRelative(const vsn::sim::Truth& t, int ref, int c) {
  const auto& r = t.clocks[ref];
  const auto& k = t.clocks[c];
  vsn::ClockMap m;
  m.rate = (1 + r.rate) / (1 + k.rate) - 1;
  m.offset_s = r.offset_s - (1 + m.rate) * k.offset_s;
  m.ok = true;
  return m;
}

void test_sim_free_running(void**) {
  vsn::sim::Scene scene;
  vsn::sim::SimResult sim;
  assert_true(
      calibtest::Sim("ring:cameras=3,frames=300,unsync=1,rate_ppm=50,clock_offset=2,"
                     "noise=0",
                     &scene, &sim));
  assert_true(sim.dataset.has_time);
  assert_int_equal(sim.truth.clocks.size(), 3);
  const double P = 1.0 / scene.fps;
  double worst_px = 0;
  int n = 0;
  for (size_t i = 0; i < sim.truth.blobs.size(); ++i) {
    const auto& lb = sim.truth.blobs[i];
    const auto& b = sim.dataset.blobs[i];
    const auto& k = sim.truth.clocks[b.camera];
    // Frame j at true time phase + j P / (1 + rate), stamped (1 + rate) tau + offset.
    const double tau = k.phase_s + b.frame * P / (1 + k.rate);
    assert_true(std::abs(b.t - ((1 + k.rate) * tau + k.offset_s)) < 1e-9);
    if (lb.marker < 0 || lb.marker > 2) continue;
    Eigen::Vector2d uv;
    assert_true(vsn::sim::ProjectVisible(scene, b.camera,
                                         vsn::sim::WandMarkersAtTime(scene, tau)[lb.marker], &uv));
    worst_px = std::max(worst_px, (uv - lb.uv_true).norm());
    ++n;
  }
  std::printf("free-running sim: %d markers, worst %.2e px from the projection at their time\n", n,
              worst_px);
  assert_true(n > 1000 && worst_px < 1e-9);
  // Phases spread over the period, not a common trigger.
  for (const auto& k : sim.truth.clocks) assert_true(k.phase_s >= 0 && k.phase_s < P);
}

double RmsOf(const std::vector<double>& e) {
  double s = 0;
  int n = 0;
  for (double x : e) {
    if (x < 0) return 1e9;  // a camera left out
    s += x * x;
    ++n;
  }
  return n ? std::sqrt(s / n) : 1e9;
}

// Fastest marker speed of the scene's motion (m/s), at 1 ms steps.
double MaxSpeed(const vsn::sim::Scene& scene) {
  double best = 0;
  const double dt = 1e-3, end = scene.num_frames / scene.fps;
  auto prev = vsn::sim::WandMarkersAtTime(scene, 0);
  for (double t = dt; t < end; t += dt) {
    const auto cur = vsn::sim::WandMarkersAtTime(scene, t);
    for (size_t k = 0; k < cur.size(); ++k) best = std::max(best, (cur[k] - prev[k]).norm() / dt);
    prev = cur;
  }
  return best;
}

// The clock error at the middle of camera c's recording, in seconds: where
// the offset is determined (without rates a rate error tilts the map about
// it; the map's value at t = 0 extrapolates that tilt).
double ClockErrorAtMiddle(const vsn::CameraCalibration& cc, const vsn::ClockMap& truth,
                          const vsn::Dataset& ds, int c) {
  double lo = 1e300, hi = -1e300;
  for (const auto& b : ds.blobs)
    if (b.camera == c) {
      lo = std::min(lo, b.t);
      hi = std::max(hi, b.t);
    }
  const double tm = 0.5 * (lo + hi);
  return (1 + cc.time_rate) * tm + cc.time_offset_s - ((1 + truth.rate) * tm + truth.offset_s);
}

// Phases uniform over a period, +-50 ppm, +-2 s, wand up to 2.2 m/s, 0.2 px:
// offsets within 0.05 period and at their Cramer-Rao bound, centres within
// 1.3x theirs (vsncal crb --unsynchronized: UnsyncCrb on the noise-free
// twin), nearest-frame pairing far worse.
void test_unsynchronized_calibration(void**) {
  vsn::sim::Scene scene;
  vsn::sim::SimResult sim;
  assert_true(calibtest::Sim(std::string("ring:cameras=4,") + kFrames +
                                 ",unsync=1,rate_ppm=50,clock_offset=2,speed=1.6,noise=0.2,seed=3",
                             &scene, &sim));
  const double P = 1.0 / scene.fps;
  std::printf("wand up to %.2f m/s\n", MaxSpeed(scene));
  vsn::CalibrateOptions opt;
  vsn::UnsyncOptions uo;
  vsn::CalibrationResult r, nearest;
  vsn::UnsyncReport rep, bound;
  std::string err;
  assert_true(vsn::CalibrateUnsynchronized(sim.dataset, opt, uo, &r, &rep, &err));
  assert_true(r.all_calibrated);
  // The bound: the same problem at the truth (the noise-free twin solved).
  std::vector<vsn::MarkerObservation> labelled_true;
  for (const auto& b : sim.truth.blobs)
    if (b.marker >= 0 && b.marker <= 2)
      labelled_true.push_back({b.frame, b.camera, b.marker, b.uv_true});
  vsn::Dataset twin;
  double gap = 0;
  assert_true(vsn::NoiseFreeTwin(sim.dataset, labelled_true, &twin, &err));
  assert_true(vsn::UnsyncCrb(twin, sim.truth.cam_from_world, opt, uo,
                             scene.imperfections.pixel_noise, &bound, &gap, &err));
  std::printf("bound: noise-free solution %.2g mm from the truth\n", gap * 1e3);
  assert_true(gap < 1e-5);
  double se = 0, sb = 0;
  const std::vector<double> centre = calibtest::CentreErrorsInRef(r, sim);
  for (int c = 0; c < r.num_cameras; ++c) {
    if (c == r.reference_camera) continue;
    const vsn::ClockMap truth = TrueRelative(sim.truth, r.reference_camera, c);
    const auto& cc = r.cameras[c];
    const double e = ClockErrorAtMiddle(cc, truth, sim.dataset, c);
    const double b = bound.offset_std_s[c];
    const double cb = std::sqrt(bound.centre_cov_ref[c].trace());
    std::printf(
        "cam%d: offset %+.6f s (true %+.6f, coarse %+.6f); error at mid-recording %.4f "
        "periods, std %.4f, bound %.4f | centre %.3f mm, bound %.3f mm\n",
        c, cc.time_offset_s, truth.offset_s, rep.coarse[c].offset_s, e / P,
        cc.time_offset_std_s / P, b / P, centre[c] * 1e3, cb * 1e3);
    assert_true(cc.has_time);
    // Seconds found from the data (coarse), then refined: within the
    // issue's 0.05 period, at the bound, with a std that says so.
    assert_true(std::abs(rep.coarse[c].offset_s - truth.offset_s) < 2 * P);
    assert_true(std::abs(e) < 0.05 * P);
    assert_true(std::abs(e) < 3.5 * b);
    assert_true(std::abs(cc.time_offset_std_s / b - 1) < 0.2);
    se += centre[c] * centre[c];
    sb += cb * cb;
  }
  const double ratio = std::sqrt(se / sb);
  uo.nearest_only = true;
  assert_true(vsn::CalibrateUnsynchronized(sim.dataset, opt, uo, &nearest, nullptr, &err));
  const double en = RmsOf(calibtest::CentreErrorsInRef(nearest, sim));
  std::printf(
      "centre error RMS: continuous-time %.3f mm = %.2fx its bound %.3f mm; nearest-frame "
      "pairing %.3f mm; reprojection RMS %.4f px vs %.4f px\n",
      std::sqrt(se / (r.num_cameras - 1)) * 1e3, ratio, std::sqrt(sb / (r.num_cameras - 1)) * 1e3,
      en * std::sqrt(r.num_cameras / (r.num_cameras - 1.0)) * 1e3, r.reprojection_rms,
      nearest.reprojection_rms);
  assert_true(ratio < 1.3);
  assert_true(RmsOf(centre) < 0.5 * en);
}

void test_unsynchronized_on_triggered(void**) {
  vsn::sim::Scene scene;
  vsn::sim::SimResult sim;
  assert_true(calibtest::Sim(
      std::string("ring:cameras=4,") + kFrames + ",timestamps=1,noise=0.5,seed=5", &scene, &sim));
  const double P = 1.0 / scene.fps;
  vsn::CalibrateOptions opt;
  vsn::CalibrationResult sync, unsync;
  std::string err;
  assert_true(vsn::Calibrate(sim.dataset, opt, &sync, &err));
  assert_true(
      vsn::CalibrateUnsynchronized(sim.dataset, opt, vsn::UnsyncOptions(), &unsync, nullptr, &err));
  assert_true(unsync.all_calibrated);
  for (int c = 0; c < unsync.num_cameras; ++c) {
    const auto& cc = unsync.cameras[c];
    std::printf("cam%d: offset %+.3e s (%.4f periods, std %.4f), rate %+.1f ppm\n", c,
                cc.time_offset_s, cc.time_offset_s / P, cc.time_offset_std_s / P,
                cc.time_rate * 1e6);
    // Zero within its std (calibrated against the bound in the test above;
    // this slow wand at 0.5 px fixes the offsets to 0.08-0.10 period only).
    assert_true(std::abs(cc.time_offset_s) <= 3.5 * cc.time_offset_std_s);
    assert_true(cc.time_offset_std_s < 0.15 * P);
  }
  const double es = RmsOf(calibtest::CentreErrorsInRef(sync, sim));
  const double eu = RmsOf(calibtest::CentreErrorsInRef(unsync, sim));
  std::printf("triggered: centre error RMS synchronized %.3f mm, --unsynchronized %.3f mm\n",
              es * 1e3, eu * 1e3);
  assert_true(eu < 1.1 * es);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_blobs_csv_time),
      cmocka_unit_test(test_sim_free_running),
      cmocka_unit_test(test_unsynchronized_calibration),
      cmocka_unit_test(test_unsynchronized_on_triggered),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
