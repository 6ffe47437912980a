// Labelled observations and pairwise results: the data passed between wand
// identification (host/lib/calib/wand_id.*), pairwise calibration
// (host/lib/calib/pairwise.*) and the global solver (host/lib/calib/calibrate.*).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "host/lib/geometry/geometry.h"

namespace vsn {

// Marker `marker` of the wand (0 = A, 1 = B, 2 = C; a 2-marker wand has A, B)
// seen by `camera` in frame `frame`, at pixel `uv`.
struct MarkerObservation {
  int64_t frame = 0;
  int camera = 0;
  int marker = 0;
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
};

// All labelled wand observations of a dataset, sorted by (frame, camera, marker).
struct WandObservations {
  int num_cameras = 0;
  int num_markers = 3;  // 2 or 3
  // 2-marker wand: A/B are the blob order in each camera-frame, not yet
  // matched across cameras (see wand_id.h; pairwise.h resolves them per pair).
  bool labels_ambiguous = false;
  std::vector<MarkerObservation> obs;
};

// Result of calibrating one camera pair (a is the pair's reference).
struct PairCalibration {
  int cam_a = 0;
  int cam_b = 0;
  bool ok = false;
  std::string why;            // when !ok: "12 common frames (need 30)", "RANSAC failed", ...
  Rigid3d b_from_a;           // pose of camera b relative to camera a, metres (wand scale)
  double rms_px = 0.0;        // RMS of 2-D reprojection distances after pairwise BA (px)
  int num_common_frames = 0;  // frames with the whole wand seen by both
  int num_used_frames = 0;    // frames kept after RANSAC / length checks
  // 2-marker wand (labels_ambiguous): frames where b's A/B labels are the
  // other way round from a's (as decided by the pair's epipolar geometry).
  std::vector<int64_t> b_swapped;
};

}  // namespace vsn
