// Resection: a camera's pose from 3-D points and their pixels (PnP RANSAC on
// normalised image coordinates, OpenCV's EPnP inside RANSAC, optionally
// refined by Levenberg-Marquardt on the inliers). The one home of PnP for
// calibration: incremental registration, re-initialising a camera that the
// robust pass could not reconcile, and the pairwise one-view start.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "host/lib/camera.h"
#include "host/lib/geometry.h"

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

}  // namespace vsn
