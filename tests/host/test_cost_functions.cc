// The shared residual functors: values against Camera::ImgFromCam by hand,
// and autodiff Jacobians against finite differences on the manifolds
// (the same check as ceres::GradientChecker, see CheckGradient), for both
// camera models.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include <ceres/ceres.h>

#include "host/lib/camera/camera.h"
#include "host/lib/estimators/cost_functions.h"

#include "tests/cmocka_cxx.h"  // last

using vsn::Camera;
using vsn::CameraModelId;

namespace {

Camera PaperCamera() {
  Eigen::Matrix<double, 9, 1> p;
  p << 3.992, 1.530, 189.406, 189.345, 320.642, 240.745, -3.82091, 25.2191, -31.1443;
  const auto f = vsn::PaperToFisheye(p);
  Camera c;
  c.model = CameraModelId::kFisheye;
  c.width = 640;
  c.height = 480;
  c.params.assign(f.data(), f.data() + 8);
  return c;
}

Camera PinholeCamera() {
  Camera c;
  c.model = CameraModelId::kPlumbBob;
  c.width = 1280;
  c.height = 1024;
  c.params = {900.0, 905.0, 642.3, 511.7, -0.21, 0.08, 0.0012, -0.0007, -0.015};
  return c;
}

vsn::Rigid3d SomePose() {
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 1.0, -0.4).normalized()));
  return vsn::Rigid3d(q, Eigen::Vector3d(0.1, -0.2, 3.0));
}

// Probes a cost function at `blocks` with the given manifolds (nullptr =
// Euclidean): the autodiff Jacobian times the manifold's PlusJacobian against
// central differences through Manifold::Plus, like ceres::GradientChecker.
// (GradientChecker itself cannot be used under ASan: its ProbeResults holds
// Eigen matrices allocated inside libceres with glibc's aligned malloc, and
// Eigen under -fsanitize=address frees them with its handmade aligned free.)
void CheckGradient(const ceres::CostFunction* cost, const std::vector<const ceres::Manifold*>& m,
                   const std::vector<double*>& blocks) {
  const int nres = cost->num_residuals();
  const auto& sizes = cost->parameter_block_sizes();
  std::vector<std::vector<double>> jac(sizes.size());
  std::vector<double*> jptr;
  for (size_t i = 0; i < sizes.size(); ++i) {
    jac[i].resize(nres * sizes[i]);
    jptr.push_back(jac[i].data());
  }
  std::vector<double> r0(nres), rp(nres), rm(nres);
  assert_true(cost->Evaluate(blocks.data(), r0.data(), jptr.data()));
  for (size_t i = 0; i < sizes.size(); ++i) {
    const int amb = sizes[i];
    const int tan = m[i] ? m[i]->TangentSize() : amb;
    std::vector<double> plus_j(amb * tan, 0.0);  // row-major amb x tan
    if (m[i]) {
      assert_true(m[i]->PlusJacobian(blocks[i], plus_j.data()));
    } else {
      for (int k = 0; k < amb; ++k) plus_j[k * tan + k] = 1.0;
    }
    const std::vector<double> x0(blocks[i], blocks[i] + amb);
    for (int k = 0; k < tan; ++k) {
      const double h = 1e-6 * std::max(1.0, std::abs(x0[std::min(k, amb - 1)]));
      std::vector<double> delta(tan, 0.0), xp(amb), xm(amb);
      delta[k] = h;
      if (m[i]) {
        assert_true(m[i]->Plus(x0.data(), delta.data(), xp.data()));
        delta[k] = -h;
        assert_true(m[i]->Plus(x0.data(), delta.data(), xm.data()));
      } else {
        xp = x0;
        xm = x0;
        xp[k] += h;
        xm[k] -= h;
      }
      std::copy(xp.begin(), xp.end(), blocks[i]);
      assert_true(cost->Evaluate(blocks.data(), rp.data(), nullptr));
      std::copy(xm.begin(), xm.end(), blocks[i]);
      assert_true(cost->Evaluate(blocks.data(), rm.data(), nullptr));
      std::copy(x0.begin(), x0.end(), blocks[i]);
      for (int r = 0; r < nres; ++r) {
        double analytic = 0.0;  // (J_ambient * PlusJacobian)(r, k)
        for (int a = 0; a < amb; ++a) analytic += jac[i][r * amb + a] * plus_j[a * tan + k];
        const double numeric = (rp[r] - rm[r]) / (2 * h);
        const double tol = 1e-5 * std::max(1.0, std::abs(analytic));
        if (!(std::abs(analytic - numeric) <= tol)) {
          std::printf("block %zu tangent %d residual %d: autodiff %.9g, numeric %.9g\n", i, k, r,
                      analytic, numeric);
          fail();
        }
      }
    }
  }
}

