// One wand frame (or unpaired point) fitted to its observations with the
// cameras held fixed: the structure step of the bundle adjustment, alone.
// Used to test hypotheses about which blob is which marker, and for the
// leverage of an observation (standardized_residuals.h).
#pragma once

#include <vector>

#include "host/lib/optim/bundle.h"

namespace vsn {

// The frame's parameters: its point (3) and, for a wand frame, two tangent
// directions of its unit direction (the wand length is fixed): 5 or 3.
int FrameParameterCount(const WandFrame& frame);

// The frame moved by h along parameter k (0-2: the point, metres; 3-4: the
// direction, radians, about two axes perpendicular to it).
WandFrame PerturbFrame(const WandFrame& frame, int k, double h);

// The observations' 2-D errors (uv minus prediction) and their Jacobian
// with respect to the frame's parameters (forward differences; columns
// beyond FrameParameterCount are zero), for observations of `frame` (their
// frame_index is ignored); (*ok)[j] = 0 where one does not project. Returns
// how many do.
int FrameResiduals(const BundleState& state, const WandFrame& frame,
                   const std::vector<BundleObservation>& obs, std::vector<Eigen::Vector2d>* errors,
                   std::vector<Eigen::Matrix<double, 2, 5>>* jacobians, std::vector<char>* ok);

// Gauss-Newton on the frame's parameters from *frame; returns the final sum
// of squared errors (px^2), +inf when the fit failed (a point behind a
// camera, fewer scalars than parameters).
double FitFrame(const BundleState& state, const std::vector<BundleObservation>& obs,
                WandFrame* frame, int iterations = 8);

}  // namespace vsn
