// Pairwise calibration on synthetic rigs: exact on noise-free data (fisheye
// and pinhole, 3- and 2-marker wands), reasonable under 0.5 px noise, a clear
// reason for a pair with too few frames; the k-means++ point selection:
// reproducible, better spread than a random subset, and its effect on the
// pairwise accuracy and speed against a random subset and all frames.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "host/lib/calib/pairwise.h"
#include "host/lib/estimators/point_selection.h"
#include "host/lib/calib/wand_id.h"
#include "tests/host/synth_rig.h"
#include "tools/vsnsim/sim.h"

#include "tests/cmocka_cxx.h"  // last

namespace {

vsn::WandSpec Wand3() {
  vsn::WandSpec w;
  w.markers = 3;
  w.L_AB = 0.2;
  w.L_BC = 0.4;
  return w;
}

struct PoseError {
  double rot;       // rad
  double baseline;  // relative
  double center;    // m, camera b's centre in a's frame
};

PoseError Compare(const synth::Rig& rig, int a, int b, const vsn::Rigid3d& b_from_a) {
  const vsn::Rigid3d truth = rig.cam_from_world[b] * rig.cam_from_world[a].Inverse();
  PoseError e;
  e.rot = b_from_a.rotation.angularDistance(truth.rotation);
  e.baseline =
      std::abs(b_from_a.translation.norm() - truth.translation.norm()) / truth.translation.norm();
  e.center = (b_from_a.Center() - truth.Center()).norm();
  return e;
}

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void CheckNoiseFree(const vsn::Camera& cam, const char* name) {
  const synth::Rig rig = synth::Ring(4, cam);
  synth::SimOptions so;
  so.frames = 300;
  so.spurious_rate = 0.05;
  const synth::Sim s = synth::Simulate(rig, Wand3(), so);
  const vsn::WandObservations obs = vsn::IdentifyWand(s.ds, vsn::WandIdOptions(), nullptr);
  vsn::PairwiseOptions opt;
  opt.pixel_sigma = 0.1;
  vsn::PairCalibration pc;
  assert_true(vsn::CalibratePair(s.ds.cameras, obs, 0, 1, s.ds.wand, opt, &pc));
  const PoseError e = Compare(rig, 0, 1, pc.b_from_a);
  std::printf(
      "%s noise-free: %d common, %d used, rms %.2e px, rotation %.2e rad, baseline %.2e "
      "relative\n",
      name, pc.num_common_frames, pc.num_used_frames, pc.rms_px, e.rot, e.baseline);
  assert_true(pc.ok && pc.cam_a == 0 && pc.cam_b == 1);
  assert_true(e.rot < 1e-6);
  assert_true(e.baseline < 1e-6);
  assert_true(pc.rms_px < 1e-3);
}

void test_noise_free_fisheye(void** /*state*/) {
  CheckNoiseFree(synth::PaperFisheye(), "paper fisheye");
}
void test_noise_free_pinhole(void** /*state*/) {
  CheckNoiseFree(synth::Pinhole(), "pinhole");
}

void test_noisy_and_too_few(void** /*state*/) {
  const synth::Rig rig = synth::Ring(4, synth::PaperFisheye());
  synth::SimOptions so;
  so.frames = 400;
  so.noise_px = 0.5;
  so.spurious_rate = 0.05;
  const synth::Sim s = synth::Simulate(rig, Wand3(), so);
  const vsn::WandObservations obs = vsn::IdentifyWand(s.ds, vsn::WandIdOptions(), nullptr);
  vsn::PairwiseOptions opt;
  opt.pixel_sigma = 0.5;
  vsn::PairCalibration pc;
  assert_true(vsn::CalibratePair(s.ds.cameras, obs, 0, 1, s.ds.wand, opt, &pc));
  const PoseError e = Compare(rig, 0, 1, pc.b_from_a);
  std::printf(
      "paper fisheye 0.5 px: %d common, %d used, rms %.3f px, rotation %.2e rad, "
      "baseline %.2e relative, centre %.2f mm\n",
      pc.num_common_frames, pc.num_used_frames, pc.rms_px, e.rot, e.baseline, 1e3 * e.center);
  assert_true(e.rot < 3e-3);
  assert_true(e.baseline < 0.01);
  // 2-D RMS of sigma = 0.5 per axis is about 0.5 sqrt(2) less the fitted dof
  assert_true(pc.rms_px > 0.4 && pc.rms_px < 0.8);

  // too few common frames: a reason
  opt.min_common_frames = 100000;
  assert_false(vsn::CalibratePair(s.ds.cameras, obs, 0, 1, s.ds.wand, opt, &pc));
  assert_false(pc.ok);
  std::printf("too few: %s\n", pc.why.c_str());
  assert_non_null(strstr(pc.why.c_str(), "common frames (need 100000)"));
  // a bad pair
  assert_false(vsn::CalibratePair(s.ds.cameras, obs, 1, 1, s.ds.wand, opt, &pc));
  assert_non_null(strstr(pc.why.c_str(), "bad camera pair"));
}

void test_all_pairs(void** /*state*/) {
  const synth::Rig rig = synth::Ring(4, synth::Pinhole());
  synth::SimOptions so;
  so.frames = 300;
  so.noise_px = 0.3;
  const synth::Sim s = synth::Simulate(rig, Wand3(), so);
  const vsn::WandObservations obs = vsn::IdentifyWand(s.ds, vsn::WandIdOptions(), nullptr);
  vsn::PairwiseOptions opt;
  opt.pixel_sigma = 0.3;
  const auto t0 = std::chrono::steady_clock::now();
  const auto pairs = vsn::CalibrateAllPairs(s.ds.cameras, obs, s.ds.wand, opt);
  std::printf("all 6 pairs in %.3f s\n", Seconds(t0));
  assert_int_equal(pairs.size(), 6);
  int i = 0;
  for (int a = 0; a < 4; ++a) {
    for (int b = a + 1; b < 4; ++b, ++i) {
      const auto& pc = pairs[i];
      assert_int_equal(pc.cam_a, a);
      assert_int_equal(pc.cam_b, b);
      if (!pc.ok) std::printf("pair %d-%d: %s\n", a, b, pc.why.c_str());
      assert_true(pc.ok);
      const PoseError e = Compare(rig, a, b, pc.b_from_a);
      std::printf("pair %d-%d: %d common, rms %.3f px, rotation %.2e, baseline %.2e\n", a, b,
                  pc.num_common_frames, pc.rms_px, e.rot, e.baseline);
      assert_true(e.rot < 3e-3 && e.baseline < 0.01);
    }
  }
}

void test_two_marker_pair(void** /*state*/) {
  vsn::WandSpec w;
  w.markers = 2;
  w.L_AB = 0.5;
  const synth::Rig rig = synth::Ring(4, synth::PaperFisheye());
  synth::SimOptions so;
  so.frames = 300;
  const synth::Sim s = synth::Simulate(rig, w, so);
  const vsn::WandObservations obs = vsn::IdentifyWand(s.ds, vsn::WandIdOptions(), nullptr);
  assert_true(obs.labels_ambiguous);
  vsn::PairwiseOptions opt;
  opt.pixel_sigma = 0.1;
  vsn::PairCalibration pc;
  assert_true(vsn::CalibratePair(s.ds.cameras, obs, 0, 1, s.ds.wand, opt, &pc));
  const PoseError e = Compare(rig, 0, 1, pc.b_from_a);
  std::printf(
      "2-marker noise-free: %d common, %d used, %zu swapped, rms %.2e px, rotation %.2e, "
      "baseline %.2e\n",
      pc.num_common_frames, pc.num_used_frames, pc.b_swapped.size(), pc.rms_px, e.rot, e.baseline);
  assert_true(e.rot < 1e-6 && e.baseline < 1e-6);
  // the swaps agree with the truth: marker 0 of camera a and b are the same
  // wand marker exactly when the frame is not listed
  int checked = 0;
  for (size_t i = 0; i + 1 < obs.obs.size(); i += 2) {
    const auto& o = obs.obs[i];
    if (o.camera != 0) continue;
    const bool listed =
        std::find(pc.b_swapped.begin(), pc.b_swapped.end(), o.frame) != pc.b_swapped.end();
    if (!listed) continue;
    // camera b's marker 0 in this frame
    for (size_t j = 0; j + 1 < obs.obs.size(); j += 2) {
      const auto& ob = obs.obs[j];
      if (ob.frame != o.frame || ob.camera != 1) continue;
      const auto& mk = s.markers[o.frame];
      Eigen::Vector2d pa, pb;
      assert_true(rig.cameras[0].ImgFromCam(rig.cam_from_world[0] * mk[0], &pa));
      assert_true(rig.cameras[1].ImgFromCam(rig.cam_from_world[1] * mk[0], &pb));
      const bool a_is_A = (o.uv - pa).norm() < 1e-6, b_is_A = (ob.uv - pb).norm() < 1e-6;
      assert_true(a_is_A != b_is_A);
      ++checked;
    }
  }
  assert_true(checked > 0);
}

void test_point_selection(void** /*state*/) {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> g(0, 1);
  // clustered data: most points in one corner, a few spread out
  std::vector<Eigen::Vector4d> x;
  for (int i = 0; i < 3000; ++i) {
    if (u(rng) < 0.8)
      x.push_back(
          Eigen::Vector4d(50 + 10 * g(rng), 60 + 10 * g(rng), 40 + 10 * g(rng), 70 + 10 * g(rng)));
    else
      x.push_back(Eigen::Vector4d(640 * u(rng), 480 * u(rng), 640 * u(rng), 480 * u(rng)));
  }
  vsn::PointSelectionOptions opt;
  opt.k = 100;
  opt.seed = 5;
  const auto s1 = vsn::SelectPointsKMeansPP(x, opt);
  const auto s2 = vsn::SelectPointsKMeansPP(x, opt);
  assert_true(s1 == s2);
  assert_int_equal(s1.size(), 100);
  std::vector<int> sorted = s1;
  std::sort(sorted.begin(), sorted.end());
  assert_true(std::unique(sorted.begin(), sorted.end()) == sorted.end());
  opt.seed = 6;
  assert_false(vsn::SelectPointsKMeansPP(x, opt) == s1);
  const double cov_km = vsn::SelectionCoverage(x, s1);
  double cov_rand = 0;
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    opt.seed = seed;
    cov_rand += vsn::SelectionCoverage(x, vsn::SelectPointsRandom(3000, opt)) / 5;
  }
  std::printf(
      "coverage (mean distance to the nearest selected point): k-means++ %.1f px, "
      "random %.1f px\n",
      cov_km, cov_rand);
  assert_true(cov_km < 0.8 * cov_rand);
  // fewer points than k: all of them
  opt.k = 5000;
  assert_int_equal(vsn::SelectPointsKMeansPP(x, opt).size(), 3000);
  // duplicates only: still k distinct indices
  std::vector<Eigen::Vector4d> same(20, Eigen::Vector4d::Ones());
  opt.k = 10;
  auto sd = vsn::SelectPointsKMeansPP(same, opt);
  std::sort(sd.begin(), sd.end());
  assert_int_equal(sd.size(), 10);
  assert_true(std::unique(sd.begin(), sd.end()) == sd.end());
}

