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
//   5. continuous-time bundle adjustment (SolveContinuousBundle): the wand's
//      5 parameters at every reference frame as in bundle.h (in the reference
//      camera's frame, its pose the identity), each camera's observation of
//      its frame j compared with the projection of the wand interpolated by
//      a uniform Catmull-Rom spline over the four nodes around its corrected
//      time; offsets (and rates) as parameters; a weak motion prior on the
//      nodes' second differences (accel_std_mps2; without it the nodes'
//      alternating pattern fits the noise and biases the offsets towards half
//      a frame); Huber pass, outliers
//      (> 5 sigma), squared-loss passes until the spline segments stay;
//      standard deviations from the covariance (ceres::Covariance, scaled by
//      sigma^2 = SSR / (n - p)).
#pragma once

#include <string>
#include <vector>

#include "host/lib/calibrate.h"
#include "host/lib/dataset.h"
#include "host/lib/observations.h"

namespace vsn {

struct UnsyncOptions {
  bool estimate_rates = false;     // rates as BA parameters (else held at 0; see README:
                                   // on short recordings they do not converge yet)
  int min_common_frames = 30;      // coarse search: interpolated views a candidate needs
  int coarse_max_frames = 200;     // reference frames used per candidate (evenly spread)
  double min_overlap = 0.3;        // candidate offsets overlap the recordings by this fraction
  int max_passes = 4;              // squared-loss passes (segments re-assigned between)
  int max_iterations = 100;        // LM iterations per pass
  double outlier_sigmas = 5.0;     // observations off by more are left out of the final passes
  double accel_std_mps2 = 20.0;    // motion prior: std of a marker's acceleration (m/s^2) in
                                   // the nodes' second differences (0 = none)
  bool nearest_only = false;       // baseline: pair nearest frames, no continuous BA
  bool compute_covariance = true;  // standard deviations of offsets, rates and centres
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
  int num_nodes = 0;                // wand states in the continuous BA
  int num_observations = 0;         // marker observations in it (inliers)
  int num_outliers = 0;
  double sigma_px = 0;  // per coordinate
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

// The whole calibration; result as Calibrate's, every camera's clock in its
// time_* fields. False only on a programming-level or input error.
bool CalibrateUnsynchronized(const Dataset& ds, const CalibrateOptions& options,
                             const UnsyncOptions& unsync, CalibrationResult* result,
                             UnsyncReport* report, std::string* error);

}  // namespace vsn
