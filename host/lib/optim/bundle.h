// Global bundle adjustment of a camera network on wand frames (the paper's
// eq. 13), its covariance, and the helpers the metrics share (residuals,
// triangulation).
//
// Parameter layout (one place):
//   camera c      cam_from_ref pose: q (4, ceres::QuaternionManifold) and
//                 t (3, metres); the reference camera's pose is the identity
//                 and held constant (the gauge). Intrinsics (the model's
//                 params) are constant unless refine_intrinsics.
//   wand frame f  one block of 6: point (3, metres: marker A in the
//                 reference camera frame) and dir (3, unit), on
//                 ProductManifold<EuclideanManifold<3>, SphereManifold<3>>:
//                 5 free parameters; marker k = point + offsets[k] * dir
//                 (eq. 11). (One block, not the two of cost_functions.h's
//                 WandMarkerReprojection: Ceres's Schur solvers need a single
//                 eliminated block per residual.)
//   unpaired point (WandFrame::is_point, points.csv): the same block with
//                 only `point` free (3 parameters; dir held), observed as
//                 marker 0 (offset 0).
// Tangent space at every interface (covariance here, calib/crb.h, bundle_lm.h's
// reduced camera system, track/calib_refine, track/drift_filter): per camera
// [w (3), dt (3)], w the rotation vector of a left increment, R <- Exp(w) R,
// t <- t + dt (metres); per frame [dpoint (3), ddir (2)], per point
// [dpoint (3)]. Ceres's QuaternionManifold delta is w / 2: only bundle.cc and
// crb.cc see it, inside.
// Intrinsics refined (refine_intrinsics, a mask of kIntrinsics*): the
// model's params in its order, fx fy cx cy first (camera_models.h), those
// outside the mask held.
//
// Problem building and solving are separate: BuildBundleProblem() fills a
// ceres::Problem from a BundleState; SolveBundle() builds, solves and writes
// the estimate back.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "host/lib/camera/camera.h"
#include "host/lib/geometry/geometry.h"
#include "host/lib/geometry/triangulation.h"

namespace ceres {
class Problem;
}

namespace vsn {

struct WandFrame {
  int64_t frame = 0;                                // the dataset's frame index
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // marker A, reference frame (m)
  Eigen::Vector3d dir = Eigen::Vector3d::UnitX();   // unit, A towards the last marker
  bool active = true;                               // in the problem
  bool is_point = false;  // an unpaired point (points.csv): `frame` is its id, dir unused
};

struct BundleObservation {
  int frame_index = 0;  // index into BundleState::frames
  int camera = 0;
  int marker = 0;
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  bool partial = false;  // labelled by projection (a partially seen wand)
  bool inlier = true;    // used in the problem
};

struct BundleState {
  std::vector<Camera> cameras;        // intrinsics (refined in place on request)
  std::vector<Rigid3d> cam_from_ref;  // per camera
  std::vector<char> camera_active;    // 1 = in the problem
  int reference = 0;                  // its pose is the identity, constant
  std::vector<char> camera_fixed;     // per camera (empty: none): pose held at its value
                                      // (partial recalibration: the cameras not re-solved)
  std::vector<double> offsets;        // marker distances from A along the wand (m)
  std::vector<WandFrame> frames;
  std::vector<BundleObservation> obs;

