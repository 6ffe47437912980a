// The back half of the calibration (vision graph -> chained poses ->
// triangulation -> partial views -> global BA -> world frame -> metrics) on
// simulator scenes, fed with truth-labelled full views and perturbed
// pairwise poses, so it is tested independently of the front half.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include <ceres/ceres.h>

#include "host/lib/calib/calibrate.h"
#include "host/lib/calib/crb.h"
#include "host/lib/optim/bundle_lm.h"
#include "tests/host/calib_test_util.h"

#include "tests/cmocka_cxx.h"  // last

namespace {

using calibtest::Max;

void test_noise_free_ring(void **) {
  vsn::sim::Scene scene;
  vsn::sim::SimResult sim;
  assert_true(calibtest::Sim("ring:cameras=4,frames=300,clean=1,seed=2", &scene, &sim));
  const auto views = calibtest::TruthFullViews(sim);
  const auto pairs = calibtest::TruthPairs(sim, views, 1.0, 0.02);
  vsn::CalibrateOptions opt;
  vsn::CalibrationResult r;
  std::string err;
  assert_true(vsn::CalibrateFromPairs(sim.dataset, views, pairs, opt, &r, &err));
  std::printf("why: %s; views %zu pairs %zu\n", r.why.c_str(), views.obs.size(), pairs.size());
  for (const auto &c : r.cameras) std::printf("  %d %s\n", c.calibrated, c.reason.c_str());
  assert_true(r.usable);
  assert_true(r.all_calibrated);
  const auto e_ref = calibtest::CentreErrorsInRef(r, sim);
  const auto e_world = calibtest::CentreErrorsInWorld(r, sim);
  std::printf(
      "noise-free ring4: max centre error %.3g mm (ref frame), %.3g mm (world), rms %.3g "
      "px, eps_d %.3g mm, frames %d, obs %d (partial %d), world %s\n",
      Max(e_ref) * 1e3, Max(e_world) * 1e3, r.reprojection_rms, r.wand_length_rms * 1e3,
      r.num_wand_frames, r.num_observations, r.num_partial_observations, r.world_frame.c_str());
  assert_true(Max(e_ref) < 1e-5);
  assert_true(r.reprojection_rms < 1e-3);
  assert_true(r.wand_length_rms < 1e-5);
  assert_string_equal(r.world_frame.c_str(), "triangle");
  assert_true(Max(e_world) < 1e-5);
  for (double e : r.triangle_errors) assert_true(e >= 0 && e < 1e-5);
}

void test_noisy_ring_ml_rms(void **) {
  vsn::sim::Scene scene;
  vsn::sim::SimResult sim;
  assert_true(calibtest::Sim("ring:cameras=4,frames=300,clean=1,noise=1.0,seed=3", &scene, &sim));
  const auto views = calibtest::TruthFullViews(sim);
  const auto pairs = calibtest::TruthPairs(sim, views, 1.0, 0.02);
  vsn::CalibrateOptions opt;
  vsn::CalibrationResult r;
  std::string err;
  assert_true(vsn::CalibrateFromPairs(sim.dataset, views, pairs, opt, &r, &err));
  assert_true(r.all_calibrated);
  const double n = r.num_residuals, p = r.num_parameters;
  const double expect = 1.0 * std::sqrt(1 - p / n);
  const auto e_ref = calibtest::CentreErrorsInRef(r, sim);
  std::printf(
      "sigma 1 ring4: rms/coord %.4f px (ML %.4f), n %g p %g, max centre err %.3g mm, "
      "std %.3g %.3g %.3g mm, outliers %zu\n",
      r.reprojection_rms_coord, expect, n, p, Max(e_ref) * 1e3,
      r.cameras[1].position_std.norm() * 1e3, r.cameras[2].position_std.norm() * 1e3,
      r.cameras[3].position_std.norm() * 1e3, r.outliers.size());
  assert_true(std::abs(r.reprojection_rms_coord / expect - 1) < 0.03);
  assert_true(std::abs(r.sigma_px - 1.0) < 0.05);
}

void test_disconnected(void **) {
  vsn::sim::Scene scene;
  vsn::sim::SimResult sim;
  assert_true(calibtest::Sim("ring:cameras=4,frames=200,clean=1,seed=4", &scene, &sim));
  const auto views = calibtest::TruthFullViews(sim);
  auto pairs = calibtest::TruthPairs(sim, views, 0.5, 0.01);
  // Keep only 0-1 and 2-3.
  std::vector<vsn::PairCalibration> kept;
  for (const auto &p : pairs)
    if ((p.cam_a == 0 && p.cam_b == 1) || (p.cam_a == 2 && p.cam_b == 3)) kept.push_back(p);
  vsn::CalibrateOptions opt;
  vsn::CalibrationResult r;
  std::string err;
  // The frames link the two components: incremental registration brings
  // cameras 2 and 3 in by resection (their initial pose says so).
  assert_true(vsn::CalibrateFromPairs(sim.dataset, views, kept, opt, &r, &err));
  assert_true(r.all_calibrated);
  for (int c : {2, 3}) {
    std::printf("cam%d: %s\n", c, r.cameras[c].init.c_str());
    assert_true(r.cameras[c].init.find("incremental") != std::string::npos);
  }
  assert_true(calibtest::Max(calibtest::CentreErrorsInRef(r, sim)) < 1e-4);  // m, noise-free
  // Without it, the paper's method alone: the components are reported.
  opt.register_incrementally = false;
  assert_true(vsn::CalibrateFromPairs(sim.dataset, views, kept, opt, &r, &err));
  assert_true(r.usable);
  assert_false(r.all_calibrated);
  assert_true(r.cameras[1].calibrated);
  assert_false(r.cameras[2].calibrated);
  assert_int_equal(static_cast<int>(r.components.size()), 2);
  std::printf("reason: %s\n", r.cameras[2].reason.c_str());
  assert_true(r.cameras[2].reason.find("{0, 1} and {2, 3}") != std::string::npos);
}

// Centre errors against the Cramer-Rao bound over several noisy trials
// (sigma 0.5 px), and the reported position_std against both.
void test_crb_efficiency(void **) {
  double err2 = 0, crb2 = 0, std2 = 0;
  int n = 0;
  const int trials = 5;
  const double sigma = 0.5;
  for (int trial = 0; trial < trials; ++trial) {
    vsn::sim::SimResult sim;
    const std::string spec =
        "ring:cameras=5,frames=400,clean=1,noise=0.5,seed=" + std::to_string(10 + trial);
    vsn::CalibrationResult r;
    assert_true(calibtest::CalibrateFromTruth(spec, 1.0, 0.02, vsn::CalibrateOptions(), &sim, &r));
    assert_true(r.all_calibrated);
    // The bound for the observations the estimator used, at the truth.
    std::vector<vsn::MarkerObservation> used;
    for (const auto &o : r.state.obs)
      if (r.state.Used(o))
        used.push_back({r.state.frames[o.frame_index].frame, o.camera, o.marker, o.uv});
    std::vector<int64_t> frames;
    std::vector<std::vector<Eigen::Vector3d>> markers;
    for (size_t i = 0; i < sim.truth.wand_frames.size(); ++i) {
      frames.push_back(sim.truth.wand_frames[i]);
      markers.push_back(sim.truth.wand_markers[i]);
    }
    vsn::CrbResult crb;
    std::string err;
    assert_true(vsn::ComputeCrb(sim.dataset.cameras, sim.truth.cam_from_world, 0, sim.dataset.wand,
                                frames, markers, used, sigma, &crb, &err));
    const auto e = calibtest::CentreErrorsInRef(r, sim);
    for (int c = 1; c < 5; ++c) {
      err2 += e[c] * e[c];
      crb2 += crb.center_cov_ref[c].trace();
      // position_std is in the world frame: its norm does not depend on the frame.
      std2 += r.cameras[c].position_std.squaredNorm();
      ++n;
    }
  }
  const double e_rms = std::sqrt(err2 / n), crb_rms = std::sqrt(crb2 / n),
               std_rms = std::sqrt(std2 / n);
  std::printf(
      "sigma 0.5, %d trials: centre error RMS %.3f mm, CRB %.3f mm (ratio %.3f), reported "
      "std %.3f mm\n",
      trials, e_rms * 1e3, crb_rms * 1e3, e_rms / crb_rms, std_rms * 1e3);
  // 1.2x the bound, widened by the sampling spread of 20 camera errors (~ 1/sqrt(2*60)).
  assert_true(e_rms < 1.2 * crb_rms * 1.2);
  assert_true(std::abs(std_rms / crb_rms - 1) < 0.15);
}

// A 3-camera ring calibrated from its true pairs, and its covariance at sigma 1 px.
void CalibratedRing3(vsn::CalibrationResult *r, vsn::CameraCovariance *cov) {
  vsn::sim::Scene scene;
  vsn::sim::SimResult sim;
  assert_true(calibtest::Sim("ring:cameras=3,frames=60,clean=1,noise=0.5,seed=21", &scene, &sim));
  const auto views = calibtest::TruthFullViews(sim);
  const auto pairs = calibtest::TruthPairs(sim, views, 0.5, 0.01);
  std::string err;
  assert_true(vsn::CalibrateFromPairs(sim.dataset, views, pairs, vsn::CalibrateOptions(), r, &err));
  assert_true(vsn::ComputeCameraCovariance(r->state, false, 1.0, cov, &err));
}

// The Schur-complement covariance of host/lib/optim/bundle.cc against
// ceres::Covariance (DENSE_SVD) on the same problem, its rotation block in
// the rotation-vector tangent (4 times Ceres's; the cross block 2 times).
void test_covariance_matches_ceres(void **) {
  vsn::CalibrationResult r;
  vsn::CameraCovariance cov;
  CalibratedRing3(&r, &cov);
  std::string err;
  vsn::BundleBlocks blocks;
  ceres::Problem problem;
  vsn::BuildBundleProblem(r.state, vsn::BundleOptions(), &blocks, &problem);
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  ceres::Covariance covariance(co);
  const double *q = blocks.q[1].data();
  const double *t = blocks.t[1].data();
  std::vector<std::pair<const double *, const double *>> wanted = {{q, q}, {q, t}, {t, t}};
  assert_true(covariance.Compute(wanted, &problem));
  double qq[9], qt[9], tt[9];
  covariance.GetCovarianceBlockInTangentSpace(q, q, qq);
  covariance.GetCovarianceBlockInTangentSpace(q, t, qt);
  covariance.GetCovarianceBlockInTangentSpace(t, t, tt);
  // Ceres's tangent [dq, dt] (dq = w / 2) in pose_cov's [w, dt] (bundle.h).
  Eigen::Matrix<double, 6, 6> ref;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      ref(i, j) = qq[3 * i + j];
      ref(3 + i, 3 + j) = tt[3 * i + j];
      ref(i, 3 + j) = ref(3 + j, i) = qt[3 * i + j];
    }
  ref = vsn::PoseCovFromCeresTangent(ref);
  double max_rel = 0;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const double a[3] = {ref(i, j), ref(i, 3 + j), ref(3 + i, 3 + j)};
      const double b[3] = {cov.pose_cov[1](i, j), cov.pose_cov[1](i, 3 + j),
                           cov.pose_cov[1](3 + i, 3 + j)};
      for (int k = 0; k < 3; ++k) {
        const double scale =
            std::sqrt(std::abs(cov.pose_cov[1](k == 0 ? i : 3 + i, k == 0 ? i : 3 + i) *
                               cov.pose_cov[1](k == 2 ? 3 + j : j, k == 2 ? 3 + j : j)));
        max_rel = std::max(max_rel, std::abs(a[k] - b[k]) / (scale + 1e-300));
      }
    }
  }
  std::printf("covariance vs ceres::Covariance: max relative difference %.3g\n", max_rel);
  assert_true(max_rel < 1e-4);
}

