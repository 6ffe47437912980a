// The world frame from the floor triangle (the paper's eqs. 14-15): the four
// markers D, E, F, G at known world coordinates, identified in the calibrated
// cameras, are triangulated in the reference camera's frame; Kabsch (rotation
// and translation only: the wand fixed the scale) aligns the known points to
// them; Levenberg-Marquardt on the reprojection error of the known world
// points over every camera then refines the reference camera's pose in the
// world, the relative poses held fixed.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "host/lib/camera/camera.h"
#include "host/lib/dataset/dataset.h"
#include "host/lib/geometry/geometry.h"
#include "host/lib/calib/observations.h"

namespace vsn {

// Rotation and translation with dst ≈ R src + t (least squares; Kabsch with
// the reflection fix). Needs >= 3 non-collinear points.
bool Kabsch(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst,
            Rigid3d* dst_from_src);

struct WorldFrameResult {
  bool ok = false;
  std::string why;         // when !ok
  Rigid3d ref_from_world;  // x_ref = R x_world + t
  double rms_px = 0;       // 2-D reprojection RMS of the triangle observations
  int observations = 0;    // triangle observations used
  int markers_triangulated = 0;
};

// triangle_obs: marker = index into triangle.names (0..3). Cameras with
// calibrated[c] == 0 are ignored.
WorldFrameResult SolveWorldFrame(const std::vector<Camera>& cameras,
                                 const std::vector<Rigid3d>& cam_from_ref,
                                 const std::vector<char>& calibrated,
                                 const std::vector<MarkerObservation>& triangle_obs,
                                 const TriangleSpec& triangle);

}  // namespace vsn