// k-means++ subset vs random subset vs all frames: pose accuracy and time.
void test_selection_comparison(void** /*state*/) {
  const synth::Rig rig = synth::Ring(4, synth::PaperFisheye());
  synth::SimOptions so;
  so.frames = 1000;
  so.noise_px = 1.0;
  so.seed = 21;
  const synth::Sim s = synth::Simulate(rig, Wand3(), so);
  const vsn::WandObservations obs = vsn::IdentifyWand(s.ds, vsn::WandIdOptions(), nullptr);
  struct Mode {
    const char* name;
    vsn::PairSelection sel;
  } modes[] = {{"k-means++", vsn::PairSelection::kKMeansPP},
               {"random", vsn::PairSelection::kRandom},
               {"all", vsn::PairSelection::kAll}};
  const int kSeeds = 3;
  for (const Mode& m : modes) {
    double rot = 0, base = 0, cen = 0, secs = 0;
    int n = 0;
    for (int seed = 1; seed <= kSeeds; ++seed) {
      vsn::PairwiseOptions opt;
      opt.pixel_sigma = 1.0;
      opt.max_frames = 60;
      opt.selection = m.sel;
      opt.seed = seed;
      for (int a = 0; a < 4; ++a) {
        const int b = (a + 1) % 4;
        vsn::PairCalibration pc;
        const auto t0 = std::chrono::steady_clock::now();
        const bool ok = vsn::CalibratePair(s.ds.cameras, obs, a, b, s.ds.wand, opt, &pc);
        secs += Seconds(t0);
        assert_true(ok);
        const PoseError e = Compare(rig, a, b, pc.b_from_a);
        rot += e.rot * e.rot;
        base += e.baseline * e.baseline;
        cen += e.center * e.center;
        ++n;
      }
      if (m.sel == vsn::PairSelection::kAll) break;  // seeds only move RANSAC
    }
    std::printf(
        "selection %-9s (60 of ~1000 frames, 1 px): RMS rotation error %.2e rad, "
        "baseline %.2e, centre %.2f mm; %.1f ms per pair\n",
        m.name, std::sqrt(rot / n), std::sqrt(base / n), 1e3 * std::sqrt(cen / n), 1e3 * secs / n);
  }
}

}  // namespace

