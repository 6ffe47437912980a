// The whole pipeline, Calibrate() from unlabelled blobs, on simulator scenes:
// a chain of 6 cameras where only neighbours overlap, spurious blobs and
// dropped markers against the clean result, and a 2-marker wand.
#include <cmath>
#include <cstdio>

#include "host/lib/calib/calibrate.h"
#include "tests/host/calib_test_util.h"

#include "tests/cmocka_cxx.h"  // last

namespace {

using calibtest::Max;

double RmsOf(const std::vector<double>& e) {
  double s = 0;
  int n = 0;
  for (double x : e) {
    if (x < 0) continue;
    s += x * x;
    ++n;
  }
  return n ? std::sqrt(s / n) : -1;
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

void test_chain_of_six(void**) {
  vsn::sim::Scene scene;
  std::string err;
  assert_true(vsn::sim::PresetScene("chain:cameras=6,seed=4", &scene, &err));
  vsn::sim::SimResult sim;
  vsn::CalibrationResult r;
  assert_true(Run(scene, &sim, &r));
  for (const auto& c : r.cameras) std::printf("  %d %s\n", c.calibrated, c.reason.c_str());
  assert_true(r.all_calibrated);
  const auto e = calibtest::CentreErrorsInRef(r, sim);
  std::printf("chain6: centre error RMS %.3f mm, max %.3f mm; rms %.4f px; per-camera rms",
              RmsOf(e) * 1e3, Max(e) * 1e3, r.reprojection_rms);
  for (const auto& c : r.cameras) std::printf(" %.3f", c.rms_px);
  std::printf("\n");
  // Every camera to the same standard: per-camera RMS within 20 % of the
  // overall, centres within 5 mm over a 6 m chain at 0.2 px.
  for (const auto& c : r.cameras) assert_true(std::abs(c.rms_px / r.reprojection_rms - 1) < 0.2);
  assert_true(Max(e) < 5e-3);
}

void test_spurious_and_dropped(void**) {
  double err[2], rms[2];
  for (int dirty = 0; dirty < 2; ++dirty) {
    vsn::sim::Scene scene;
    std::string e;
    const std::string spec = dirty ? "ring:cameras=4,frames=400,seed=3,spurious=0.02,drop=0.02"
                                   : "ring:cameras=4,frames=400,seed=3";
    assert_true(vsn::sim::PresetScene(spec, &scene, &e));
    vsn::sim::SimResult sim;
    vsn::CalibrationResult r;
    assert_true(Run(scene, &sim, &r));
    assert_true(r.all_calibrated);
    err[dirty] = RmsOf(calibtest::CentreErrorsInRef(r, sim));
    rms[dirty] = r.reprojection_rms;
    std::printf("%s: centre error RMS %.3f mm, reprojection RMS %.4f px, outliers %zu\n",
                dirty ? "2 pct spurious + 2 pct dropped" : "clean", err[dirty] * 1e3, rms[dirty],
                r.outliers.size());
  }
  assert_true(err[1] <= 1.1 * err[0]);
  assert_true(std::abs(rms[1] / rms[0] - 1) < 0.1);
}

void test_two_marker_wand(void**) {
  vsn::sim::Scene scene;
  std::string e;
  assert_true(vsn::sim::PresetScene("ring:cameras=4,frames=400,seed=6", &scene, &e));
  scene.wand.markers = 2;
  scene.wand.L_AB = 0.5;
  scene.wand.L_BC = 0;
  vsn::sim::SimResult sim;
  vsn::CalibrationResult r;
  assert_true(Run(scene, &sim, &r));
  for (const auto& c : r.cameras) std::printf("  %d %s\n", c.calibrated, c.reason.c_str());
  assert_true(r.all_calibrated);
  const auto err = calibtest::CentreErrorsInRef(r, sim);
  std::printf("2-marker wand: centre error RMS %.3f mm, reprojection RMS %.4f px, eps_d %.3f mm\n",
              RmsOf(err) * 1e3, r.reprojection_rms, r.wand_length_rms * 1e3);
  assert_true(r.reprojection_rms < 0.5);
  assert_true(Max(err) < 0.03);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_chain_of_six),
      cmocka_unit_test(test_spurious_and_dropped),
      cmocka_unit_test(test_two_marker_wand),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
