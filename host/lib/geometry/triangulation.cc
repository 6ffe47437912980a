#include "host/lib/geometry/triangulation.h"

#include <Eigen/Dense>

namespace vsn {

std::optional<Eigen::Vector2d> Project(const Camera& camera, const Rigid3d& cam_from_x,
                                       const Eigen::Vector3d& x) {
  Eigen::Vector2d uv;
  if (!camera.ImgFromCam(cam_from_x * x, &uv)) return std::nullopt;
  return uv;
}

bool TriangulatePoint(const std::vector<const Camera*>& cameras,
                      const std::vector<Rigid3d>& cam_from_x,
                      const std::vector<Eigen::Vector2d>& uv, Eigen::Vector3d* x,
                      int gauss_newton_iterations, Eigen::Matrix3d* information) {
  const size_t n = cameras.size();
  if (n < 2 || cam_from_x.size() != n || uv.size() != n) return false;
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    const auto ray = cameras[i]->CamFromImg(uv[i]);
    if (!ray) return false;
    const Eigen::Vector3d d = cam_from_x[i].rotation.conjugate() * ray->normalized();
    const Eigen::Vector3d c = cam_from_x[i].Center();
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - d * d.transpose();
    A += P;
    b += P * c;
  }
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(A);
  const Eigen::Vector3d sv = svd.singularValues();
  if (!(sv[2] > 1e-9 * sv[0])) return false;
  Eigen::Vector3d X = A.ldlt().solve(b);
  // Gauss-Newton on the reprojection error (the projections' Jacobians).
  for (int it = 0; it < gauss_newton_iterations; ++it) {
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    bool ok = true;
    for (size_t i = 0; i < n && ok; ++i) {
      Eigen::Vector2d p;
      Eigen::Matrix<double, 2, 3> Jp;
      ok = cameras[i]->ImgFromCam(cam_from_x[i] * X, &p, &Jp) && p.allFinite() && Jp.allFinite();
      if (!ok) break;
      const Eigen::Matrix<double, 2, 3> J = Jp * cam_from_x[i].R();
      const Eigen::Vector2d r = p - uv[i];
      H.noalias() += J.transpose() * J;
      g.noalias() += J.transpose() * r;
    }
    if (!ok) break;
    const Eigen::Vector3d step = H.ldlt().solve(g);
    if (!step.allFinite()) break;
    X -= step;
    if (step.norm() < 1e-12 * (1 + X.norm())) break;
  }
  if (!X.allFinite()) return false;
  if (information) {
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    for (size_t i = 0; i < n; ++i) {
      Eigen::Vector2d p;
      Eigen::Matrix<double, 2, 3> Jp;
      if (!cameras[i]->ImgFromCam(cam_from_x[i] * X, &p, &Jp) || !Jp.allFinite()) return false;
      const Eigen::Matrix<double, 2, 3> J = Jp * cam_from_x[i].R();
      H.noalias() += J.transpose() * J;
    }
    *information = H;
  }
  *x = X;
  return true;
}

}  // namespace vsn
