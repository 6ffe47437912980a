// Rigid transforms, named target_from_source: x_target = R * x_source + t.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace vsn {

struct Rigid3d {
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Rigid3d() = default;
  Rigid3d(const Eigen::Quaterniond& q, const Eigen::Vector3d& t)
      : rotation(q.normalized()), translation(t) {}
  Rigid3d(const Eigen::Matrix3d& R, const Eigen::Vector3d& t)
      : rotation(Eigen::Quaterniond(R).normalized()), translation(t) {}

  Eigen::Matrix3d R() const { return rotation.toRotationMatrix(); }
  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const { return rotation * x + translation; }
  // (a_from_b * b_from_c) = a_from_c
  Rigid3d operator*(const Rigid3d& o) const {
    return Rigid3d(rotation * o.rotation, rotation * o.translation + translation);
  }
  Rigid3d Inverse() const {
    const Eigen::Quaterniond qi = rotation.conjugate();
    return Rigid3d(qi, -(qi * translation));
  }
  // For cam_from_world: the camera centre in world coordinates, -R^T t.
  Eigen::Vector3d Center() const { return -(rotation.conjugate() * translation); }
};

// A pose's change in the tangent of every interface (optim/bundle.h): d = [w, dt]
// with b = Exp(w) a (w a rotation vector, left increment), t_b = t_a + dt.
inline Eigen::Matrix<double, 6, 1> PoseTangent(const Rigid3d& a, const Rigid3d& b) {
  const Eigen::AngleAxisd aa(b.rotation * a.rotation.conjugate());
  Eigen::Matrix<double, 6, 1> d;
  d.head<3>() = aa.angle() * aa.axis();
  d.tail<3>() = b.translation - a.translation;
  return d;
}
// Its inverse: the pose a moved by d.
inline Rigid3d PoseStep(const Rigid3d& a, const Eigen::Matrix<double, 6, 1>& d) {
  const Eigen::Vector3d w = d.head<3>();
  const double angle = w.norm();
  const Eigen::Quaterniond dq = angle > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(angle, w / angle))
                                          : Eigen::Quaterniond::Identity();
  return Rigid3d((dq * a.rotation).normalized(), a.translation + d.tail<3>());
}

}  // namespace vsn
