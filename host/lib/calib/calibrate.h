// The whole extrinsic calibration of a camera network from wand frames (the
// paper's Section III, done as a maximum-likelihood estimator):
//   1. wand identification (full-wand views, host/lib/calib/wand_id.h)
//   2. pairwise calibration of every camera pair (host/lib/calib/pairwise.h)
//   3. vision graph, Dijkstra from the reference camera, poses chained along
//      the shortest paths (eq. 12; host/lib/calib/vision_graph.h)
//   4. triangulation of the wand frames seen whole by >= 2 cameras
//   5. labelling of partially seen wands by projection (1-2 markers visible
//      in a camera, or a view the identification rejected)
//   6. global bundle adjustment (eq. 13; host/lib/optim/bundle.h): robust loss and
//      outlier rejection passes, then a final pass with the plain squared
//      loss on the inliers (maximum likelihood under Gaussian pixel noise)
//   7. optional refinement of the intrinsics (in the final pass)
//   8. world frame from the floor triangle (eqs. 14-15), else the reference
//      camera's frame
//   9. metrics (host/lib/calib/metrics.h): epsilon_d, epsilon_e, reprojection RMS,
//      per-camera position standard deviation from the covariance.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "host/lib/optim/bundle.h"
#include "host/lib/camera/camera.h"
#include "host/lib/dataset/dataset.h"
#include "host/lib/geometry/geometry.h"
#include "host/lib/calib/observations.h"
#include "host/lib/calib/vision_graph.h"
#include "host/lib/calib/wand_id.h"

namespace vsn {

struct CalibrationResult;

struct CalibrateOptions {
  int reference_camera = 0;  // its frame is the BA gauge (and the world without a triangle)
  // Partial recalibration and refinement (`vsncal calibrate --from FILE
  // [--cameras LIST]`): the poses of `from` start the bundle adjustment
  // instead of the pairwise stage and the vision graph, and its world frame
  // is kept. With `recalibrate` non-empty only those cameras are solved
  // (registered by resection on the wand frames the others triangulate,
  // then refined), every other camera calibrated in `from` held at its
  // pose; empty: every camera refined from its pose, the reference camera
  // of `from` the gauge. Null: a full calibration.
  std::shared_ptr<const CalibrationResult> from;
  std::string from_name;         // the file `from` was read from (for the output)
  std::vector<int> recalibrate;  // camera indices

  unsigned refine_intrinsics = 0;   // IntrinsicsMask (bundle.h) freed in the final pass, with
                                    // a prior at the given values (0: intrinsics held)
  WandIdOptions wand_id;            // wand and triangle identification tolerances
  VisionGraphOptions graph;         // INF edges of the vision graph
  int pair_min_common_frames = 30;  // pairs sharing fewer full-wand frames are not calibrated
  uint64_t seed = 1;                // RANSAC / selection seed (reproducible)
  bool fallback_pairwise = false;   // pair_init.h's minimal pairwise stage instead of pairwise.h
  double init_length_tol =
      0.05;  // frames whose triangulated wand length is off by more (fraction) wait for pass 2
  double length_chi2 = 10.83;          // ... unless within this chi-square (1 dof, 99.9 %) of the
                                       // length's own predicted variance (far frames are uncertain)
  bool register_incrementally = true;  // cameras the vision graph does not reach: seed pair
                                       // and resection (registration.h)
  double assumed_sigma_px = 2.0;       // pixel noise assumed before it is estimated (px; RANSAC
                                       // thresholds of the registration: generous)
  bool use_partial = true;             // label partially seen wands by projection and use them
  double partial_gate_px = 3.0;  // gate for assigning a blob to a projected marker, at least (px)
  double partial_gate_sigmas = 6.0;  // ... and this many estimated pixel sigmas
  int robust_passes = 1;             // robust-loss BA passes, each followed by outlier rejection
  int robust_max_frames = 1000;      // the first robust pass on at most this many frames (0 = all)
  LossKind robust_loss = LossKind::kHuber;  // loss of the robust passes
  double robust_scale_px = 1.0;             // its scale (px), at least; widened to 2 sigma
  double outlier_sigmas = 5.0;  // observations with a 2-D error above this many sigmas are outliers
  double outlier_floor_px = 0.5;     // ... but never below this (px)
  int min_camera_observations = 20;  // fewer used observations: the camera is not calibrated
  int robust_max_iterations = 30;    // LM iterations of a robust pass
  int final_max_iterations = 200;    // LM iterations of the final pass
  double robust_tolerance = 1e-8;    // Ceres function/gradient/parameter tolerance, robust passes
  double final_tolerance = 1e-10;    // ... of the final pass (noise-free data still reach ~4e-8 px)
  int num_threads = 2;               // threads of the pairwise stage and the BA
  CeresLinearSolver ceres_solver = CeresLinearSolver::kSparseSchur;  // Ceres BA's solver
  bool ceres_ba = false;           // global BA by Ceres also with fixed intrinsics (baseline)
  bool compute_covariance = true;  // position_std from the final problem's covariance
  bool verbose = false;            // stage log to stderr
  bool progress = false;           // one line per stage on stderr once a run takes over 2 s
};

struct CameraCalibration {
  bool calibrated = false;
  std::string reason;                                      // when !calibrated
  Camera camera;                                           // intrinsics (refined when asked)
  Rigid3d cam_from_world;                                  // x_cam = R x_world + t, metres
  double rms_px = 0;                                       // RMS of 2-D distances |p - p_hat| (px)
  int observations = 0;                                    // marker observations used
  int partial_observations = 0;                            // ... of which labelled by projection
  Eigen::Vector3d position_std = Eigen::Vector3d::Zero();  // centre std in the world frame (m)
  std::string init;  // how the initial pose was found ("vision graph: 0-3-5", "incremental: ...")
  int dijkstra_parent = -1;      // previous camera on the shortest path
  double dijkstra_distance = 0;  // summed pairwise RMS along it (px)
  // Free-running cameras (calibrate --unsynchronized, host/lib/calib/unsync.h): the
  // reference camera's time t_ref = (1 + time_rate) * t + time_offset_s of
  // this camera's frame time t (blobs.csv's t); standard deviations from the
  // covariance (-1 when it could not be computed).
  bool has_time = false;
  double time_offset_s = 0;
  double time_offset_std_s = -1;
  bool has_rate = false;  // the rate was estimated (else held at 0 and not written)
  double time_rate = 0;   // fraction (calibration.yaml: time_rate_ppm)
  double time_rate_std = -1;
};

struct CalibrationResult {
  bool usable = false;  // at least the reference and one more camera calibrated
  std::string why;      // when !usable
  bool all_calibrated = false;
  int num_cameras = 0;
  int reference_camera = 0;
  std::string world_frame = "reference_camera";  // or "triangle"
  Rigid3d ref_from_world;                        // the reference camera's pose in the world
  std::vector<CameraCalibration> cameras;