// The annex preset's far pair 6-12 (camera 12 linked through camera 6 only):
// the simulated scene, its identified wand views and the true b_from_a.
struct AnnexPair {
  vsn::sim::SimResult sim;
  vsn::WandObservations views;
  vsn::Rigid3d truth;
  static constexpr int a = 6, b = 12;
};
AnnexPair SimulateAnnexPair(const std::string& spec) {
  AnnexPair p;
  vsn::sim::Scene scene;
  std::string err;
  assert_true(vsn::sim::PresetScene(spec, &scene, &err));
  assert_true(vsn::sim::Simulate(scene, &p.sim, &err));
  vsn::WandIdStats stats;
  p.views = vsn::IdentifyWand(p.sim.dataset, vsn::WandIdOptions(), &stats);
  p.truth = p.sim.truth.cam_from_world[p.b] * p.sim.truth.cam_from_world[p.a].Inverse();
  return p;
}

// A far camera that overlaps one other camera only (the annex preset): both
// see the wand in a narrow cone, where the epipolar fit alone accepts poses
// tens of degrees off. On seed 3 the first RANSAC run of pair 6-12 gave one
// 72 deg off (camera 12 then 7.2 m off); the wand's rigidity picks the right
// one. Every seed of the pair must come within a few degrees of the truth.
void test_far_pair_wand_rigidity(void** /*state*/) {
  const AnnexPair pair = SimulateAnnexPair("annex:seed=3");
  const vsn::sim::SimResult& sim = pair.sim;
  const vsn::WandObservations& w = pair.views;
  const int a = pair.a, b = pair.b;
  const vsn::Rigid3d& truth = pair.truth;
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    vsn::PairwiseOptions o;
    o.seed = seed;
    vsn::PairCalibration p;
    assert_true(vsn::CalibratePair(sim.dataset.cameras, w, a, b, sim.dataset.wand, o, &p));
    const double deg =
        Eigen::AngleAxisd(p.b_from_a.rotation * truth.rotation.conjugate()).angle() * 180 / M_PI;
    const double centre_m = (p.b_from_a.Center() - truth.Center()).norm();
    std::printf(
        "annex seed 3, pair 6-12, RANSAC seed %d: rotation %.2f deg, centre %.3f m off "
        "(%.1f m away), rms %.3f px, %d of %d frames\n",
        static_cast<int>(seed), deg, centre_m, truth.Center().norm(), p.rms_px, p.num_used_frames,
        p.num_common_frames);
    assert_true(deg < 3.0);
    assert_true(centre_m < 0.5);
  }
}