// One tangent at the interfaces: pose_cov is sigma2 times the inverse of
// bundle_lm's reduced camera system, both in [w, dt] (bundle.h).
void test_pose_cov_in_the_reduced_systems_tangent(void **) {
  vsn::CalibrationResult r;
  vsn::CameraCovariance cov;
  CalibratedRing3(&r, &cov);
  std::string err;
  vsn::ReducedCameraSystem rcs;
  assert_true(vsn::ComputeReducedCameraSystem(r.state, 1, &rcs, &err));
  const Eigen::MatrixXd inv = rcs.S.inverse();
  double worst = 0;
  for (int c = 0; c < 3; ++c) {
    if (rcs.pose_index[c] < 0) continue;
    const Eigen::Matrix<double, 6, 6> want = inv.block<6, 6>(rcs.pose_index[c], rcs.pose_index[c]);
    worst = std::max(worst, (cov.pose_cov[c] - want).norm() / want.norm());
  }
  std::printf("pose_cov against the reduced system's inverse: max relative difference %.3g\n",
              worst);
  assert_true(worst < 1e-9);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_noise_free_ring),
      cmocka_unit_test(test_noisy_ring_ml_rms),
      cmocka_unit_test(test_disconnected),
      cmocka_unit_test(test_crb_efficiency),
      cmocka_unit_test(test_covariance_matches_ceres),
      cmocka_unit_test(test_pose_cov_in_the_reduced_systems_tangent),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
