// Resection: a camera's pose from 3-D points and their pixels (PnP RANSAC on
// normalised image coordinates, OpenCV's EPnP inside RANSAC, optionally
// refined by Levenberg-Marquardt on the inliers). The one home of PnP for
// calibration: incremental registration, re-initialising a camera that the
// robust pass could not reconcile, and the pairwise one-view start.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "host/lib/camera/camera.h"
#include "host/lib/geometry/geometry.h"

namespace vsn {

struct ResectionOptions {
  double threshold_px = 4.0;  // RANSAC inlier threshold (pixels, at the camera's mean focal)
  int max_trials = 500;       // RANSAC iterations
  bool refine = false;        // Levenberg-Marquardt on the inliers after RANSAC
  int min_inliers = 6;        // fewer: failure
};

// cam_from_points: x_cam = R X + t for the points X. Pixels whose ray is not
// in front of the camera (z <= 0.05 of the unit bearing) are left out;
// *inliers (optional) gets the indices into X / uv of RANSAC's inliers.
// False when fewer than max(6, min_inliers) usable pairs or RANSAC fails.
bool ResectCamera(const Camera& camera, const std::vector<Eigen::Vector3d>& X,
                  const std::vector<Eigen::Vector2d>& uv, const ResectionOptions& options,
                  Rigid3d* cam_from_points, std::vector<int>* inliers = nullptr);

// Refinement of one camera's pose alone (Gauss-Newton on the reprojection
// error, the points held fixed): the recovery of a bumped camera
// (host/lib/track/calib_monitor.h). The pose is perturbed on the left in the
// camera frame, R' = exp(w) R, t' = exp(w) t + v, parameters (w, v). info
// (optional, one per pair) weights each residual by a 2x2 information
// matrix (S^-1: the points' own uncertainty); *cov_per_px2 gets
// (sum J^T info J)^-1 at the solution (6x6: times sigma^2 the covariance);
// *rms_px the RMS of the 2-D residuals. False with fewer than 6 pairs in
// front of the camera or a singular system.
bool RefineCameraPose(const Camera& camera, const std::vector<Eigen::Vector3d>& X,
                      const std::vector<Eigen::Vector2d>& uv,
                      const std::vector<Eigen::Matrix2d>* info, Rigid3d* cam_from_world,
                      Eigen::Matrix<double, 6, 6>* cov_per_px2, double* rms_px = nullptr);

// The projection of X by the pose and its 2x6 Jacobian with respect to (w, v)
// above (the Cramer-Rao bound of resection is sigma^2 (sum J^T J)^-1).
bool PoseJacobian(const Camera& camera, const Rigid3d& cam_from_world, const Eigen::Vector3d& X,
                  Eigen::Vector2d* uv, Eigen::Matrix<double, 2, 6>* J);

// The difference of two poses in those parameters: b = exp(w) a, v = t_b -
// exp(w) t_a (rotation angle |w| rad; use Center() for the camera's move).
Eigen::Matrix<double, 6, 1> PoseDifference(const Rigid3d& a, const Rigid3d& b);

}  // namespace vsn
