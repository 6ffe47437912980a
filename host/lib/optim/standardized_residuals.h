// Reprojection residuals standardised by their leverage, so that a robust
// scale and an outlier test see every observation at the same noise level.
//
// A least-squares residual r_i = z_i - f_i(x_hat) has covariance
// sigma^2 (I - H_ii), H = J (J^T J)^-1 J^T the hat matrix: an observation of
// an unpaired point seen by two cameras keeps a quarter of its noise (4
// scalars, 3 parameters), a wand seen by 8 cameras almost all of it. A median
// taken over raw residuals therefore underestimates sigma where the
// structure has few observations per parameter (sparse recordings with
// unpaired points: about 0.6 sigma), and a fixed-sigma gate then cuts into
// the good observations of the well-observed blocks (which biases the final
// RMS low). The hat matrix is taken block-local: H_ii from the Jacobian of
// the observation's own structure block (a wand frame's 5 parameters, a
// point's 3) over that block's used observations; the cameras' share of the
// leverage (6 parameters against hundreds of observations) is neglected.
// An observation that is not used (an outlier so far) is compared with its
// prediction's variance sigma^2 (I + J_i N^-1 J_i^T) instead. A block with
// at least twice as many used observations as parameters takes the average
// leverage p / (2 n) for each (cheap: no Jacobian).
#pragma once

#include <vector>

#include "host/lib/optim/bundle.h"

namespace vsn {

struct StandardizedResidual {
  bool valid = false;    // false: camera or frame not in the problem, or no projection
  double d2 = 0;         // sum of the squared standardised components (px^2 at unit variance)
  int dof = 0;           // components kept (1 or 2; a direction the block fits exactly is dropped)
  double z[2] = {0, 0};  // the standardised components (px)
};

// One entry per state.obs, for observations of active cameras and frames.
std::vector<StandardizedResidual> StandardizeResiduals(const BundleState& state);

// Per-coordinate sigma from the standardised components: 1.4826 x their
// median absolute value (0 when there are none).
double RobustSigmaOf(const std::vector<StandardizedResidual>& residuals);

}  // namespace vsn
