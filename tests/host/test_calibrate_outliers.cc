// Calibrate() under outliers: paper8 with 2 % and 5 % spurious blobs, dropped
// and misplaced markers (no camera lost, the error within 1.3x the clean
// scene's bound), and a wrong pairwise pose chained in.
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

void test_paper8_outliers(void**) {
  double clean_bound = 0;
  for (const char* dirt :
       {"", ",spurious=0.02,drop=0.02,misplaced=0.02", ",spurious=0.05,drop=0.05,misplaced=0.05"}) {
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
    const Versus v = AgainstBound(r, sim, scene, 0.5);
    if (clean_bound == 0) clean_bound = v.bound_rms;
    std::printf(
        "paper8%s: centre error RMS %.3f mm, bound %.3f mm, clean bound %.3f mm; "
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
    err[wrong] = AgainstBound(r, sim, scene, 0.5).error_rms;
  }
  std::printf("wrong chained pose: centre error RMS %.3f mm (right pose: %.3f mm)\n", err[1] * 1e3,
              err[0] * 1e3);
  assert_true(err[1] <= 1.05 * err[0]);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_paper8_outliers),
      cmocka_unit_test(test_wrong_chained_pose),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
