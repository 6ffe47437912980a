// Accuracy metrics of the paper's Section IV-A on a solved bundle state.
// Reprojection RMS everywhere is the RMS over observed markers of the 2-D
// distance |p - p_hat| (OpenCV's convention); the paper's per-coordinate
// epsilon_r is that over sqrt(2).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "host/lib/optim/bundle.h"
#include "host/lib/camera/camera.h"
#include "host/lib/dataset/dataset.h"
#include "host/lib/geometry/geometry.h"
#include "host/lib/calib/observations.h"

namespace vsn {

struct ReprojectionStats {
  double rms = 0;                  // px, over all used observations
  std::vector<double> per_camera;  // px
  std::vector<int> count;          // used observations per camera
  std::vector<int> partial;        // ... labelled by projection
  int total = 0;
};
ReprojectionStats ComputeReprojection(const BundleState& state);

// epsilon_d (eq. 16): every marker of every used frame triangulated freely
// (from the cameras whose observation of it is used, >= 2), and the RMS of
// |X_first - X_last| - wand length over the frames where both are. Metres.
double WandLengthRms(const BundleState& state, double wand_length, int* num_frames);

// One frame of epsilon_d: its triangulated length's error and predicted
// standard deviation (pixel noise sigma_px per coordinate propagated through
// the two ends' triangulations), and the cameras whose observations made it.
struct WandLengthError {
  int frame_index = -1;      // into state.frames
  double error = 0;          // |X_last - X_first| - wand length (m)
  double predicted_sd = -1;  // m (-1 when sigma_px <= 0 or a triangulation is singular)
  std::vector<int> cameras;  // sorted, unique
};
// Every frame as WandLengthRms triangulates it, from the cameras `use`
// allows (empty: all).
std::vector<WandLengthError> WandLengthErrors(const BundleState& state, double wand_length,
                                              double sigma_px, const std::vector<char>& use = {});

// epsilon_e (eq. 17) per triangle marker: each marker triangulated from its
// observations in the calibrated cameras (cam_from_world), its distance to
// the known world coordinates (metres; -1 when fewer than 2 cameras see it).
std::vector<double> TriangleErrors(const std::vector<Camera>& cameras,
                                   const std::vector<Rigid3d>& cam_from_world,
                                   const std::vector<char>& calibrated,
                                   const std::vector<MarkerObservation>& triangle_obs,
                                   const TriangleSpec& triangle);

}  // namespace vsn
