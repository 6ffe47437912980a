// The Cramér-Rao bound of the camera centres for wand calibration: the
// covariance sigma^2 (J^T J)^-1 of the global bundle adjustment's parameters
// (host/lib/optim/bundle.h layout) with J evaluated at the TRUE poses and wand
// frames, in the same gauge as the estimator (the reference camera fixed, the
// scale by the wand), the wand frames marginalised. No unbiased estimator of
// the centres from the same observations has a smaller covariance.
//
// Extensions (issue 14): unpaired points as free 3-D blocks, frames seen
// whole by one camera and partly by another, free intrinsics (focal, centre
// or all) at the true values, no prior.
//
// Also the readers of the simulator's truth folder (DATASET/truth/):
// cameras.yaml (cam<i>: R, t), cameras/cam<i>.yaml (true intrinsics),
// wand.csv (frame, A, B[, C] world metres), blobs_labelled.csv (frame,
// camera, marker, u, v, u_true, v_true) and points.csv (point, x, y, z).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "host/lib/camera/camera.h"
#include "host/lib/dataset/dataset.h"
#include "host/lib/geometry/geometry.h"
#include "host/lib/calib/observations.h"

namespace vsn {

struct TruthFolder {
  std::vector<Rigid3d> cam_from_world;
  std::vector<Camera> cameras;  // cameras/cam<i>.yaml, the true intrinsics (empty when absent)
  std::vector<int64_t> wand_frames;
  std::vector<std::vector<Eigen::Vector3d>> wand_markers;  // per frame, world metres
  std::vector<MarkerObservation> labelled;  // wand blobs with a marker label (>= 0) only
  std::vector<MarkerObservation>
      labelled_true;                    // the same at u_true, v_true (when the file has them)
  std::vector<int64_t> point_ids;       // points.csv (point,x,y,z; empty when absent)
  std::vector<Eigen::Vector3d> points;  // world metres, one per id
};
// Reads cameras.yaml (always), cameras/ and points.csv (when present),
// wand.csv and blobs_labelled.csv (when `with_wand`). Errors name the file
// (and line).
bool ReadTruthFolder(const std::string& dir, bool with_wand, TruthFolder* truth,
                     std::string* error);

// Which wand frames enter the bound.
enum class CrbFrames {
  kFull,  // frames where >= 2 cameras see the whole wand (today's estimator's rule)
  kAny,   // frames whose labelled observations come from >= 2 cameras and give > 5 scalars
};

// Intrinsic parameters free in the bound (no prior), for every camera.
struct FreeIntrinsics {
  bool focal = false;   // fx, fy
  bool center = false;  // cx, cy
  bool all = false;     // every parameter of the model
  bool Any() const { return focal || center || all; }
  // The model's parameter indices (camera_models.h order), ascending.
  std::vector<int> Indices(CameraModelId model) const;
};
// "focal", "focal,center", "center", "all" (or "none"); false on anything else.
bool ParseFreeIntrinsics(const std::string& text, FreeIntrinsics* free);

// The problem at the truth: cameras (the TRUE intrinsics), poses, the wand
// frames (markers in world coordinates) and their labelled observations (uv
// not used: the Jacobian is taken at the noise-free projection), and the
// unpaired points (world) with their observations (points.csv rows; uv not
// used either). Each wand frame (5 parameters) and each point (3) is a free
// block, marginalised.
struct CrbProblem {
  std::vector<Camera> cameras;
  std::vector<Rigid3d> cam_from_world;
  WandSpec wand;
  std::vector<int64_t> frames;
  std::vector<std::vector<Eigen::Vector3d>> markers;
  std::vector<MarkerObservation> obs;
  std::vector<int64_t> point_ids;
  std::vector<Eigen::Vector3d> points;
  std::vector<UnpairedObservation> point_obs;
};

struct CrbOptions {
  double sigma = 1.0;         // pixel noise, px per coordinate
  int reference = 0;          // the camera held fixed (the gauge)
  FreeIntrinsics intrinsics;  // free intrinsics (default: all fixed)
};

struct CrbResult {
  std::vector<Eigen::Matrix3d> center_cov_ref;  // per camera, reference camera frame (m^2)
  std::vector<double> center_rms;               // sqrt(trace): RMS 3-D centre error bound (m)
  // Per camera, the covariance of cam_from_ref in the tangent [w, dt] of bundle.h (w the
  // rotation vector, R <- Exp(w) R; zero for the reference camera).
  std::vector<Eigen::Matrix<double, 6, 6>> pose_cov;
  // Per camera, the free intrinsics' indices and their covariance (px^2, ...).
  std::vector<std::vector<int>> intrinsic_index;
  std::vector<Eigen::MatrixXd> intrinsic_cov;
  int num_residuals = 0;
  int num_parameters = 0;
  int num_frames = 0;  // wand frames in the problem
  int num_points = 0;  // unpaired points in the problem
};

// sigma^2 (J^T J)^-1 over the camera-side parameters (poses but the
// reference's, and the free intrinsics of every camera), the frames and
// points marginalised by the Schur complement. Frames and points seen by
// fewer than 2 cameras, or with fewer scalars than parameters, are left out.
// False (with a reason) when the information matrix is singular.
bool ComputeCrb(const CrbProblem& problem, const CrbOptions& options, CrbResult* result,
                std::string* error);

// The same for wand frames only, intrinsics fixed (the original interface).
bool ComputeCrb(const std::vector<Camera>& cameras, const std::vector<Rigid3d>& cam_from_world,
                int reference, const WandSpec& wand, const std::vector<int64_t>& frames,
                const std::vector<std::vector<Eigen::Vector3d>>& markers,
                const std::vector<MarkerObservation>& obs, double sigma, CrbResult* result,
                std::string* error);

// The observations of the frames `frames` selects from labelled truth (kFull:
// every labelled marker of frames where >= 2 cameras see the whole wand).
std::vector<MarkerObservation> SelectCrbObservations(const std::vector<MarkerObservation>& labelled,
                                                     int num_markers, CrbFrames frames);
// SelectCrbObservations(..., kFull): the observations the estimator would use.
std::vector<MarkerObservation> EstimatorObservations(const std::vector<MarkerObservation>& labelled,
                                                     int num_markers);

}  // namespace vsn
