// A Levenberg-Marquardt bundle adjuster written for the wand problem with
// fixed intrinsics (the global BA's usual case), and the reduced camera
// system it shares with the covariance.
//
// Why not Ceres here: Ceres's Schur eliminator has no static specialisation
// for the wand's 5-parameter frame block, and it serialises the reduced
// system's updates through one mutex per camera-camera block. With 55 of 64
// cameras seeing a frame it spent most of its time in those locks and held
// 7 GB for 64 cameras x 50 000 frames. The structure here is simple enough to
// do directly:
//   * per observation the projection's 2x3 Jacobian by automatic
//     differentiation (3-dimensional jets through the camera model); the
//     pose and wand blocks by the chain rule;
//   * per wand frame the 5x5 block V and the frame-camera blocks C, its
//     Cholesky factor V = L Lᵀ and Z = L⁻¹ C;
//   * the reduced camera system S = U - Zᵀ Z, accumulated densely (6 per
//     camera) by one GEMM per batch of frames, each thread on its own copy;
//   * a dense Cholesky solve of S, back-substitution for the frames.
// Parameter layout and tangent spaces are those of bundle.h: the rotation's
// tangent the rotation vector w, R <- Exp(w) R, as at every interface
// (Ceres's QuaternionManifold, used only inside bundle.cc and crb.cc, has
// w / 2).
// The loss, tolerances and iteration cap are BundleOptions's; damping and
// step control follow Ceres's LM (diagonal of JᵀJ clamped to [1e-6, 1e32],
// initial radius 1e4, the same radius updates); a robust loss enters by
// iteratively reweighted least squares (weight rho'), with the exact cost.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "host/lib/optim/bundle.h"

namespace vsn {

// Solves the state's problem (the used observations, BundleState::Used) with
// the intrinsics held. options.refine_intrinsics must be false. Writes the
// estimate back and fills `summary` like SolveBundle; false when the start
// is invalid (a marker behind its camera) or nothing is observed.
bool SolveBundleLM(const BundleOptions& options, BundleState* state, BundleSummary* summary);

// JᵀJ of the squared reprojection error at `state` over the used
// observations, the wand frames eliminated (Schur complement): the
// information matrix of the camera poses. Tangent per non-reference camera
// with used observations: [w (3, rotation vector, R <- Exp(w) R), dt (3)].
struct ReducedCameraSystem {
  Eigen::MatrixXd S;             // dim x dim, symmetric
  std::vector<int> pose_index;   // per camera: its first row in S, -1 when none
  double ssr = 0;                // sum of squared residuals (px^2)
  int num_residuals = 0;         // scalar residuals (2 per observation)
  int num_frames = 0;            // frames and points eliminated
  int num_frame_parameters = 0;  // their parameters (5 per wand frame, 3 per point)
};
bool ComputeReducedCameraSystem(const BundleState& state, int num_threads, ReducedCameraSystem* out,
                                std::string* error);

}  // namespace vsn
