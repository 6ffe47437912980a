// vsncal crb's bound (host/lib/calib/crb.h): the wand-only bound equals the
// covariance of the bundle adjustment's own path (bundle.h) at the truth;
// with unpaired points it equals Ceres's covariance of the same problem on a
// tiny scene, and is smaller than without them; it scales with sigma; free
// focal lengths make it larger; --frames any uses more frames.
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include <ceres/ceres.h>
#include <ceres/covariance.h>
#include <ceres/manifold.h>
#include <ceres/sphere_manifold.h>

#include "host/lib/optim/bundle.h"
#include "host/lib/estimators/cost_functions.h"
#include "host/lib/calib/crb.h"
#include "tools/vsnsim/sim.h"

#include "tests/cmocka_cxx.h"  // last

namespace {

vsn::sim::SimResult MustSimulate(const std::string& spec) {
  vsn::sim::Scene s;
  std::string err;
  if (!vsn::sim::PresetScene(spec, &s, &err)) std::fprintf(stderr, "%s\n", err.c_str());
  assert_true(vsn::sim::PresetScene(spec, &s, &err));
  vsn::sim::SimResult r;
  assert_true(vsn::sim::Simulate(s, &r, &err));
  return r;
}

std::vector<vsn::MarkerObservation> Labelled(const vsn::sim::SimResult& r) {
  std::vector<vsn::MarkerObservation> out;
  for (const auto& b : r.truth.blobs)
    if (b.marker >= 0 && b.marker <= 2) out.push_back({b.frame, b.camera, b.marker, b.uv});
  return out;
}

// The problem of a simulation at its truth: labelled wand frames (`frames`)
// and, when `with_points`, the unpaired points.
vsn::CrbProblem ProblemOf(const vsn::sim::SimResult& r, vsn::CrbFrames frames, bool with_points) {
  vsn::CrbProblem pb;
  pb.cameras = r.truth.cameras;
  pb.cam_from_world = r.truth.cam_from_world;
  pb.wand = r.dataset.wand;
  pb.frames = r.truth.wand_frames;
  pb.markers = r.truth.wand_markers;
  pb.obs = vsn::SelectCrbObservations(Labelled(r), pb.wand.markers, frames);
  if (with_points) {
    for (size_t i = 0; i < r.truth.points.size(); ++i) {
      pb.point_ids.push_back(static_cast<int64_t>(i));
      pb.points.push_back(r.truth.points[i]);
    }
    pb.point_obs = r.dataset.points;
  }
  return pb;
}

vsn::CrbResult MustCrb(const vsn::CrbProblem& pb, const vsn::CrbOptions& o) {
  vsn::CrbResult res;
  std::string err;
  if (!vsn::ComputeCrb(pb, o, &res, &err)) std::fprintf(stderr, "crb: %s\n", err.c_str());
  assert_true(vsn::ComputeCrb(pb, o, &res, &err));
  return res;
}

// The wand-only bound through crb.cc's accumulator equals bundle.h's
// ComputeCameraCovariance (the estimator's own covariance path) on a
// BundleState at the truth, intrinsics fixed. (Free intrinsics are checked
// against ceres::Covariance below: ComputeCameraCovariance's free-intrinsics
// path belongs to the estimator, which may add a prior.)
void test_matches_bundle_covariance(void** /*state*/) {
  const auto r = MustSimulate("random:cameras=5,frames=300,clean=1,seed=3");
  const vsn::CrbProblem pb = ProblemOf(r, vsn::CrbFrames::kFull, false);
  vsn::BundleState st;
  st.cameras = pb.cameras;
  st.reference = 0;
  st.offsets = pb.wand.Offsets();
  const vsn::Rigid3d world_from_ref = pb.cam_from_world[0].Inverse();
  for (const auto& p : pb.cam_from_world) st.cam_from_ref.push_back(p * world_from_ref);
  st.camera_active.assign(pb.cameras.size(), 1);
  std::map<int64_t, int> index_of;
  for (size_t i = 0; i < pb.frames.size(); ++i) {
    vsn::WandFrame f;
    f.frame = pb.frames[i];
    const Eigen::Vector3d a = pb.cam_from_world[0] * pb.markers[i].front();
    const Eigen::Vector3d b = pb.cam_from_world[0] * pb.markers[i].back();
    f.point = a;
    f.dir = (b - a).normalized();
    index_of[f.frame] = static_cast<int>(st.frames.size());
    st.frames.push_back(f);
  }
  for (const auto& o : pb.obs) {
    vsn::BundleObservation b;
    b.frame_index = index_of[o.frame];
    b.camera = o.camera;
    b.marker = o.marker;
    b.uv = *vsn::Predict(st, b);
    st.obs.push_back(b);
  }
  std::vector<int> cams(st.frames.size(), 0);
  std::map<std::pair<int, int>, int> seen;
  for (const auto& o : st.obs)
    if (seen[{o.frame_index, o.camera}]++ == 0) ++cams[o.frame_index];
  for (size_t f = 0; f < st.frames.size(); ++f) st.frames[f].active = cams[f] >= 2;
  const double sigma = 0.7;
  for (int free = 0; free < 1; ++free) {
    vsn::CameraCovariance cov;
    std::string err;
    assert_true(vsn::ComputeCameraCovariance(st, free != 0, sigma * sigma, &cov, &err));
    vsn::CrbOptions o;
    o.sigma = sigma;
    o.intrinsics.all = free != 0;
    const vsn::CrbResult res = MustCrb(pb, o);
    double worst = 0;
    for (size_t c = 1; c < pb.cameras.size(); ++c)
      worst = std::max(
          worst, (res.center_cov_ref[c] - cov.center_cov[c]).norm() / cov.center_cov[c].norm());
    std::printf(
        "intrinsics %s: %d frames, centre covariance vs ComputeCameraCovariance: worst "
        "relative difference %.2e\n",
        free ? "free" : "fixed", res.num_frames, worst);
    assert_true(worst < 1e-6);
  }
}

// With unpaired points (3 cameras, 20 wand frames, 25 points, free focal
// lengths) the pose covariance equals ceres::Covariance of the same problem
// at the truth (tangent space; reference camera constant).
void test_points_match_ceres_covariance(void** /*state*/) {
  const auto r = MustSimulate("random:cameras=3,frames=40,clean=1,points=25,seed=5,triangle=0");
  const vsn::CrbProblem pb = ProblemOf(r, vsn::CrbFrames::kFull, true);
  const int m = static_cast<int>(pb.cameras.size());
  const vsn::Rigid3d world_from_ref = pb.cam_from_world[0].Inverse();
  std::vector<vsn::PoseBlock> pose;
  for (const auto& p : pb.cam_from_world) pose.emplace_back(p * world_from_ref);
  std::vector<std::vector<double>> intr;
  for (const auto& c : pb.cameras) intr.push_back(c.params);
  ceres::Problem::Options po;
  ceres::Problem problem(po);
  std::vector<std::array<double, 6>> wand(pb.frames.size());
  std::map<int64_t, int> frame_of;
  for (size_t i = 0; i < pb.frames.size(); ++i) {
    const Eigen::Vector3d a = pb.cam_from_world[0] * pb.markers[i].front();
    const Eigen::Vector3d d = (pb.cam_from_world[0] * pb.markers[i].back() - a).normalized();
    wand[i] = {a.x(), a.y(), a.z(), d.x(), d.y(), d.z()};
    frame_of[pb.frames[i]] = static_cast<int>(i);
  }
  const std::vector<double> offsets = pb.wand.Offsets();
  int wand_residuals = 0;
  for (const auto& o : pb.obs) {
    auto& w = wand[frame_of[o.frame]];
    const Eigen::Vector3d x =
        Eigen::Vector3d(w[0], w[1], w[2]) + offsets[o.marker] * Eigen::Vector3d(w[3], w[4], w[5]);
    Eigen::Vector2d uv;
    assert_true(pb.cameras[o.camera].ImgFromCam(pose[o.camera].ToRigid() * x, &uv));
    problem.AddResidualBlock(
        vsn::VisitCameraModel(pb.cameras[o.camera].model,
                              [&](auto model) {
                                using Model = decltype(model);
                                return vsn::WandMarkerReprojection<Model>::Create(
                                    uv, offsets[o.marker]);
                              }),
        nullptr, intr[o.camera].data(), pose[o.camera].q, pose[o.camera].t, w.data(), w.data() + 3);
    ++wand_residuals;
  }
  std::vector<std::array<double, 3>> pts(pb.points.size());
  for (size_t i = 0; i < pb.points.size(); ++i) {
    const Eigen::Vector3d x = pb.cam_from_world[0] * pb.points[i];
    pts[i] = {x.x(), x.y(), x.z()};
  }
  for (const auto& o : pb.point_obs) {
    auto& p = pts[o.point];
    Eigen::Vector2d uv;
    assert_true(pb.cameras[o.camera].ImgFromCam(
        pose[o.camera].ToRigid() * Eigen::Vector3d(p[0], p[1], p[2]), &uv));
    problem.AddResidualBlock(
        vsn::VisitCameraModel(pb.cameras[o.camera].model,
                              [&](auto model) {
                                using Model = decltype(model);
                                return vsn::PointReprojection<Model>::Create(uv);
                              }),
        nullptr, intr[o.camera].data(), pose[o.camera].q, pose[o.camera].t, p.data());
  }
  for (int c = 0; c < m; ++c) {
    problem.SetManifold(pose[c].q, new ceres::QuaternionManifold);
    // Free fx, fy (indices 0, 1 of both models): the others constant.
    std::vector<int> fixed;
    for (int i = 2; i < static_cast<int>(intr[c].size()); ++i) fixed.push_back(i);
    problem.SetManifold(intr[c].data(),
                        new ceres::SubsetManifold(static_cast<int>(intr[c].size()), fixed));
  }
  problem.SetParameterBlockConstant(pose[0].q);
  problem.SetParameterBlockConstant(pose[0].t);
  for (auto& w : wand)
    if (problem.HasParameterBlock(w.data() + 3))
      problem.SetManifold(w.data() + 3, new ceres::SphereManifold<3>);
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  ceres::Covariance covariance(co);
  std::vector<std::pair<const double*, const double*>> blocks;
  for (int c = 1; c < m; ++c) {
    blocks.emplace_back(pose[c].q, pose[c].q);
    blocks.emplace_back(pose[c].t, pose[c].t);
    blocks.emplace_back(pose[c].q, pose[c].t);
  }
  for (int c = 0; c < m; ++c) blocks.emplace_back(intr[c].data(), intr[c].data());
  assert_true(covariance.Compute(blocks, &problem));

  const double sigma = 1.0;
  vsn::CrbOptions o;
  o.sigma = sigma;
  o.intrinsics.focal = true;
  const vsn::CrbResult res = MustCrb(pb, o);
  assert_int_equal(res.num_points, static_cast<int>(pb.points.size()));
  double worst = 0;
  for (int c = 1; c < m; ++c) {
    Eigen::Matrix<double, 6, 6> ref;
    double qq[9], tt[9], qt[9];
    covariance.GetCovarianceBlockInTangentSpace(pose[c].q, pose[c].q, qq);
    covariance.GetCovarianceBlockInTangentSpace(pose[c].t, pose[c].t, tt);
    covariance.GetCovarianceBlockInTangentSpace(pose[c].q, pose[c].t, qt);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        ref(i, j) = qq[3 * i + j];
        ref(3 + i, 3 + j) = tt[3 * i + j];
        ref(i, 3 + j) = ref(3 + j, i) = qt[3 * i + j];
      }
    ref = vsn::PoseCovFromCeresTangent(ref);  // Ceres's [dq, dt] in pose_cov's [w, dt]
    worst = std::max(worst, (res.pose_cov[c] - ref).norm() / ref.norm());
  }
  double worst_focal = 0;
  for (int c = 0; c < m; ++c) {
    double f[4];
    covariance.GetCovarianceBlockInTangentSpace(intr[c].data(), intr[c].data(), f);
    const Eigen::Map<const Eigen::Matrix2d> ref(f);
    worst_focal = std::max(worst_focal, (res.intrinsic_cov[c] - ref).norm() / ref.norm());
  }
  std::printf(
      "%d wand observations, %zu point observations (%d points): pose covariance vs "
      "ceres::Covariance worst relative difference %.2e, focal %.2e\n",
      wand_residuals, pb.point_obs.size(), res.num_points, worst, worst_focal);
  assert_true(worst < 1e-5);
  assert_true(worst_focal < 1e-5);
}

