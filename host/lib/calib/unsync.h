// Calibration with free-running, unsynchronized cameras (issue 22;
// `vsncal calibrate --unsynchronized`). blobs.csv carries t, each camera's
// board time of its frame (own clock), and `frame` is each camera's own
// counter. Per camera the map to the reference camera's clock is
//   t_ref = (1 + rate_c) * t_c + offset_c      (reference: rate 0, offset 0).
//
// Stages (one function each):
//   1. frame times: per camera its (frame, t) rows; the reference camera's
//      frame grid T_k = a + P k (least-squares line through its rows);
//   2. wand identification in every camera-frame (wand_id.h, 3-marker wand);
//   3. coarse offsets (CoarseOffsets): for each candidate offset on a grid
//      of one frame period over the overlap of the recordings, the camera's
//      labelled views interpolated linearly to the reference's frame times
//      and the smallest eigenvalue of the linear 8-point system on their
//      bearings (algebraic epipolar error) per correspondence; the best
//      candidate, refined on a grid of P/20 around it. A camera that shares
//      too few frames with the reference is related to a camera already
//      placed instead;
//   4. initial calibration (PairToReference + Calibrate): each camera's views
//      interpolated linearly in corrected time to the reference's frames,
//      a synchronized dataset on the reference grid, the whole triggered
//      pipeline (calibrate.h) on it;
//   5. continuous-time bundle adjustment (in CalibrateUnsynchronized): the wand's
//      path (its 5 parameters) a uniform cubic B-spline over knots
//      knot_frames reference periods apart, in the reference camera's frame
//      (its pose the identity, its clock the time base); every camera's
//      observation of its frame j, the reference's too, compared with the
//      projection of the wand on the spline at its corrected time; offsets
//      (and rates) as parameters. The knots are not the reference's frames:
//      with one free wand state per reference frame, their alternating
//      (Nyquist) pattern fits the reference's noise while a camera half a
//      frame away does not see it, which pulled every offset towards half a
//      frame (0.3-0.4 period at 0.5 px without a prior, 0.07-0.13 with
//      one). A weak motion prior on the control points' second differences
//      (accel_std_mps2) holds the spline where few cameras see the wand;
//      Huber pass, outliers (> 5 sigma), squared-loss passes until the
//      spline segments stay; standard deviations from the covariance
//      (ceres::Covariance, scaled by sigma^2 = SSR / (n - p)).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "host/lib/calib/calibrate.h"
#include "host/lib/dataset/dataset.h"
#include "host/lib/geometry/geometry.h"
#include "host/lib/calib/observations.h"

namespace vsn {

struct UnsyncOptions {
  bool estimate_rates = false;         // rates as BA parameters (else held at 0; see README:
                                       // on short recordings they do not converge yet)
  int min_common_frames = 30;          // coarse search: interpolated views a candidate needs
  int coarse_max_frames = 200;         // reference frames used per candidate (evenly spread)
  double min_overlap = 0.3;            // candidate offsets overlap the recordings by this fraction
  int max_passes = 4;                  // squared-loss passes (segments re-assigned between)
  int max_iterations = 100;            // LM iterations per pass
  double outlier_sigmas = 5.0;         // observations off by more are left out of the final passes
  double knot_frames = 2.0;            // the path's knot spacing, in reference frame periods
  double accel_std_mps2 = 100.0;       // motion prior: std of a marker's acceleration (m/s^2) in
                                       // the control points' second differences (0 = none)
  bool nearest_only = false;           // baseline: pair nearest frames, no continuous BA
  bool compute_covariance = true;      // standard deviations of offsets, rates and centres
  double covariance_sigma_px = 0;      // > 0: the covariance scaled by this pixel sigma instead of
                                       // the residuals' (the bound, from noise-free observations)
  bool covariance_rates_held = false;  // with estimate_rates: the covariance of the problem with
                                       // the solved rates held (known rates; the bound of the
                                       // estimator that does not estimate them)
};

// A camera's clock relative to the reference: t_ref = (1 + rate) t + offset.
struct ClockMap {
  double offset_s = 0;
  double rate = 0;
  bool ok = false;
};

struct UnsyncReport {
  double period_s = 0;              // the reference camera's frame period
  std::vector<ClockMap> coarse;     // stage 3
  std::vector<double> coarse_cost;  // its best algebraic error per camera
  int num_nodes = 0;                // the path's control points in the continuous BA
  int num_observations = 0;         // marker observations in it (inliers)
  int num_outliers = 0;
  double sigma_px = 0;  // per coordinate
  // Per camera (empty blocks, -1, where not computed): the centre's
  // covariance in the reference camera's frame (m^2) and the offset's std (s).
  std::vector<Eigen::Matrix3d> centre_cov_ref;
  std::vector<double> offset_std_s;
};

// Stage 3 on labelled full-wand views of an unsynchronized dataset.
bool CoarseOffsets(const Dataset& ds, const WandObservations& views, int reference,
                   const UnsyncOptions& options, std::vector<ClockMap>* clocks,
                   std::vector<double>* costs, std::string* error);

// Stage 4's dataset: frames on the reference camera's grid; the reference's
// own blobs, every other camera's labelled views interpolated linearly in
// corrected time (interpolate) or its nearest frame's blobs within half a
// period (!interpolate: nearest-frame pairing, the baseline).
Dataset PairToReference(const Dataset& ds, const WandObservations& views, int reference,
                        const std::vector<ClockMap>& clocks, bool interpolate);

// The noise-free twin of an unsynchronized simulated dataset: every labelled
// wand blob at its true position (truth/blobs_labelled.csv's u_true, v_true)
// with its camera-frame's t from the dataset; spurious blobs left out. False
// (error names the camera-frame) when a labelled blob has no row in blobs.csv.
bool NoiseFreeTwin(const Dataset& ds, const std::vector<MarkerObservation>& labelled_true,
                   Dataset* twin, std::string* error);

// The whole calibration; result as Calibrate's, every camera's clock in its
// time_* fields. False only on a programming-level or input error.
bool CalibrateUnsynchronized(const Dataset& ds, const CalibrateOptions& options,
                             const UnsyncOptions& unsync, CalibrationResult* result,
                             UnsyncReport* report, std::string* error);

// The Cramér-Rao bound of the unsynchronized problem (`vsncal crb
// --unsynchronized`): sigma^2 (J^T J)^-1 of the continuous-time bundle
// adjustment, offsets (and rates) among its parameters, at the truth. The
// truth is reached by solving the noise-free twin (NoiseFreeTwin) with the
// estimator itself; `gap_m` is then the largest distance of a centre from the
// truth (in the reference camera's frame; the caller refuses a bound whose
// linearisation point is off). Bounds in report->centre_cov_ref,
// report->offset_std_s.
//   Rates are solved either way (the truth has them); without
// unsync.estimate_rates the bound is that of known rates.
bool UnsyncCrb(const Dataset& twin, const std::vector<Rigid3d>& true_cam_from_world,
               const CalibrateOptions& options, UnsyncOptions unsync, double sigma_px,
               UnsyncReport* report, double* gap_m, std::string* error);

}  // namespace vsn