// The same pair on annex seed 1: with RANSAC seeds 5 and 9 the first 8 runs
// all land in wrong basins (80.8 and 76.6 deg off, their wand lengths
// inconsistent); the further runs, taken while no pose has consistent
// lengths, find the right one (measured 1.12 and 0.56 deg).
void test_far_pair_more_starts(void** /*state*/) {
  const AnnexPair pair = SimulateAnnexPair("annex:seed=1");
  const vsn::sim::SimResult& sim = pair.sim;
  const vsn::WandObservations& w = pair.views;
  const int a = pair.a, b = pair.b;
  const vsn::Rigid3d& truth = pair.truth;
  auto degrees_off = [&](const vsn::PairwiseOptions& o) {
    vsn::PairCalibration p;
    if (!vsn::CalibratePair(sim.dataset.cameras, w, a, b, sim.dataset.wand, o, &p)) return 180.0;
    return Eigen::AngleAxisd(p.b_from_a.rotation * truth.rotation.conjugate()).angle() * 180 / M_PI;
  };
  for (uint64_t seed : {5, 9}) {
    vsn::PairwiseOptions o;
    o.seed = seed;
    const double now = degrees_off(o);
    o.ransac_max_starts = o.ransac_starts;  // the 8 runs alone
    const double eight = degrees_off(o);
    std::printf("annex seed 1, pair 6-12, RANSAC seed %d: %.2f deg off (8 runs alone: %.2f deg)\n",
                static_cast<int>(seed), now, eight);
    assert_true(eight > 30.0);  // the failure is still there without the further runs
    assert_true(now < 3.0);
  }
}

