// The pairwise stage on large networks: the k-means++ pre-sample
// (PointSelectionOptions::max_candidates_per_k) is reproducible, still gives
// a well-spread subset and leaves small inputs alone; the partner limit
// (PairwiseOptions::max_partners_per_camera) skips pairs on a 16-camera ring
// with a reason, keeps the row-major order and the counts, calibrates the
// pairs it keeps exactly as CalibratePair does, and never disconnects the
// vision graph (4 twin cameras on a ring with a limit of 1: each camera's
// best partner is its twin, so the top pairs alone fall apart into 4
// components); a 14-camera chain still gets every neighbour pair. Also the
// RANSAC trial bound with very few inliers (ransac.h).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "host/lib/calib/pairwise.h"
#include "host/lib/estimators/point_selection.h"
#include "host/lib/estimators/ransac.h"
#include "host/lib/calib/wand_id.h"
#include "tools/vsnsim/sim.h"

#include "tests/cmocka_cxx.h"  // last

namespace {

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Clustered 4-D data: 95 % of the points in one corner, the rest spread out.
std::vector<Eigen::Vector4d> Clustered(int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> g(0, 1);
  std::vector<Eigen::Vector4d> x;
  for (int i = 0; i < n; ++i) {
    if (u(rng) < 0.95)
      x.push_back(
          Eigen::Vector4d(50 + 10 * g(rng), 60 + 10 * g(rng), 40 + 10 * g(rng), 70 + 10 * g(rng)));
    else
      x.push_back(Eigen::Vector4d(640 * u(rng), 480 * u(rng), 640 * u(rng), 480 * u(rng)));
  }
  return x;
}

// The RANSAC trial bound after a first model with few inliers: w^8 ~ 1e-21,
// where log(1 - p) rounds to 0 (it returned min_trials, and pair 23-36 of a
// 64-camera scene failed with "RANSAC failed (2 inliers)").
void test_ransac_trials_few_inliers(void** /*state*/) {
  assert_int_equal(vsn::RansacNumTrials(2.0 / 900, 8, 0.999, 20, 2000), 2000);
  assert_int_equal(vsn::RansacNumTrials(1e-300, 8, 0.999, 20, 2000), 2000);
  assert_int_equal(vsn::RansacNumTrials(0.999999, 8, 0.999, 20, 2000), 20);
  const int n = vsn::RansacNumTrials(0.3, 8, 0.999, 1, 1000000000);
  assert_true(std::abs(n - std::log(0.001) / std::log(1 - std::pow(0.3, 8))) < 1.0);
}

void test_presample(void** /*state*/) {
  const std::vector<Eigen::Vector4d> x = Clustered(20000, 9);
  vsn::PointSelectionOptions opt;
  opt.k = 100;
  opt.seed = 5;
  opt.max_candidates_per_k = 20;  // 2000 of the 20000 points enter the seeding
  auto t0 = std::chrono::steady_clock::now();
  const auto s1 = vsn::SelectPointsKMeansPP(x, opt);
  const double t_cap = Seconds(t0);
  // reproducible with the seed, another seed another subset
  assert_true(vsn::SelectPointsKMeansPP(x, opt) == s1);
  opt.seed = 6;
  assert_false(vsn::SelectPointsKMeansPP(x, opt) == s1);
  opt.seed = 5;
  // k distinct valid indices
  assert_int_equal(s1.size(), 100);
  std::vector<int> sorted = s1;
  std::sort(sorted.begin(), sorted.end());
  assert_true(std::unique(sorted.begin(), sorted.end()) == sorted.end());
  assert_true(sorted.front() >= 0 && sorted.back() < 20000);

  // spread: far better than a random subset, close to the seeding on all points
  opt.max_candidates_per_k = 0;
  t0 = std::chrono::steady_clock::now();
  const auto s_all = vsn::SelectPointsKMeansPP(x, opt);
  const double t_all = Seconds(t0);
  const double cov_cap = vsn::SelectionCoverage(x, s1);
  const double cov_all = vsn::SelectionCoverage(x, s_all);
  double cov_rand = 0;
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    opt.seed = seed;
    cov_rand += vsn::SelectionCoverage(x, vsn::SelectPointsRandom(20000, opt)) / 5;
  }
  std::printf(
      "coverage of 100 of 20000 points: pre-sample of 2000 %.1f px (%.3f s), all points %.1f px "
      "(%.3f s), random %.1f px\n",
      cov_cap, t_cap, cov_all, t_all, cov_rand);
  assert_true(cov_cap < 0.8 * cov_rand);
  assert_true(cov_cap < 1.3 * cov_all);

  // no more points than the cap: the pre-sample changes nothing
  const std::vector<Eigen::Vector4d> small(x.begin(), x.begin() + 1500);
  opt.seed = 3;
  opt.max_candidates_per_k = 20;
  const auto a = vsn::SelectPointsKMeansPP(small, opt);
  opt.max_candidates_per_k = 0;
  assert_true(vsn::SelectPointsKMeansPP(small, opt) == a);
}

