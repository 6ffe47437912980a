// Essential matrix on unit bearings: exact on noise-free data, robust to
// outliers inside the seeded RANSAC, reproducible, correct on wide-angle
// fisheye bearings; Theorem 1's four decompositions and cheirality.
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "host/lib/estimators/essential.h"
#include "tests/host/synth_rig.h"

#include "tests/cmocka_cxx.h"  // last

namespace {

struct PairData {
  vsn::Rigid3d b_from_a;
  std::vector<Eigen::Vector3d> xa, xb;
  std::vector<char> outlier;
};

// Points in front of two cameras `baseline` apart, converging; bearings with
// angular noise `sigma` (radians, per axis) and a fraction of random outliers.
// When `wide`, the points fill a cone of about 80 degrees half-angle around
// camera a's axis (fisheye-like bearings).
PairData MakePair(int n, double sigma, double outlier_frac, bool wide, uint64_t seed) {
  PairData d;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0, 1);
  std::normal_distribution<double> g(0, 1);
  const Eigen::Quaterniond q(
      Eigen::AngleAxisd(wide ? 0.5 : 0.35, Eigen::Vector3d(0.1, 1.0, 0.2).normalized()));
  d.b_from_a = vsn::Rigid3d(q, Eigen::Vector3d(-0.9, 0.05, 0.2));
  auto perturb = [&](const Eigen::Vector3d& v) {
    Eigen::Vector3d a = v.unitOrthogonal(), b = v.cross(a);
    return (v + sigma * (g(rng) * a + g(rng) * b)).normalized();
  };
  while (static_cast<int>(d.xa.size()) < n) {
    Eigen::Vector3d p;
    if (wide) {
      const double th = std::acos(1 - u01(rng) * (1 - std::cos(1.4))), ph = 2 * M_PI * u01(rng);
      p = (0.5 + 3.0 * u01(rng)) *
          Eigen::Vector3d(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
    } else {
      p = Eigen::Vector3d(2 * u01(rng) - 1, 2 * u01(rng) - 1, 3 + 2 * u01(rng));
    }
    const Eigen::Vector3d pb = d.b_from_a * p;
    if (pb.z() <= 0.05 * pb.norm()) continue;  // in front of b, inside its hemisphere
    const bool out = u01(rng) < outlier_frac;
    d.xa.push_back(perturb(p.normalized()));
    d.xb.push_back(out ? Eigen::Vector3d(g(rng), g(rng), 3 + g(rng)).normalized()
                       : perturb(pb.normalized()));
    d.outlier.push_back(out);
  }
  return d;
}

double RotationError(const vsn::Rigid3d& a, const vsn::Rigid3d& b) {
  return a.rotation.angularDistance(b.rotation);
}
double DirectionError(const vsn::Rigid3d& a, const vsn::Rigid3d& b) {
  return std::acos(std::min(1.0, a.translation.normalized().dot(b.translation.normalized())));
}

void test_noise_free(void** /*state*/) {
  for (bool wide : {false, true}) {
    const PairData d = MakePair(200, 0.0, 0.0, wide, 5);
    vsn::RansacOptions opt;
    opt.max_error = 1e-6;
    const auto r = vsn::EstimateRelativePose(d.xa, d.xb, opt);
    assert_true(r.ok);
    const double er = RotationError(r.b_from_a, d.b_from_a),
                 et = DirectionError(r.b_from_a, d.b_from_a);
    std::printf(
        "noise-free %s: rotation error %.2e rad, direction error %.2e rad, %d inliers, "
        "%d trials\n",
        wide ? "wide" : "narrow", er, et, r.num_inliers, r.num_trials);
    assert_true(er < 1e-9 && et < 1e-9);
    assert_int_equal(r.num_inliers, 200);
    // the true E has zero residuals
    std::vector<double> res;
    vsn::EssentialEstimator::Residuals(d.xa, d.xb, vsn::EssentialFromPose(d.b_from_a), &res);
    for (double e : res) assert_true(e < 1e-12);
  }
}

void test_noise_and_outliers(void** /*state*/) {
  for (bool wide : {false, true}) {
    const double f = wide ? 330.0 : 900.0;  // px per radian of the camera it stands for
    const double sigma = 0.5 / f;
    const PairData d = MakePair(600, sigma, 0.3, wide, 11);
    vsn::RansacOptions opt;
    opt.max_error = 3 * sigma * std::sqrt(2.0);
    opt.seed = 3;
    const auto r = vsn::EstimateRelativePose(d.xa, d.xb, opt);
    assert_true(r.ok);
    int kept_out = 0, lost_in = 0, n_in = 0, n_out = 0;
    for (size_t i = 0; i < d.xa.size(); ++i) {
      if (d.outlier[i]) kept_out += r.inliers[i], ++n_out;
      if (!d.outlier[i]) ++n_in, lost_in += !r.inliers[i];
    }
    const double er = RotationError(r.b_from_a, d.b_from_a),
                 et = DirectionError(r.b_from_a, d.b_from_a);
    std::printf(
        "0.5 px, 30%% outliers, %s: rotation error %.2e rad, direction error %.2e rad, "
        "%d trials, %d outliers kept, %d of %d inliers lost\n",
        wide ? "wide" : "narrow", er, et, r.num_trials, kept_out, lost_in, n_in);
    assert_true(er < 5e-3 && et < 2e-2);  // linear estimate; the pairwise BA refines it
    // a random outlier that happens to lie on its epipolar line cannot be told
    assert_true(kept_out <= 0.05 * n_out);
    assert_true(lost_in < 0.05 * n_in);
    // reproducible for a seed
    const auto r2 = vsn::EstimateRelativePose(d.xa, d.xb, opt);
    assert_true(r2.inliers == r.inliers && r2.num_trials == r.num_trials);
    assert_true((r2.E - r.E).norm() == 0.0);
  }
}

// A 2-marker wand whose end labels are unknown: each frame's two
// correspondences under both labellings, as consecutive blocks of two; half
// the blocks are wrong. Sampled as blocks, RANSAC finds the pose in far fewer
// trials than from single correspondences (which need 8 right ones of a pool
// that is half wrong and run to the trial cap).
void test_ambiguous_blocks(void** /*state*/) {
  const double sigma = 0.3 / 900.0;
  const PairData d = MakePair(400, sigma, 0.0, false, 21);  // 200 frames of 2 markers
  std::vector<Eigen::Vector3d> xa, xb;
  for (size_t f = 0; f + 1 < d.xa.size(); f += 2) {
    for (int h = 0; h < 2; ++h) {
      xa.push_back(d.xa[f]);
      xb.push_back(d.xb[f + h]);
      xa.push_back(d.xa[f + 1]);
      xb.push_back(d.xb[f + 1 - h]);
    }
  }
  vsn::RansacOptions opt;
  opt.max_error = 3 * sigma * std::sqrt(2.0);
  opt.seed = 4;
  const auto single = vsn::EstimateRelativePose(xa, xb, opt);
  opt.sample_block = 2;
  const auto blocks = vsn::EstimateRelativePose(xa, xb, opt);
  assert_true(blocks.ok);
  const double er = RotationError(blocks.b_from_a, d.b_from_a),
               et = DirectionError(blocks.b_from_a, d.b_from_a);
  std::printf(
      "2-marker labellings: blocks %d trials, %d inliers, rotation error %.2e rad, direction "
      "%.2e rad; single correspondences %d trials\n",
      blocks.num_trials, blocks.num_inliers, er, et, single.num_trials);
  assert_true(er < 5e-3 && et < 2e-2);
  // nearly every right labelling is kept, at least 190 of the 200 (a wrong
  // one fits only near the epipolar line)
  int right = 0;
  for (size_t i = 0; i < xa.size(); i += 4) right += blocks.inliers[i] && blocks.inliers[i + 1];
  assert_true(right >= 190);
  assert_true(blocks.num_trials <= 300);
  assert_true(single.num_trials >= 4 * blocks.num_trials);
  // a data size that is not a multiple of the block is refused
  xa.pop_back();
  xb.pop_back();
  assert_false(vsn::EstimateRelativePose(xa, xb, opt).ok);
}

void test_decomposition(void** /*state*/) {
  const vsn::Rigid3d truth(Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitY())),
                           Eigen::Vector3d(1, 0.2, -0.1).normalized());
  const Eigen::Matrix3d E = vsn::EssentialFromPose(truth);
  const auto c = vsn::DecomposeEssential(E);
  int matches = 0;
  for (const auto& p : c) {
    // every candidate reproduces E up to sign
    const Eigen::Matrix3d Ec = vsn::EssentialFromPose(p);
    assert_true(std::min((Ec - E).norm(), (Ec + E).norm()) < 1e-12);
    assert_true(std::abs(p.R().determinant() - 1) < 1e-12);
    if (RotationError(p, truth) < 1e-12 && DirectionError(p, truth) < 1e-12) ++matches;
  }
  assert_int_equal(matches, 1);
  // cheirality picks the truth
  const PairData d = MakePair(50, 0.0, 0.0, false, 2);
  vsn::Rigid3d pose;
  const int front =
      vsn::PoseFromEssential(vsn::EssentialFromPose(d.b_from_a), d.xa, d.xb, {}, &pose);
  assert_int_equal(front, 50);
  assert_true(RotationError(pose, d.b_from_a) < 1e-9);
  // triangulation: depth along both bearings
  Eigen::Vector3d p;
  double da, db;
  assert_true(vsn::TriangulateBearings(d.b_from_a, d.xa[0], d.xb[0], &p, &da, &db));
  assert_true(std::abs(p.normalized().dot(d.xa[0]) - 1) < 1e-12 && da > 0 && db > 0);
}

void test_degenerate(void** /*state*/) {
  std::vector<Eigen::Vector3d> a(5, Eigen::Vector3d::UnitZ()), b(5, Eigen::Vector3d::UnitZ());
  vsn::RansacOptions opt;
  opt.max_error = 1e-3;
  const auto r = vsn::EstimateRelativePose(a, b, opt);
  assert_false(r.ok);
  assert_non_null(strstr(r.why.c_str(), "need 8"));
  assert_int_equal(vsn::RansacNumTrials(1.0, 8, 0.999, 20, 2000), 20);
  assert_int_equal(vsn::RansacNumTrials(0.0, 8, 0.999, 20, 2000), 2000);
  const int n = vsn::RansacNumTrials(0.5, 8, 0.99, 1, 100000);
  assert_true(std::abs(n - std::log(0.01) / std::log(1 - std::pow(0.5, 8))) < 1.0);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_noise_free),       cmocka_unit_test(test_noise_and_outliers),
      cmocka_unit_test(test_ambiguous_blocks), cmocka_unit_test(test_decomposition),
      cmocka_unit_test(test_degenerate),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