void CheckCamera(const Camera& cam) {
  vsn::VisitCameraModel(cam.model, [&](auto model) {
    using Model = decltype(model);
    std::vector<double> intr = cam.params;
    const vsn::Rigid3d pose = SomePose();
    vsn::PoseBlock pb(pose);
    // the PoseBlock round trip
    assert_true((pb.ToRigid().translation - pose.translation).norm() < 1e-15);
    assert_true(pb.ToRigid().rotation.angularDistance(pose.rotation) < 1e-12);

    ceres::QuaternionManifold qm;
    ceres::SphereManifold<3> sm;

    // Wand: A at P, direction d, marker C at offset 0.5.
    double P[3] = {0.2, 0.1, 0.4};
    Eigen::Vector3d d = Eigen::Vector3d(0.6, -0.3, 0.5).normalized();
    double dir[3] = {d.x(), d.y(), d.z()};
    const double offset = 0.5;
    const Eigen::Vector3d marker = Eigen::Vector3d(P[0], P[1], P[2]) + offset * d;
    Eigen::Vector2d uv;
    assert_true(cam.ImgFromCam(pose * marker, &uv));
    const Eigen::Vector2d obs = uv + Eigen::Vector2d(0.7, -0.4);
    std::unique_ptr<ceres::CostFunction> wand(
        vsn::WandMarkerReprojection<Model>::Create(obs, offset));
    double res[2];
    std::vector<double*> blocks = {intr.data(), pb.q, pb.t, P, dir};
    assert_true(wand->Evaluate(blocks.data(), res, nullptr));
    assert_true(std::abs(res[0] - (-0.7)) < 1e-9 && std::abs(res[1] - 0.4) < 1e-9);
    CheckGradient(wand.get(), {nullptr, &qm, nullptr, nullptr, &sm}, blocks);

    // Free point.
    double X[3] = {-0.3, 0.25, 0.8};
    assert_true(cam.ImgFromCam(pose * Eigen::Vector3d(X[0], X[1], X[2]), &uv));
    std::unique_ptr<ceres::CostFunction> pt(vsn::PointReprojection<Model>::Create(uv));
    std::vector<double*> pblocks = {intr.data(), pb.q, pb.t, X};
    assert_true(pt->Evaluate(pblocks.data(), res, nullptr));
    assert_true(std::abs(res[0]) < 1e-9 && std::abs(res[1]) < 1e-9);
    CheckGradient(pt.get(), {nullptr, &qm, nullptr, nullptr}, pblocks);

    // Behind the camera: the functor refuses.
    double Xb[3];
    const Eigen::Vector3d behind = pose.Inverse() * Eigen::Vector3d(0.1, 0.1, -1.0);
    for (int i = 0; i < 3; ++i) Xb[i] = behind[i];
    std::vector<double*> bblocks = {intr.data(), pb.q, pb.t, Xb};
    assert_false(pt->Evaluate(bblocks.data(), res, nullptr));
    return 0;
  });
}

void test_fisheye_functors(void** /*state*/) {
  CheckCamera(PaperCamera());
}
void test_pinhole_functors(void** /*state*/) {
  CheckCamera(PinholeCamera());
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_fisheye_functors),
      cmocka_unit_test(test_pinhole_functors),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