struct Scene {
  vsn::Dataset ds;
  vsn::WandObservations obs;
};

Scene Simulated(const char* spec, double twins_m = 0) {
  vsn::sim::Scene scene;
  std::string err;
  if (!vsn::sim::PresetScene(spec, &scene, &err)) std::printf("%s\n", err.c_str());
  if (twins_m > 0) {
    // every camera gets a twin `twins_m` metres to its right, same
    // orientation: each camera's best partner is its twin
    const std::vector<vsn::sim::SimCamera> base = scene.cameras;
    scene.cameras.clear();
    for (const auto& c : base) {
      scene.cameras.push_back(c);
      vsn::sim::SimCamera t = c;
      t.name += "t";
      const Eigen::Vector3d right = c.cam_from_world.R().row(0).transpose();
      t.cam_from_world.translation -= c.cam_from_world.rotation * (twins_m * right);
      scene.cameras.push_back(t);
    }
  }
  vsn::sim::SimResult sim;
  if (!vsn::sim::Simulate(scene, &sim, &err)) std::printf("%s\n", err.c_str());
  Scene s;
  s.ds = std::move(sim.dataset);
  s.obs = vsn::IdentifyWand(s.ds, vsn::WandIdOptions(), nullptr);
  return s;
}

size_t PairIndex(int m, int a, int b) {
  return static_cast<size_t>(a) * (2 * m - a - 1) / 2 + (b - a - 1);
}

// Connected components of the graph of the pairs where keep(p) holds, over
// the cameras that share >= min_common frames with some camera.
int Components(int m, const std::vector<vsn::PairCalibration>& pairs, int min_common,
               bool (*keep)(const vsn::PairCalibration&, const void*), const void* ctx) {
  std::vector<int> parent(m);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int c) {
    while (parent[c] != c) c = parent[c] = parent[parent[c]];
    return c;
  };
  std::vector<char> eligible(m, 0);
  for (const auto& p : pairs) {
    if (p.num_common_frames >= min_common) eligible[p.cam_a] = eligible[p.cam_b] = 1;
    if (keep(p, ctx)) parent[find(p.cam_a)] = find(p.cam_b);
  }
  int n = 0;
  for (int c = 0; c < m; ++c) n += eligible[c] && find(c) == c;
  return n;
}

bool IsOk(const vsn::PairCalibration& p, const void*) {
  return p.ok;
}

// The pairs a limit of K would keep in its first round, from the counts.
struct TopK {
  int m, K, min_common;
  const std::vector<vsn::PairCalibration>* pairs;
  bool Kept(const vsn::PairCalibration& p) const {
    if (p.num_common_frames < min_common) return false;
    for (int c : {p.cam_a, p.cam_b}) {
      int better = 0;  // partners of c ranked above this pair (more frames, then index)
      const size_t self = PairIndex(m, p.cam_a, p.cam_b);
      for (int o = 0; o < m; ++o) {
        if (o == c) continue;
        const size_t i = PairIndex(m, std::min(c, o), std::max(c, o));
        const int n = (*pairs)[i].num_common_frames;
        better += n > p.num_common_frames || (n == p.num_common_frames && i < self);
      }
      if (better < K) return true;
    }
    return false;
  }
};

bool InTopK(const vsn::PairCalibration& p, const void* ctx) {
  return static_cast<const TopK*>(ctx)->Kept(p);
}

void CheckOrder(int m, const std::vector<vsn::PairCalibration>& pairs) {
  assert_int_equal(pairs.size(), m * (m - 1) / 2);
  size_t i = 0;
  for (int a = 0; a < m; ++a)
    for (int b = a + 1; b < m; ++b, ++i) {
      assert_int_equal(pairs[i].cam_a, a);
      assert_int_equal(pairs[i].cam_b, b);
    }
}

