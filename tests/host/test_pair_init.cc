// pair_init.h, the second pairwise method (OpenCV's 5-point RANSAC, the wand's
// median length for the scale): Calibrate() uses it for every pair the full
// stage (pairwise.h) failed, and for all pairs with --fallback-pairwise. Each
// pair's relative pose against the simulator's truth; pairs sharing too few
// frames are refused with the reason; `only` restricts the pairs tried.
#include <cmath>
#include <cstdio>
#include <string>

#include "host/lib/calib/pair_init.h"
#include "host/lib/calib/wand_id.h"
#include "tests/host/calib_test_util.h"

#include "tests/cmocka_cxx.h"  // last

namespace {

double AngleDeg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return a.angularDistance(b) * 180.0 / M_PI;
}

void test_pairs_against_truth(void**) {
  vsn::sim::Scene scene;
  vsn::sim::SimResult sim;
  assert_true(calibtest::Sim("ring:cameras=4,frames=300,noise=0.3,seed=2", &scene, &sim));
  vsn::WandIdStats stats;
  const vsn::WandObservations views = vsn::IdentifyWand(sim.dataset, vsn::WandIdOptions(), &stats);
  vsn::PairInitOptions po;
  const std::vector<vsn::PairCalibration> pairs = vsn::InitialPairs(sim.dataset, views, po);
  int good = 0, weak = 0;
  for (const vsn::PairCalibration& p : pairs) {
    if (!p.ok) {
      std::printf("pair %d-%d: refused: %s\n", p.cam_a, p.cam_b, p.why.c_str());
      assert_false(p.why.empty());
      continue;
    }
    const vsn::Rigid3d truth =
        sim.truth.cam_from_world[p.cam_b] * sim.truth.cam_from_world[p.cam_a].Inverse();
    const double da = AngleDeg(p.b_from_a.rotation, truth.rotation);
    const double rel =
        (p.b_from_a.translation - truth.translation).norm() / truth.translation.norm();
    std::printf(
        "pair %d-%d: %d of %d frames reconstruct the wand, rms %.3f px, rotation %.4f deg, "
        "translation %.2f %% off\n",
        p.cam_a, p.cam_b, p.num_used_frames, p.num_common_frames, p.rms_px, da, 100 * rel);
    assert_true(p.rms_px > 0 && p.rms_px < 2.0);
    // A pose that reconstructs the wand in most frames is a start for the
    // global BA (no pairwise BA here): a few degrees, a few per cent. The
    // method also returns poses that reconstruct it in a few frames, some
    // far off (measured on this ring: 4 of 191 frames, 36 deg): the vision
    // graph prefers the full stage's pairs, and refusing them (tried) lost
    // pairs that the outlier scenes of test_calibrate_outliers need.
    if (2 * p.num_used_frames >= p.num_common_frames) {
      assert_true(da < 5.0);
      assert_true(rel < 0.05);
      ++good;
    } else {
      ++weak;
    }
  }
  std::printf("%d pairs reconstruct the wand in most frames, %d in few\n", good, weak);
  assert_true(good >= 1);

  // Only the pairs asked for.
  po.only = {{1, 2}};
  const std::vector<vsn::PairCalibration> one = vsn::InitialPairs(sim.dataset, views, po);
  int tried = 0;
  for (const auto& p : one) tried += (p.ok || !p.why.empty()) ? 1 : 0;
  assert_int_equal(one.size(), 1);
  assert_true(one[0].cam_a == 1 && one[0].cam_b == 2 && tried == 1);

  // Too few common frames: refused, saying how many.
  po.only.clear();
  po.min_common_frames = 100000;
  for (const auto& p : vsn::InitialPairs(sim.dataset, views, po)) {
    assert_false(p.ok);
    assert_true(p.why.find("common frames") != std::string::npos);
  }
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_pairs_against_truth),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
