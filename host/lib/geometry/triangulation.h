// A point and posed cameras: its pixel in one (Project) and its position from
// two or more (TriangulatePoint). The one home of both: the calibration
// stages, the tracker, the report and the simulator go through them.
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "host/lib/camera/camera.h"
#include "host/lib/geometry/geometry.h"

namespace vsn {

// The pixel of point x (in frame x) in a camera posed cam_from_x; nullopt
// when it is behind the camera or outside the model's domain.
std::optional<Eigen::Vector2d> Project(const Camera& camera, const Rigid3d& cam_from_x,
                                       const Eigen::Vector3d& x);

// Linear multi-view triangulation from bearings (minimises the summed squared
// distances to the rays), refined by Gauss-Newton on the reprojection error.
// Cameras are given as cam_from_x poses; the result is in x. False when fewer
// than 2 rays or a degenerate geometry.
// `information`, when given: JᵀJ of the reprojection error at the result
// (px⁻² m²... i.e. the point's covariance is sigma² information⁻¹).
bool TriangulatePoint(const std::vector<const Camera*>& cameras,
                      const std::vector<Rigid3d>& cam_from_x,
                      const std::vector<Eigen::Vector2d>& uv, Eigen::Vector3d* x,
                      int gauss_newton_iterations = 5, Eigen::Matrix3d* information = nullptr);

}  // namespace vsn