  // Metrics (host/lib/calib/metrics.h).
  double reprojection_rms = 0;              // px, RMS of 2-D distances over all used observations
  double reprojection_rms_coord = 0;        // px, per coordinate (the paper's epsilon_r)
  double wand_length_rms = 0;               // epsilon_d (eq. 16), metres
  int wand_length_frames = 0;               // frames in epsilon_d
  std::vector<std::string> triangle_names;  // E, F, G, D
  std::vector<double> triangle_errors;      // epsilon_e per marker (eq. 17), metres
  double triangle_rms_px = 0;               // reprojection RMS of the world-frame solve
  double sigma_px = 0;                      // estimated per-coordinate pixel sigma
  int num_residuals = 0;                    // n: residual scalars of the final BA
  int num_parameters = 0;                   // p: free parameters of the final BA

  // Diagnostics for reports.
  Eigen::MatrixXd pairwise_rms;       // px, -1 where the graph has no edge (INF)
  Eigen::MatrixXi common_frames;      // full-wand frames shared by each pair
  std::vector<std::string> pair_why;  // row-major, why a pair has no edge
  std::vector<std::vector<int>> components;
  std::vector<std::pair<int64_t, int>> outliers;  // rejected (frame, camera)
  int num_wand_frames = 0;                        // frames in the final BA
  int num_observations = 0;                       // marker observations in the final BA
  int num_partial_observations = 0;               // ... labelled by projection
  int num_points = 0;                             // unpaired points (points.csv) in the final BA
  WandIdStats wand_id_stats;
  // Checks of what the user typed (wand.yaml, camera files) against the data.
  std::string input_error;    // set: the inputs contradict the data (nothing should be written)
  double observed_ab_bc = 0;  // 3-marker wand: median |AB| / |BC| of freely triangulated frames
  // Per camera a verdict: "pass", "warn" or "fail", and what to do (empty on pass).
  std::vector<std::string> verdict;
  std::vector<std::string> next_step;
  std::vector<std::pair<std::string, double>> stage_seconds;
  BundleState state;  // the final BA state (reference-camera frame)
};

// The whole pipeline on a dataset. False only on a programming-level error
// (*error); a calibration that leaves cameras out is reported in result.
bool Calibrate(const Dataset& dataset, const CalibrateOptions& options, CalibrationResult* result,
               std::string* error);

// Steps 3-9 from labelled full-wand views and pairwise results (tests and
// tools may pass their own).
bool CalibrateFromPairs(const Dataset& dataset, const WandObservations& full_views,
                        const std::vector<PairCalibration>& pairs, const CalibrateOptions& options,
                        CalibrationResult* result, std::string* error);

}  // namespace vsn
