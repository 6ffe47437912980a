// The wand bundle adjuster of host/lib/optim/bundle_lm.h against Ceres on the same
// problems (squared and robust losses, fisheye and plumb_bob cameras), its
// threads, its failure on an invalid start, and the reduced camera system
// against a dense JᵀJ built by finite differences.
#include <cmath>
#include <cstdio>
#include <random>

#include "host/lib/optim/bundle.h"
#include "host/lib/optim/bundle_lm.h"
#include "host/lib/calib/calibrate.h"
#include "tests/host/calib_test_util.h"

#include "tests/cmocka_cxx.h"  // last

namespace {

// A calibrated state of a simulated rig (the whole back half, so the
// observations include partially seen wands), then every camera and frame
// moved off the optimum. exact: the observations replaced by the
// projections at the calibrated state first (a known optimum of cost 0).
vsn::BundleState PerturbedState(const std::string& spec, uint64_t seed, bool exact = false) {
  vsn::sim::SimResult sim;
  vsn::CalibrationResult r;
  assert_true(calibtest::CalibrateFromTruth(spec, 0.5, 0.01, vsn::CalibrateOptions(), &sim, &r));
  assert_true(r.all_calibrated);
  vsn::BundleState st = r.state;
  if (exact) {
    for (auto& o : st.obs) {
      const auto p = vsn::Predict(st, o);
      if (p) o.uv = *p;
    }
  }
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01;
  for (size_t c = 0; c < st.cameras.size(); ++c) {
    if (static_cast<int>(c) == st.reference) continue;
    const Eigen::Vector3d w(n01(rng), n01(rng), n01(rng));
    st.cam_from_ref[c].rotation =
        (Eigen::Quaterniond(Eigen::AngleAxisd(2e-3, w.normalized())) * st.cam_from_ref[c].rotation)
            .normalized();
    st.cam_from_ref[c].translation += 5e-3 * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
  }
  for (auto& f : st.frames) {
    f.point += 2e-3 * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    f.dir = (f.dir + 2e-3 * Eigen::Vector3d(n01(rng), n01(rng), n01(rng))).normalized();
  }
  return st;
}

// The largest centre difference between two solutions (m).
double MaxCentreDifference(const vsn::BundleState& a, const vsn::BundleState& b) {
  double d = 0;
  for (size_t c = 0; c < a.cameras.size(); ++c)
    d = std::max(d, (a.cam_from_ref[c].Center() - b.cam_from_ref[c].Center()).norm());
  return d;
}

double MaxFrameDifference(const vsn::BundleState& a, const vsn::BundleState& b) {
  double d = 0;
  for (size_t f = 0; f < a.frames.size(); ++f) {
    if (!a.frames[f].active) continue;
    d = std::max(d, (a.frames[f].point - b.frames[f].point).norm());
    d = std::max(d, (a.frames[f].dir - b.frames[f].dir).norm());
  }
  return d;
}

void CompareWithCeres(const std::string& spec, vsn::LossKind loss, uint64_t seed) {
  const vsn::BundleState start = PerturbedState(spec, seed);
  vsn::BundleOptions o;
  o.loss = loss;
  o.loss_scale_px = 1.0;
  o.max_iterations = 200;
  o.function_tolerance = o.gradient_tolerance = o.parameter_tolerance = 1e-14;
  o.step_sigmas = 0;  // run to the tolerances, as Ceres does
  vsn::BundleState ours = start, theirs = start;
  vsn::BundleSummary s_ours, s_theirs;
  assert_true(vsn::SolveBundleLM(o, &ours, &s_ours));
  o.use_ceres = true;
  assert_true(vsn::SolveBundle(o, &theirs, &s_theirs));
  const double dc = MaxCentreDifference(ours, theirs), df = MaxFrameDifference(ours, theirs);
  std::printf(
      "%s loss %d: cost %.10e (ours, %d it, %.3f s) vs %.10e (Ceres, %d it, %.3f s); "
      "max centre diff %.3g m, frame diff %.3g\n",
      spec.c_str(), static_cast<int>(loss), s_ours.final_cost, s_ours.iterations, s_ours.seconds,
      s_theirs.final_cost, s_theirs.iterations, s_theirs.seconds, dc, df);
  assert_true(s_ours.usable);
  assert_int_equal(s_ours.num_residuals, s_theirs.num_residuals);
  assert_int_equal(s_ours.num_parameters, s_theirs.num_parameters);
  assert_true(std::abs(s_ours.initial_cost - s_theirs.initial_cost) <=
              1e-9 * s_theirs.initial_cost);
  assert_true(std::abs(s_ours.final_cost - s_theirs.final_cost) <= 1e-9 * s_theirs.final_cost);
  assert_true(s_ours.final_cost < s_ours.initial_cost);
  // The estimates' standard deviations here are ~0.1 mm: agreement to
  // micrometres is the same optimum.
  assert_true(dc < 1e-6);
  assert_true(df < 1e-5);
}

void test_same_optimum_as_ceres_fisheye(void**) {
  CompareWithCeres("ring:cameras=4,frames=200,clean=1,noise=0.5,seed=31", vsn::LossKind::kSquared,
                   1);
}

void test_same_optimum_as_ceres_mixed_models(void**) {
  // The random preset mixes fisheye and plumb_bob cameras.
  CompareWithCeres("random:cameras=5,frames=300,clean=1,noise=0.5,seed=32", vsn::LossKind::kSquared,
                   2);
}

void test_same_optimum_as_ceres_robust(void**) {
  CompareWithCeres("ring:cameras=4,frames=200,noise=0.5,seed=33", vsn::LossKind::kHuber, 3);
  CompareWithCeres("ring:cameras=4,frames=200,noise=0.5,seed=34", vsn::LossKind::kCauchy, 4);
}

// One thread or three: the same solution (the sums are split differently,
// so equal to rounding).
void test_threads(void**) {
  const vsn::BundleState start =
      PerturbedState("ring:cameras=4,frames=200,clean=1,noise=0.5,seed=35", 5);
  vsn::BundleOptions o;
  vsn::BundleState a = start, b = start;
  vsn::BundleSummary sa, sb;
  o.num_threads = 1;
  assert_true(vsn::SolveBundleLM(o, &a, &sa));
  o.num_threads = 3;
  assert_true(vsn::SolveBundleLM(o, &b, &sb));
  std::printf("threads: %d vs %d iterations, centre diff %.3g m\n", sa.iterations, sb.iterations,
              MaxCentreDifference(a, b));
  assert_true(MaxCentreDifference(a, b) < 1e-9);
  assert_true(std::abs(sa.final_cost - sb.final_cost) <= 1e-10 * sa.final_cost);
}

// Exact observations: back to the optimum, reprojection error ~0.
void test_noise_free(void**) {
  const vsn::BundleState start =
      PerturbedState("ring:cameras=4,frames=200,clean=1,seed=36", 6, true);
  vsn::BundleOptions o;
  o.function_tolerance = o.gradient_tolerance = o.parameter_tolerance = 1e-10;
  vsn::BundleState st = start;
  vsn::BundleSummary s;
  assert_true(vsn::SolveBundleLM(o, &st, &s));
  const double rms = std::sqrt(2 * s.final_cost / (s.num_residuals / 2));
  std::printf("noise-free: %s; rms %.3g px\n", s.report.c_str(), rms);
  assert_true(rms < 1e-6);
}

// A marker behind its camera at the start: a clear failure, state untouched.
void test_invalid_start(void**) {
  vsn::BundleState st = PerturbedState("ring:cameras=3,frames=60,clean=1,seed=37", 7);
  int f = -1;
  for (const auto& o : st.obs)
    if (st.Used(o) && o.camera != st.reference) {
      f = o.frame_index;
      // put the frame behind that camera
      const vsn::Rigid3d ref_from_cam = st.cam_from_ref[o.camera].Inverse();
      st.frames[f].point = ref_from_cam * Eigen::Vector3d(0, 0, -1.0);
      break;
    }
  assert_true(f >= 0);
  const vsn::BundleState before = st;
  vsn::BundleSummary s;
  assert_false(vsn::SolveBundleLM(vsn::BundleOptions(), &st, &s));
  std::printf("invalid start: %s\n", s.why.c_str());
  assert_true(s.why.find("does not project") != std::string::npos);
  assert_true(MaxCentreDifference(st, before) == 0);
  // refine_intrinsics is not this solver's
  vsn::BundleOptions ri;
  ri.refine_intrinsics = true;
  assert_false(vsn::SolveBundleLM(ri, &st, &s));
}

// The reduced camera system against JᵀJ by central differences through the
// same parametrisation (rotation vector on the left, frame tangent basis),
// with the frames eliminated by a dense Schur complement.
void test_reduced_system(void**) {
  vsn::BundleState st = PerturbedState("ring:cameras=3,frames=40,clean=1,noise=0.5,seed=38", 8);
  for (int c = 0; c < 3; ++c) st.camera_active[c] = 1;
  vsn::ReducedCameraSystem rcs;
  std::string err;
  assert_true(vsn::ComputeReducedCameraSystem(st, 2, &rcs, &err));
  // Dense numeric Jacobian: cameras (6 each, non-reference), frames (3 + 2).
  std::vector<int> used;
  for (size_t i = 0; i < st.obs.size(); ++i)
    if (st.Used(st.obs[i])) used.push_back(static_cast<int>(i));
  std::vector<int> frame_col(st.frames.size(), -1);
  int nf = 0;
  for (int i : used)
    if (frame_col[st.obs[i].frame_index] < 0) frame_col[st.obs[i].frame_index] = nf++;
  const int dc = static_cast<int>(rcs.S.rows());
  const int cols = dc + 5 * nf;
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(2 * used.size(), cols);
  auto residuals = [&](const vsn::BundleState& s) {
    Eigen::VectorXd r(2 * used.size());
    for (size_t k = 0; k < used.size(); ++k) {
      const auto p = vsn::Predict(s, s.obs[used[k]]);
      assert_true(p.has_value());
      r.segment<2>(2 * k) = *p - s.obs[used[k]].uv;
    }
    return r;
  };
  const double h = 1e-6;
  for (int col = 0; col < cols; ++col) {
    vsn::BundleState sp = st, sm = st;
    for (int sgn = 0; sgn < 2; ++sgn) {
      vsn::BundleState& s = sgn ? sm : sp;
      const double e = sgn ? -h : h;
      if (col < dc) {
        int c = 0;
        while (rcs.pose_index[c] < 0 || col >= rcs.pose_index[c] + 6) ++c;
        const int k = col - rcs.pose_index[c];
        if (k < 3) {
          const Eigen::Vector3d w = e * Eigen::Vector3d::Unit(k);
          s.cam_from_ref[c].rotation =
              Eigen::Quaterniond(Eigen::AngleAxisd(std::abs(e), w / std::abs(e))) *
              s.cam_from_ref[c].rotation;
        } else {
          s.cam_from_ref[c].translation[k - 3] += e;
        }
      } else {
        const int fc = (col - dc) / 5, k = (col - dc) % 5;
        int f = 0;
        while (frame_col[f] != fc) ++f;
        if (k < 3) {
          s.frames[f].point[k] += e;
        } else {
          // the solver's basis: smallest |component| axis crossed with d
          const Eigen::Vector3d d = st.frames[f].dir.normalized();
          int a = 0;
          for (int i = 1; i < 3; ++i)
            if (std::abs(d[i]) < std::abs(d[a])) a = i;
          const Eigen::Vector3d b1 = d.cross(Eigen::Vector3d::Unit(a)).normalized();
          const Eigen::Vector3d b = k == 3 ? b1 : Eigen::Vector3d(d.cross(b1));
          s.frames[f].dir = (d + e * b).normalized();
        }
      }
    }
    J.col(col) = (residuals(sp) - residuals(sm)) / (2 * h);
  }
  const Eigen::MatrixXd H = J.transpose() * J;
  Eigen::MatrixXd S = H.topLeftCorner(dc, dc);
  for (int f = 0; f < nf; ++f) {
    const Eigen::MatrixXd V = H.block(dc + 5 * f, dc + 5 * f, 5, 5);
    const Eigen::MatrixXd W = H.block(0, dc + 5 * f, dc, 5);
    S -= W * V.ldlt().solve(W.transpose());
  }
  const double rel = (S - rcs.S).norm() / S.norm();
  std::printf("reduced system vs finite differences: relative difference %.3g (dim %d)\n", rel, dc);
  assert_true(rel < 1e-5);
  assert_true(std::abs(rcs.ssr - residuals(st).squaredNorm()) < 1e-9 * rcs.ssr);
  assert_int_equal(rcs.num_residuals, static_cast<int>(2 * used.size()));
  assert_int_equal(rcs.num_frames, nf);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_same_optimum_as_ceres_fisheye),
      cmocka_unit_test(test_same_optimum_as_ceres_mixed_models),
      cmocka_unit_test(test_same_optimum_as_ceres_robust),
      cmocka_unit_test(test_threads),
      cmocka_unit_test(test_noise_free),
      cmocka_unit_test(test_invalid_start),
      cmocka_unit_test(test_reduced_system),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