// On the sparse preset: points shrink the bound of every camera; --frames any
// uses more frames and gives a bound no larger; the bound is linear in sigma;
// free focal lengths enlarge it.
void test_sparse_bounds(void** /*state*/) {
  const auto r = MustSimulate("sparse");
  vsn::CrbOptions o;
  o.sigma = 1.5;
  const vsn::CrbResult full = MustCrb(ProblemOf(r, vsn::CrbFrames::kFull, false), o);
  const vsn::CrbResult points = MustCrb(ProblemOf(r, vsn::CrbFrames::kFull, true), o);
  const vsn::CrbResult any = MustCrb(ProblemOf(r, vsn::CrbFrames::kAny, false), o);
  const vsn::CrbProblem both = ProblemOf(r, vsn::CrbFrames::kAny, true);
  const vsn::CrbResult all = MustCrb(both, o);
  vsn::CrbOptions o2 = o;
  o2.sigma = 3.0;
  const vsn::CrbResult doubled = MustCrb(both, o2);
  vsn::CrbOptions of = o;
  of.intrinsics.focal = true;
  const vsn::CrbResult focal = MustCrb(both, of);
  assert_true(any.num_frames > full.num_frames);
  assert_int_equal(points.num_points, static_cast<int>(r.truth.points.size()));
  for (size_t c = 1; c < r.truth.cameras.size(); ++c) {
    std::printf(
        "cam%zu: full %.3f mm, + points %.3f, any frames %.3f, any + points %.3f (sigma x2: "
        "%.3f), focal free %.3f mm, fx bound %.2f px\n",
        c, full.center_rms[c] * 1e3, points.center_rms[c] * 1e3, any.center_rms[c] * 1e3,
        all.center_rms[c] * 1e3, doubled.center_rms[c] * 1e3, focal.center_rms[c] * 1e3,
        std::sqrt(focal.intrinsic_cov[c](0, 0)));
    assert_true(points.center_rms[c] < full.center_rms[c]);
    assert_true(any.center_rms[c] <= full.center_rms[c] * (1 + 1e-9));
    assert_true(std::abs(doubled.center_rms[c] / all.center_rms[c] - 2.0) < 1e-9);
    assert_true(focal.center_rms[c] > all.center_rms[c]);
  }
  std::printf("frames: full %d, any %d; points %d\n", full.num_frames, any.num_frames,
              points.num_points);
}

