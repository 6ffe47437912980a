// Calibrate() where one camera is weakly determined: the annex camera linked
// through one ring camera, far away (1.5x its bound), and intrinsics that are
// only guesses (every focal length 2 % off, the focal lengths refined).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <tuple>

#include "host/lib/calib/calibrate.h"
#include "host/lib/calib/crb.h"
#include "tests/host/calib_test_util.h"
#include "tests/host/real_data_util.h"

#include "tests/cmocka_cxx.h"  // last

namespace {

using realtest::AgainstBound;
using realtest::Preset;
using realtest::RmsRatio;
using realtest::Run;
using realtest::Versus;

// A camera in an annex that overlaps one ring camera only and sees the wand
// far away (sigma 1 px): its far, noisy frames are its information.
void test_weakly_linked_camera(void**) {
  const vsn::sim::Scene scene = Preset("annex:seed=1");
  vsn::sim::SimResult sim;
  vsn::CalibrationResult r;
  assert_true(Run(scene, &sim, &r));
  assert_true(r.all_calibrated);
  const Versus v = AgainstBound(r, sim, scene, 1.0);
  const int annex = r.num_cameras - 1;
  std::printf(
      "annex camera: centre error %.3f mm, bound %.3f mm (%.2fx), %d observations; "
      "ring: %.3f mm RMS against %.3f mm\n",
      v.error[annex] * 1e3, v.bound[annex] * 1e3, v.error[annex] / v.bound[annex],
      r.cameras[annex].observations, v.error_rms * 1e3, v.bound_rms * 1e3);
  assert_true(v.error[annex] <= 1.5 * v.bound[annex]);
  assert_true(std::abs(RmsRatio(r, 1.0) - 1) < 0.05);
}

// Intrinsics that are only guesses: every focal length 2 % off, only the
// focal lengths refined: centres within 1.3x the bound with the focal
// lengths free, each focal length within 3 sigma of the truth.
void test_focal_lengths_refined(void**) {
  const vsn::sim::Scene scene = Preset("paper8:frames=1500,seed=3,intrinsics_error=0.02");
  vsn::sim::SimResult sim;
  std::string e;
  assert_true(vsn::sim::Simulate(scene, &sim, &e));
  vsn::CalibrateOptions opt;
  opt.refine_intrinsics = vsn::kIntrinsicsFocal;
  vsn::CalibrationResult r;
  assert_true(vsn::Calibrate(sim.dataset, opt, &r, &e));
  assert_true(r.all_calibrated);
  const Versus v = AgainstBound(r, sim, scene, 0.2, "focal");
  int worst_sigmas_x100 = 0;
  for (int c = 0; c < r.num_cameras; ++c) {
    const auto& idx = v.crb.intrinsic_index[c];
    for (size_t k = 0; k < idx.size(); ++k) {
      const double truth = scene.cameras[c].camera.params[idx[k]];
      const double est = r.cameras[c].camera.params[idx[k]];
      const double given = sim.dataset.cameras[c].params[idx[k]];
      const double sd = std::sqrt(v.crb.intrinsic_cov[c](k, k));
      std::printf("  cam%d param %d: given %.2f, estimate %.3f, truth %.3f (%.2f sigma of %.3f)\n",
                  c, idx[k], given, est, truth, std::abs(est - truth) / sd, sd);
      worst_sigmas_x100 = std::max(worst_sigmas_x100, int(100 * std::abs(est - truth) / sd));
    }
  }
  std::printf(
      "focal lengths refined: centre error RMS %.3f mm, bound (focal free) %.3f mm "
      "(%.2fx); worst focal length %.2f sigma\n",
      v.error_rms * 1e3, v.bound_rms * 1e3, v.error_rms / v.bound_rms, worst_sigmas_x100 / 100.0);
  assert_true(v.error_rms <= 1.3 * v.bound_rms);
  assert_true(worst_sigmas_x100 <= 300);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_weakly_linked_camera),
      cmocka_unit_test(test_focal_lengths_refined),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
