// Incremental registration of cameras, for recordings whose pairwise links
// are too weak to chain (a few dozen digitised frames, pairs sharing 1-16
// whole-wand frames): the pattern of COLMAP's incremental mapper.
//   1. seed: when fewer than two cameras have a pose, the best-conditioned
//      pair (most RANSAC inliers of an essential matrix on every
//      correspondence the two share: unpaired points and wand markers; a
//      2-marker wand's frames enter with both matchings) gives two poses;
//   2. every wand frame and unpaired point seen by >= 2 registered cameras is
//      triangulated; the scale is set from the median wand length as soon as
//      a wand frame is triangulated;
//   3. the unregistered camera that sees most triangulated markers and points
//      is added by resection (PnP RANSAC on bearings, then refined on its
//      inliers); back to 2 until no camera can be added.
// The poses only initialise the global bundle adjustment.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "host/lib/camera/camera.h"
#include "host/lib/geometry/geometry.h"

namespace vsn {

// One camera's view of an item: uv per marker (a wand frame: the wand's
// markers in label order; an unpaired point: one).
struct RegistrationView {
  int camera = 0;
  std::vector<Eigen::Vector2d> uv;
};

// A wand frame seen whole by its views, or an unpaired point.
struct RegistrationItem {
  bool is_point = false;
  std::vector<RegistrationView> views;
};

struct RegistrationOptions {
  double pixel_sigma = 1.0;        // assumed pixel noise (px): sets the RANSAC thresholds
  double ransac_sigmas = 4.0;      // RANSAC thresholds in sigmas
  int min_seed_inliers = 10;       // a seed pair needs at least this many inlier correspondences
  int min_resection_inliers = 10;  // a resection needs at least this many inliers (and 60 %)
  double min_seed_parallax_deg = 1.0;  // median triangulation angle of the seed pair, at least
  bool labels_ambiguous = false;       // 2-marker wand: A/B not matched across a frame's views
  uint64_t seed = 1;                   // RANSAC seed (reproducible)
};

struct RegistrationResult {
  // Per camera: the pose in the reference camera's frame (given ones are
  // kept), nullopt when it could not be registered.
  std::vector<std::optional<Rigid3d>> cam_from_ref;
  std::vector<std::string> how;  // per newly registered camera, how ("" for given ones)
  bool scaled = false;           // the scale comes from triangulated wand frames
  int reference = -1;            // the gauge camera: the given one, or (when it could not be
                                 // registered after a seed) the first registered camera
  std::string why;               // when the reference camera could not be registered
};

// `offsets`: the markers' distances from A along the wand (m). `poses`: the
// cameras that already have one (the reference's is the identity), nullopt
// for the others.
RegistrationResult RegisterCameras(const std::vector<Camera>& cameras,
                                   const std::vector<RegistrationItem>& items,
                                   const std::vector<double>& offsets, int reference,
                                   const std::vector<std::optional<Rigid3d>>& poses,
                                   const RegistrationOptions& options);

}  // namespace vsn