// Singular problems fail with a reason instead of printing a bound.
void test_singular(void** /*state*/) {
  const auto r = MustSimulate("sparse:frames=0,points=0");
  vsn::CrbOptions o;
  vsn::CrbResult res;
  std::string err;
  assert_false(vsn::ComputeCrb(ProblemOf(r, vsn::CrbFrames::kAny, true), o, &res, &err));
  assert_true(err.find("singular") != std::string::npos);
}

void test_parse_free_intrinsics(void** /*state*/) {
  vsn::FreeIntrinsics f;
  assert_true(vsn::ParseFreeIntrinsics("focal", &f));
  assert_true(f.Indices(vsn::CameraModelId::kPlumbBob) == std::vector<int>({0, 1}));
  assert_true(vsn::ParseFreeIntrinsics("focal,center", &f));
  assert_true(f.Indices(vsn::CameraModelId::kFisheye) == std::vector<int>({0, 1, 2, 3}));
  assert_true(vsn::ParseFreeIntrinsics("all", &f));
  assert_int_equal(static_cast<int>(f.Indices(vsn::CameraModelId::kFisheye).size()), 8);
  assert_int_equal(static_cast<int>(f.Indices(vsn::CameraModelId::kPlumbBob).size()), 9);
  assert_false(vsn::ParseFreeIntrinsics("focus", &f));
  assert_false(vsn::ParseFreeIntrinsics("", &f));
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_matches_bundle_covariance),
      cmocka_unit_test(test_points_match_ceres_covariance),
      cmocka_unit_test(test_sparse_bounds),
      cmocka_unit_test(test_singular),
      cmocka_unit_test(test_parse_free_intrinsics),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