// Annex seed 2's pair 6-12 is harder: most RANSAC runs give poses 16-60 deg
// off, and the smallest median wand-length error can belong to a wrong
// basin (RANSAC seeds 10, 22 and 34: the pair ended 34 deg off, failed, and
// 135 deg off when that alone chose). An unconfirmed pair runs its pairwise
// BA from the 3 best distinct candidates and keeps the lowest RMS: 9.8,
// 22.5 and 10.9 deg, which the global BA then refines.
void test_far_pair_ba_candidates(void** /*state*/) {
  const AnnexPair pair = SimulateAnnexPair("annex:seed=2");
  const vsn::sim::SimResult& sim = pair.sim;
  for (uint64_t seed : {10, 22, 34}) {
    vsn::PairwiseOptions o;
    o.seed = seed;
    vsn::PairCalibration p;
    assert_true(vsn::CalibratePair(sim.dataset.cameras, pair.views, pair.a, pair.b,
                                   sim.dataset.wand, o, &p));
    const double deg =
        Eigen::AngleAxisd(p.b_from_a.rotation * pair.truth.rotation.conjugate()).angle() * 180 /
        M_PI;
    std::printf("annex seed 2, pair 6-12, RANSAC seed %d: %.2f deg off, rms %.3f px\n",
                static_cast<int>(seed), deg, p.rms_px);
    assert_true(deg < 30.0);
  }
}

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_noise_free_fisheye),     cmocka_unit_test(test_noise_free_pinhole),
      cmocka_unit_test(test_noisy_and_too_few),      cmocka_unit_test(test_all_pairs),
      cmocka_unit_test(test_two_marker_pair),        cmocka_unit_test(test_point_selection),
      cmocka_unit_test(test_selection_comparison),   cmocka_unit_test(test_far_pair_wand_rigidity),
      cmocka_unit_test(test_far_pair_ba_candidates), cmocka_unit_test(test_far_pair_more_starts),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
