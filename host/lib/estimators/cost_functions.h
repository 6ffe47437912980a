// Ceres residual functors shared by the pairwise and the global bundle
// adjustment and the world-frame solve. Each is templated on a camera model
// struct of camera_models.h (dispatch once with VisitCameraModel, outside the
// functor), holds its observation, and has a static Create() returning an
// AutoDiffCostFunction (the caller's ceres::Problem takes ownership).
//
// Parameter layout (the same for every functor, in this order):
//   intrinsics        Model::kNumParams doubles, the model's order (fx, fy,
//                     cx, cy, distortion...). Usually SetParameterBlockConstant.
//   q_cam_from_world  4 doubles, Ceres order (w, x, y, z), on
//                     ceres::QuaternionManifold. See PoseBlock below.
//   t_cam_from_world  3 doubles, metres: point_in_cam = R(q) * x_world + t.
//   then the structure:
//     WandMarkerReprojection: wand_point (3, metres: marker A in the world)
//                             and wand_dir (3, unit, on ceres::SphereManifold<3>);
//                             marker k = wand_point + s_k * wand_dir, s_k =
//                             WandSpec::Offsets()[k] (the paper's eq. 11:
//                             5 free parameters per wand frame).
//     PointReprojection:      point (3, metres, world frame).
// Residuals: 2, predicted minus observed pixel (u, v), unweighted.
//
// A point that the model cannot project (behind the camera) makes the
// functor return false: Ceres then rejects the step (and a problem whose
// initial point has such a residual fails at once; initialise with points in
// front of the cameras).
#pragma once

#include <ceres/autodiff_cost_function.h>
#include <ceres/manifold.h>
#include <ceres/rotation.h>
#include <ceres/sphere_manifold.h>

#include <Eigen/Core>

#include "host/lib/geometry/geometry.h"

namespace vsn {

// A cam_from_world pose in the blocks the functors expect: q in Ceres's
// (w, x, y, z) order for ceres::QuaternionManifold, t in metres.
struct PoseBlock {
  double q[4] = {1, 0, 0, 0};
  double t[3] = {0, 0, 0};

  PoseBlock() = default;
  explicit PoseBlock(const Rigid3d& cam_from_world) {
    const Eigen::Quaterniond r = cam_from_world.rotation.normalized();
    q[0] = r.w();
    q[1] = r.x();
    q[2] = r.y();
    q[3] = r.z();
    for (int i = 0; i < 3; ++i) t[i] = cam_from_world.translation[i];
  }
  Rigid3d ToRigid() const {
    return Rigid3d(Eigen::Quaterniond(q[0], q[1], q[2], q[3]), Eigen::Vector3d(t[0], t[1], t[2]));
  }
};

// Reprojection of marker k of a wand frame parametrised by (point of marker A,
// unit direction A->C): marker = wand_point + offset * wand_dir.
template <typename Model>
struct WandMarkerReprojection {
  WandMarkerReprojection(const Eigen::Vector2d& uv, double offset) : uv_(uv), offset_(offset) {}

  template <typename T>
  bool operator()(const T* intrinsics, const T* q, const T* t, const T* wand_point,
                  const T* wand_dir, T* residuals) const {
    T marker[3];
    for (int i = 0; i < 3; ++i) marker[i] = wand_point[i] + T(offset_) * wand_dir[i];
    T p_cam[3];
    ceres::UnitQuaternionRotatePoint(q, marker, p_cam);
    for (int i = 0; i < 3; ++i) p_cam[i] += t[i];
    T uv[2];
    if (!Model::ImgFromCam(intrinsics, p_cam, uv)) return false;
    residuals[0] = uv[0] - T(uv_.x());
    residuals[1] = uv[1] - T(uv_.y());
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector2d& uv, double offset) {
    return new ceres::AutoDiffCostFunction<WandMarkerReprojection, 2, Model::kNumParams, 4, 3, 3,
                                           3>(new WandMarkerReprojection(uv, offset));
  }

 private:
  Eigen::Vector2d uv_;  // observed pixel
  double offset_;       // metres from marker A along the wand
};

// Reprojection of a free 3-D point (triangulation refinement, triangle
// markers; set the point constant to solve a camera pose from known points).
template <typename Model>
struct PointReprojection {
  explicit PointReprojection(const Eigen::Vector2d& uv) : uv_(uv) {}

  template <typename T>
  bool operator()(const T* intrinsics, const T* q, const T* t, const T* point, T* residuals) const {
    T p_cam[3];
    ceres::UnitQuaternionRotatePoint(q, point, p_cam);
    for (int i = 0; i < 3; ++i) p_cam[i] += t[i];
    T uv[2];
    if (!Model::ImgFromCam(intrinsics, p_cam, uv)) return false;
    residuals[0] = uv[0] - T(uv_.x());
    residuals[1] = uv[1] - T(uv_.y());
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector2d& uv) {
    return new ceres::AutoDiffCostFunction<PointReprojection, 2, Model::kNumParams, 4, 3, 3>(
        new PointReprojection(uv));
  }

 private:
  Eigen::Vector2d uv_;  // observed pixel
};

}  // namespace vsn