void test_partner_limit_ring16(void** /*state*/) {
  const Scene s = Simulated("ring:cameras=16,frames=1200,seed=2");
  const int m = 16;
  vsn::PairwiseOptions opt;  // default limit: 12 partners
  opt.max_frames = 60;       // small subsets: this test is about which pairs, not accuracy
  const auto t0 = std::chrono::steady_clock::now();
  const auto pairs = vsn::CalibrateAllPairs(s.ds.cameras, s.obs, s.ds.wand, opt);
  const double secs = Seconds(t0);
  CheckOrder(m, pairs);
  int skipped = 0, ok = 0, tried = 0;
  const TopK top{m, opt.max_partners_per_camera, opt.min_common_frames, &pairs};
  for (const auto& p : pairs) {
    if (vsn::IsSkippedPair(p)) {
      ++skipped;
      // the reason names the limit and both cameras; the count is still there
      const std::string want =
          "skipped: not among the 12 pairs with most common frames of camera " +
          std::to_string(p.cam_a) + " or " + std::to_string(p.cam_b);
      if (p.why != want) std::printf("why: %s\n", p.why.c_str());
      assert_true(p.why == want);
      assert_false(p.ok);
      assert_true(p.num_common_frames >= opt.min_common_frames);
      assert_false(top.Kept(p));
    } else {
      ++tried;
      ok += p.ok;
    }
  }
  std::printf("ring16: %d pairs tried (%d ok), %d skipped, %.2f s\n", tried, ok, skipped, secs);
  assert_true(skipped > 0);
  for (const auto& p : pairs)
    if (top.Kept(p) && !p.ok) std::printf("pair %d-%d: %s\n", p.cam_a, p.cam_b, p.why.c_str());
  assert_int_equal(Components(m, pairs, opt.min_common_frames, IsOk, nullptr), 1);
  // a kept pair is calibrated exactly as CalibratePair alone does it
  for (const auto& ab : {std::make_pair(0, 1), std::make_pair(3, 4)}) {
    const auto& p = pairs[PairIndex(m, ab.first, ab.second)];
    assert_false(vsn::IsSkippedPair(p));
    vsn::PairCalibration alone;
    vsn::CalibratePair(s.ds.cameras, s.obs, ab.first, ab.second, s.ds.wand, opt, &alone);
    assert_true(alone.ok == p.ok && alone.num_common_frames == p.num_common_frames);
    assert_true(alone.b_from_a.translation == p.b_from_a.translation);
    assert_true(alone.rms_px == p.rms_px);
  }
}

void test_partner_limit_keeps_graph_connected(void** /*state*/) {
  const Scene s = Simulated("ring:cameras=4,frames=1200,seed=4", 0.4);
  const int m = 8;
  vsn::PairwiseOptions opt;
  opt.max_frames = 60;
  opt.max_partners_per_camera = 1;  // each camera's best partner only
  const auto pairs = vsn::CalibrateAllPairs(s.ds.cameras, s.obs, s.ds.wand, opt);
  CheckOrder(m, pairs);
  const TopK top{m, 1, opt.min_common_frames, &pairs};
  const int top_components = Components(m, pairs, opt.min_common_frames, InTopK, &top);
  const int ok_components = Components(m, pairs, opt.min_common_frames, IsOk, nullptr);
  int skipped = 0, tried = 0, beyond_top = 0;
  for (const auto& p : pairs) {
    skipped += vsn::IsSkippedPair(p);
    if (!vsn::IsSkippedPair(p) && p.num_common_frames >= opt.min_common_frames) {
      ++tried;
      beyond_top += !top.Kept(p);
    }
    if (p.num_common_frames >= opt.min_common_frames)
      std::printf("  %d-%d: %d common, %s %s\n", p.cam_a, p.cam_b, p.num_common_frames,
                  p.ok ? "ok" : "not ok", p.why.c_str());
  }
  std::printf(
      "4 twin cameras on a ring, limit 1: the top pairs alone form %d components; %d pairs tried "
      "(%d to join "
      "components), %d skipped; the ok pairs form %d component(s)\n",
      top_components, tried, beyond_top, skipped, ok_components);
  assert_true(top_components > 1);  // the scene does exercise the repair
  assert_true(beyond_top > 0);
  assert_true(skipped > 0);
  assert_int_equal(ok_components, 1);
}

void test_chain14_neighbours(void** /*state*/) {
  const Scene s = Simulated("chain:cameras=14,frames=6000,seed=4");
  const int m = 14;
  vsn::PairwiseOptions opt;  // defaults: the limit (12) is active for 14 cameras
  opt.max_frames = 60;
  const auto pairs = vsn::CalibrateAllPairs(s.ds.cameras, s.obs, s.ds.wand, opt);
  CheckOrder(m, pairs);
  int skipped = 0;
  for (const auto& p : pairs) {
    skipped += vsn::IsSkippedPair(p);
    if (p.num_common_frames > 0)
      std::printf("chain14 %d-%d: %d common, %s %s\n", p.cam_a, p.cam_b, p.num_common_frames,
                  p.ok ? "ok" : "not ok", p.why.c_str());
  }
  std::printf("chain14: %d pairs skipped\n", skipped);
  for (int a = 0; a + 1 < m; ++a) assert_true(pairs[PairIndex(m, a, a + 1)].ok);
  assert_int_equal(Components(m, pairs, opt.min_common_frames, IsOk, nullptr), 1);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_ransac_trials_few_inliers),
      cmocka_unit_test(test_presample),
      cmocka_unit_test(test_partner_limit_ring16),
      cmocka_unit_test(test_partner_limit_keeps_graph_connected),
      cmocka_unit_test(test_chain14_neighbours),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