  int NumActiveCameras() const;
  int NumActiveFrames() const;  // wand frames only (not unpaired points)
  int NumActivePoints() const;  // unpaired points in the problem
  // Observations in the problem: inlier, active camera and frame.
  bool Used(const BundleObservation& o) const {
    return o.inlier && camera_active[o.camera] && frames[o.frame_index].active;
  }
  // The reference camera's and the held cameras' poses are not parameters.
  bool PoseFixed(int c) const {
    return c == reference || (c < static_cast<int>(camera_fixed.size()) && camera_fixed[c]);
  }
  Eigen::Vector3d Marker(int frame_index, int marker) const {
    const WandFrame& f = frames[frame_index];
    return f.point + offsets[marker] * f.dir;
  }
};

enum class LossKind { kSquared, kHuber, kCauchy };

// Which intrinsics a refining pass frees (a bit mask; 0 = none).
enum IntrinsicsMask : unsigned {
  kIntrinsicsNone = 0,
  kIntrinsicsFocal = 1,       // fx, fy
  kIntrinsicsCenter = 2,      // cx, cy
  kIntrinsicsDistortion = 4,  // every other parameter of the model
  kIntrinsicsAll = 7,
};
// True when parameter i of a model (fx fy cx cy first) is free under mask.
inline bool IntrinsicFree(unsigned mask, int i) {
  return (mask & (i < 2   ? kIntrinsicsFocal
                  : i < 4 ? kIntrinsicsCenter
                          : kIntrinsicsDistortion)) != 0;
}
// "focal", "focal,center", "center", "distortion", "all" (comma-separated
// words) into a mask; false for anything else (mask untouched).
bool ParseIntrinsicsMask(const std::string& text, unsigned* mask);
// Free parameters of a model with n params under mask.
inline int NumFreeIntrinsics(unsigned mask, int n) {
  int k = 0;
  for (int i = 0; i < n; ++i) k += IntrinsicFree(mask, i) ? 1 : 0;
  return k;
}

// The Ceres path's linear solver (the frames eliminated by the Schur
// complement in each): SPARSE_SCHUR, DENSE_SCHUR, or ITERATIVE_SCHUR
// preconditioned by SCHUR_JACOBI.
enum class CeresLinearSolver { kSparseSchur, kDenseSchur, kIterativeSchurJacobi };

struct BundleOptions {
  LossKind loss = LossKind::kSquared;  // robust loss on the 2-D residual
  double loss_scale_px = 2.0;          // the robust loss's scale (px)
  unsigned refine_intrinsics = 0;      // IntrinsicsMask: free these intrinsics of every camera,
                                       // with a Gaussian prior at their given values (MAP; the
                                       // terms below)
  double prior_sigma_px = 1.0;         // pixel sigma the prior's weights are scaled by
  double prior_focal = 0.02;           // prior std of fx, fy (fraction of the given value)
  double prior_center_px = 10.0;       // ... of cx, cy (px)
  double prior_distortion = 0.1;       // ... of each distortion coefficient (absolute)
  int max_iterations = 100;            // Levenberg-Marquardt iterations
  double function_tolerance = 1e-14;   // Ceres's relative cost change to stop
  double gradient_tolerance = 1e-14;   // Ceres's max-norm of the gradient
  double parameter_tolerance = 1e-14;  // Ceres's relative step size
  double step_sigmas = 0.1;            // bundle_lm.h also stops when a step moved the cameras
                                       // by less (Mahalanobis, sigma from the residuals)
  int num_threads = 2;                 // Jacobian evaluation and linear solver threads
  CeresLinearSolver ceres_solver = CeresLinearSolver::kSparseSchur;  // Ceres path's solver
  bool use_ceres = false;  // Ceres even with fixed intrinsics (else bundle_lm.h)
  bool verbose = false;    // Ceres's per-iteration log to stderr
};

struct BundleSummary {
  bool usable = false;
  std::string why;  // when !usable
  int iterations = 0;
  double initial_cost = 0, final_cost = 0;  // Ceres's 1/2 sum of squares (robustified)
  int num_residuals = 0;                    // scalars
  int num_parameters = 0;                   // free (tangent) parameters
  double seconds = 0;
  std::string report;  // Ceres's BriefReport()
};

// Fills `problem` (which must own its cost/loss functions and manifolds) with
// the used observations of `state`; the parameter blocks are the vectors in
// `blocks` (kept alive by the caller).
struct BundleBlocks {
  std::vector<std::array<double, 4>> q;
  std::vector<std::array<double, 3>> t;
  std::vector<std::vector<double>> intrinsics;
  // Per wand frame one block [point (3), dir (3)] on
  // ProductManifold<Euclidean<3>, Sphere<3>>: one block per frame, so that
  // every residual has a single Schur-eliminated block.
  std::vector<std::array<double, 6>> wand;
  void From(const BundleState& state);
  void To(BundleState* state) const;
};
void BuildBundleProblem(const BundleState& state, const BundleOptions& options,
                        BundleBlocks* blocks, ceres::Problem* problem);

// Build, solve, write back. False (with summary->why) when the solver fails.
// Fixed intrinsics go to SolveBundleLM (bundle_lm.h) unless use_ceres;
// refine_intrinsics to Ceres (BuildBundleProblem).
bool SolveBundle(const BundleOptions& options, BundleState* state, BundleSummary* summary);

// Predicted pixel of an observation's marker; nullopt when behind the camera.
std::optional<Eigen::Vector2d> Predict(const BundleState& state, const BundleObservation& o);

// Covariance of the camera centres from the Gauss-Newton Hessian JᵀJ at the
// state over the used observations, marginalising the wand frames (and the
// intrinsics when refine_intrinsics) by the Schur complement:
//   cov = sigma2 * (J^T J)^-1, the reference camera fixed.
// sigma2 < 0 estimates it as SSR / (n - p) (per coordinate). Centres are in
// the reference camera frame (m). False when the Hessian is singular.
struct CameraCovariance {
  std::vector<Eigen::Matrix3d> center_cov;            // per camera (zero for reference / inactive)
  std::vector<Eigen::Matrix<double, 6, 6>> pose_cov;  // tangent [w, dt] (see the top)
  double sigma2 = 0;                                  // per-coordinate variance used (px^2)
  int num_residuals = 0, num_parameters = 0;
};
// A pose covariance in Ceres's tangent [dq, dt] (QuaternionManifold: the
// quaternion delta, w = 2 dq) in the interfaces' tangent [w, dt]: D P D with
// D = diag(2, 2, 2, 1, 1, 1) (exact in floating point). For bundle.cc and
// crb.cc, which build their Jacobians through Ceres's manifold.
inline Eigen::Matrix<double, 6, 6> PoseCovFromCeresTangent(const Eigen::Matrix<double, 6, 6>& P) {
  Eigen::Matrix<double, 6, 1> d;
  d << 2, 2, 2, 1, 1, 1;
  return d.asDiagonal() * P * d.asDiagonal();
}
// refine_intrinsics: the IntrinsicsMask of the pass (its free intrinsics are
// marginalised too).
bool ComputeCameraCovariance(const BundleState& state, unsigned refine_intrinsics, double sigma2,
                             CameraCovariance* cov, std::string* error);

}  // namespace vsn
