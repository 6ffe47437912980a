// Calibrate() on data that look like real recordings, each against the
// Cramér-Rao bound of the same data (crb.h) and the ML residual level
// sigma * sqrt(1 - p/n):
//   - a sparse easyWand-style recording: 4 plumb_bob cameras 2560x1600, a
//     2-marker wand, 140 frames, sigma 1.5 px, pairs sharing 10-32 whole-wand
//     frames (the vision graph cannot chain it: incremental registration);
//   - paper8 with 2 % and 5 % spurious blobs and dropped markers (no camera
//     lost, the error within 1.3x the clean scene's bound);
//   - a camera whose pose chained in is wrong (registered again).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <tuple>

#include "host/lib/calibrate.h"
#include "host/lib/crb.h"
#include "tests/host/calib_test_util.h"

#include "tests/cmocka_cxx.h"  // last

namespace {

// RMS over the non-reference cameras of the centre errors and of the bound
// (both in the reference camera's frame).
struct Versus {
  double error_rms = 0, bound_rms = 0;
};

Versus AgainstBound(const vsn::CalibrationResult& r, const vsn::sim::SimResult& sim,
                    double sigma) {
  const auto& truth = sim.truth;
  std::vector<vsn::MarkerObservation> labelled;
  for (const auto& b : truth.blobs)
    if (b.marker >= 0 && b.marker < sim.dataset.wand.markers)
      labelled.push_back({b.frame, b.camera, b.marker, b.uv});
  std::sort(labelled.begin(), labelled.end(), [](const auto& a, const auto& b) {
    return std::tie(a.frame, a.camera, a.marker) < std::tie(b.frame, b.camera, b.marker);
  });
  const auto obs = vsn::EstimatorObservations(labelled, sim.dataset.wand.markers);
  vsn::CrbResult crb;
  std::string err;
  if (!vsn::ComputeCrb(sim.dataset.cameras, truth.cam_from_world, r.reference_camera,
                       sim.dataset.wand, truth.wand_frames, truth.wand_markers, obs, sigma, &crb,
                       &err)) {
    std::fprintf(stderr, "crb: %s\n", err.c_str());
    return {-1, -1};
  }
  const auto e = calibtest::CentreErrorsInRef(r, sim);
  Versus v;
  int n = 0;
  for (int c = 0; c < r.num_cameras; ++c) {
    if (c == r.reference_camera || e[c] < 0) continue;
    v.error_rms += e[c] * e[c];
    v.bound_rms += crb.center_rms[c] * crb.center_rms[c];
    ++n;
  }
  for (int c = 0; c < r.num_cameras; ++c)
    std::printf("    cam%d error %.3f mm bound %.3f mm obs %d\n", c, e[c] * 1e3,
                crb.center_rms[c] * 1e3, r.cameras[c].observations);
  v.error_rms = std::sqrt(v.error_rms / std::max(n, 1));
  v.bound_rms = std::sqrt(v.bound_rms / std::max(n, 1));
  return v;
}

bool Run(const vsn::sim::Scene& scene, vsn::sim::SimResult* sim, vsn::CalibrationResult* r) {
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
double RmsRatio(const vsn::CalibrationResult& r, double sigma) {
  const double ml = sigma * std::sqrt(1.0 - double(r.num_parameters) / r.num_residuals);
  return r.reprojection_rms_coord / ml;
}

vsn::sim::SimCamera PlumbBob(double f, const Eigen::Vector3d& at, const Eigen::Vector3d& look,
                             double k1) {
  vsn::sim::SimCamera c;
  c.camera.model = vsn::CameraModelId::kPlumbBob;
  c.camera.width = 2560;
  c.camera.height = 1600;
  c.camera.params = {f, f, 1280, 800, k1, 0.01, 0, 0, 0};
  // look-at pose: z towards `look`, image y down (world z up)
  const Eigen::Vector3d z = (look - at).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R;
  R.row(0) = x;
  R.row(1) = y;
  R.row(2) = z;
  c.cam_from_world = vsn::Rigid3d(R, -(R * at));
  return c;
}

// The sparse scene of seed `seed` (see the file comment).
vsn::sim::Scene SparseScene(int seed) {
  vsn::sim::Scene scene;
  std::string e;
  vsn::sim::PresetScene("ring:cameras=4,frames=140,clean=1,seed=" + std::to_string(seed), &scene,
                        &e);
  scene.cameras = {PlumbBob(3000, {-0.9, -1.8, 0.3}, {-0.6, 0, 0}, -0.05),
                   PlumbBob(3200, {0.9, -1.8, -0.2}, {0.6, 0, 0}, -0.04),
                   PlumbBob(2900, {0.2, 1.9, 0.4}, {0.0, 0, 0.1}, -0.06),
                   PlumbBob(3100, {-0.3, 0.3, 1.9}, {0.1, 0, 0}, -0.05)};
  scene.volume_min = Eigen::Vector3d(-2.0, -0.6, -0.6);
  scene.volume_max = Eigen::Vector3d(2.0, 0.6, 0.6);
  scene.wand.markers = 2;
  scene.wand.L_AB = 0.2896;
  scene.wand.L_BC = 0;
  scene.has_triangle = false;
  scene.fps = 10;
  scene.imperfections.pixel_noise = 1.5;
  scene.imperfections.drop_rate = 0.02;
  return scene;
}

// Pooled over 4 recordings (one has n - p of about 290: its RMS alone
// scatters by 4 %): every camera calibrated, the RMS at the ML value and the
// centres at the bound.
void test_sparse_two_marker(void**) {
  double ssr = 0, dof = 0, e2 = 0, b2 = 0;
  for (int seed = 3; seed < 7; ++seed) {
    vsn::sim::SimResult sim;
    vsn::CalibrationResult r;
    if (const char* dump = std::getenv("VSN_DUMP_SCENES")) {  // for debugging: the scene files
      std::string e;
      vsn::sim::WriteScene(std::string(dump) + "/sparse" + std::to_string(seed) + ".yaml",
                           SparseScene(seed), &e);
    }
    assert_true(Run(SparseScene(seed), &sim, &r));
    int few = 0;  // pairs below the vision graph's 30 common frames
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b) few += r.common_frames(a, b) < 30 ? 1 : 0;
    for (const auto& c : r.cameras)
      std::printf("  %d %s | %s\n", c.calibrated, c.init.c_str(), c.reason.c_str());
    assert_true(few >= 4);
    assert_true(r.all_calibrated);
    const Versus v = AgainstBound(r, sim, 1.5);
    std::printf("sparse 2-marker seed %d: centre error RMS %.3f mm, bound %.3f mm (%.2fx); "
                "RMS/ML %.3f (n %d, p %d)\n",
                seed, v.error_rms * 1e3, v.bound_rms * 1e3, v.error_rms / v.bound_rms,
                RmsRatio(r, 1.5), r.num_residuals, r.num_parameters);
    ssr += std::pow(r.reprojection_rms_coord, 2) * r.num_residuals;
    dof += r.num_residuals - r.num_parameters;
    e2 += v.error_rms * v.error_rms;
    b2 += v.bound_rms * v.bound_rms;
  }
  const double rms_ratio = std::sqrt(ssr / dof) / 1.5, crb_ratio = std::sqrt(e2 / b2);
  std::printf("sparse 2-marker, 4 recordings: RMS / ML %.3f, centre error / bound %.3f\n",
              rms_ratio, crb_ratio);
  assert_true(std::abs(rms_ratio - 1) < 0.05);
  assert_true(crb_ratio <= 1.3);
}

void test_paper8_outliers(void**) {
  double clean_bound = 0;
  for (const char* dirt : {"", ",spurious=0.02,drop=0.02", ",spurious=0.05,drop=0.05"}) {
    vsn::sim::Scene scene;
    std::string e;
    const std::string spec = std::string("paper8:frames=1500,seed=4,noise=0.5,clean=1") + dirt;
    assert_true(vsn::sim::PresetScene(spec, &scene, &e));
    vsn::sim::SimResult sim;
    vsn::CalibrationResult r;
    assert_true(Run(scene, &sim, &r));
    for (const auto& c : r.cameras)
      if (!c.calibrated) std::printf("  not calibrated: %s\n", c.reason.c_str());
    assert_true(r.all_calibrated);
    const Versus v = AgainstBound(r, sim, 0.5);
    if (clean_bound == 0) clean_bound = v.bound_rms;
    std::printf("paper8%s: centre error RMS %.3f mm, bound %.3f mm, clean bound %.3f mm; "
                "RMS/ML %.3f; outliers %zu\n",
                dirt, v.error_rms * 1e3, v.bound_rms * 1e3, clean_bound * 1e3, RmsRatio(r, 0.5),
                r.outliers.size());
    assert_true(v.error_rms <= 1.3 * clean_bound);
    assert_true(std::abs(RmsRatio(r, 0.5) - 1) < 0.05);
  }
}

// A wrong pairwise pose chained in for one camera (rotated 20 degrees): the
// camera is not lost and the network ends as with the right pose.
void test_wrong_chained_pose(void**) {
  double err[2];
  for (int wrong = 0; wrong < 2; ++wrong) {
    vsn::CalibrateOptions opt;
    vsn::sim::SimResult sim;
    vsn::sim::Scene scene;
    assert_true(calibtest::Sim("ring:cameras=6,frames=600,seed=8,noise=0.5", &scene, &sim));
    const auto views = calibtest::TruthFullViews(sim);
    auto pairs = calibtest::TruthPairs(sim, views, 0.05, 0.005);
    for (auto& p : pairs) {
      if (wrong && (p.cam_b == 3 || p.cam_a == 3)) {
        const Eigen::Quaterniond q(Eigen::AngleAxisd(20 * M_PI / 180, Eigen::Vector3d::UnitY()));
        p.b_from_a = vsn::Rigid3d(q * p.b_from_a.rotation, p.b_from_a.translation);
      }
    }
    vsn::CalibrationResult r;
    std::string e;
    assert_true(vsn::CalibrateFromPairs(sim.dataset, views, pairs, opt, &r, &e));
    for (const auto& c : r.cameras)
      std::printf("  %d %s | %s\n", c.calibrated, c.init.c_str(), c.reason.c_str());
    assert_true(r.all_calibrated);
    err[wrong] = AgainstBound(r, sim, 0.5).error_rms;
  }
  std::printf("wrong chained pose: centre error RMS %.3f mm (right pose: %.3f mm)\n",
              err[1] * 1e3, err[0] * 1e3);
  assert_true(err[1] <= 1.05 * err[0]);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_sparse_two_marker),
      cmocka_unit_test(test_paper8_outliers),
      cmocka_unit_test(test_wrong_chained_pose),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
