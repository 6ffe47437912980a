// Calibration monitoring while tracking (`vsncal track`, issue 18): per
// camera, the residuals of the markers the OTHER cameras triangulate, a
// sequential test that flags a camera whose pose changed, and the recovery of
// that camera from the markers the others fix.
//
// Residuals (leave-one-out). For every output marker and every camera c:
// when c took part, the point is triangulated again without c
// (Tracker::Triangulate, the one triangulation) if >= 2 others remain (at
// most 24 such triangulations per frame over all cameras, the markers taken
// in an order rotating with the trigger: the monitor's cost bound); when
// c did not take part (its blob was gated out, or c is excluded), the
// marker's point is used as is and c's blob is searched around the point's
// projection (nearest within search_gate_px, mutual nearest, and the second
// nearest at least 1.5x as far). The residual r = projection - blob (px) has,
// under "nothing moved", the covariance sigma^2 S with S = I + J Sigma J^T
// (J: the projection's Jacobian with respect to the point, Sigma: the
// leave-one-out point's covariance per px^2, sigma: the calibration's
// per-coordinate sigma_px), so w = L^-1 r / sigma (S = L L^T) is N(0, I).
//
// Outliers. An association is an attempt: a leave-one-out residual, or a
// marker projecting into c's image searched for a blob (found or not); at
// most kMaxSamples attempts per camera and frame enter the tests. A found
// blob with |w| > 4 (the gate; P = e^-8 under H0) is an outlier: it enters
// neither Gaussian test (those see w truncated at the gate) but the outlier
// test. A spurious blob (a reflection, a marker not triangulated) is
// associated only when it falls within search_gate_px R of a projection (the
// tracker's own gates are smaller): with spurious blobs spread over the image
// at lambda per px^2 that happens with probability <= lambda pi R^2 per
// attempt, whatever the markers do. lambda is measured per camera: the blobs
// farther than R from every marker's projection, over the image area outside
// those discs, counts forgotten with a 60 s time constant, taken at the
// Poisson upper bound (K + 3 sqrt(K) + 3) / area. So under H0 an attempt is
// an outlier with probability <= p0 = e^-8 + lambda pi R^2 (about 0.01 at 1
// spurious blob per camera-frame in a 640x480 image, R = 30 px).
//
// Sequential tests (three CUSUMs per camera, Page's test on log-likelihood
// ratios). Offset: per frame with n inliers, y = |sum w|^2 / n is chi^2(2)
// under H0, i.e. y/2 ~ Exp(1); the CUSUM S = max(0, S + l(y)) with the exact
// log-likelihood ratio l = -ln(theta) + (y/2)(1 - 1/theta) of Exp(theta)
// against Exp(1) (theta = design_theta: a frame mean offset whose y is
// theta times its in-control mean). Scale: the same on every inlier's
// |w|^2 / 2 (a rotation about the optical axis raises the RMS without a mean
// offset). Outliers: per attempt the log-likelihood ratio of Bernoulli(p1)
// against Bernoulli(p0), ln(p1/p0) for an outlier and ln((1-p1)/(1-p0))
// otherwise (p1 = design_outlier_rate: most associations of a camera moved
// by more than the gate are outliers). Threshold: for a CUSUM of increments
// with E[e^l | past] <= 1 under H0 Wald's inequality gives P(one cycle
// crosses h | H0) <= e^-h, so the mean run length to a false alarm is ARL0
// >= e^h (Lorden 1971; Siegmund's corrected approximation ARL0 ~ e^(h +
// 1.166 ...) is larger still, so this h is conservative). h = ln(3 ARL0) for
// the offset test (ARL0 in frames, a third of the budget) and ln(3 k ARL0)
// for the scale and outlier tests (k <= kMaxSamples steps per frame), with
// ARL0 = 3600 fps / false_alarms_per_hour. The bound holds for the inliers
// truncated at the gate (scale: E[e^l] = (1 - e^(-c/theta)) / (1 - e^-c) =
// 0.86 for |w|^2/2 truncated at c = 8; a spurious blob inside the gate,
// probability ~ lambda pi (4 sigma)^2 |S|^1/2 ~ 1e-5 per attempt, adds at most
// that times e^4.6) and for the outlier test as long as the outlier rate is
// <= p0. At the defaults (1e-3 per camera and hour at 100 Hz) h = 20.8, 22.9
// and 22.9.
//
// States. ok -> suspect when a CUSUM crosses h (of the cameras crossing in
// one frame the one furthest above its h: a moved camera biases the points it
// is in, and so the others' residuals; theirs restart). A suspect camera is
// excluded from matching and triangulation at once (Tracker::
// SetCameraEnabled) until it is ok again. suspect: after confirm_s (and
// >= 10 blobs found) the window since the alarm is tested at p = 1e-6 (on its N
// inliers, mean offset: |sum w|^2 / N > 2 ln 1e6; RMS: (sum |w|^2 - 2N) /
// sqrt(4N) > 4.75; on its A attempts with O outliers: the Chernoff bound
// of P(Binomial(A, p0) >= O) below 1e-6): any significant -> bumped, else
// back to ok (a transient). bumped: its blobs are paired with the
// projections of the markers the others fix, shifted by the alarm window's
// mean offset (of every blob found, outliers too); after collect_s with
// >= min_resection_points pairs the camera is re-estimated (ResectCamera,
// then RefineCameraPose with its 6x6 covariance, host/lib/estimators/resection.h) and
// set in the tracker (still excluded) -> recovering. recovering: pairs are
// still gathered; after verify_s the residuals with the new pose get the same
// tests: none significant -> the pose refitted on all the pairs (at most the
// latest 1000) -> ok (the camera is used again, and the calibration's new
// generation is reported through on_change), else -> bumped again from the
// new pose, the pairs kept. Back in ok the camera's pairs (now leave-one-out)
// are still gathered for settle_s and the pose refitted once more on all of
// them (the markers have covered more of the image): a second generation;
// a CUSUM alarm while settling refits the pose at once instead of flagging.
// The pairs are a uniform sample (reservoir) of at most 1000 since the bump.
// On any alarm the other ok cameras' CUSUMs restart (their recent residuals
// were biased by the moved camera). Several cameras go through this independently as long as the
// others still triangulate the markers (>= 2 cameras).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "host/lib/track/calib_refine.h"
#include "host/lib/calib/calibrate.h"
#include "host/lib/geometry/geometry.h"
#include "host/lib/track/track.h"

namespace vsn {

enum class CalibState { kOk = 0, kSuspect = 1, kBumped = 2, kRecovering = 3, kUnused = 4 };
const char* CalibStateName(CalibState s);  // "ok", "suspect", "bumped", "recovering", "unused"

struct CalibMonitorOptions {
  double sigma_px = 0;  // per-coordinate pixel sigma; 0: the calibration's sigma_px, and when
                        // that is 0 too, learnt from the first learn_s (pooled over cameras)
  double fps = 100;     // trigger rate the false-alarm rate is stated at
  double false_alarms_per_hour = 1e-3;  // designed, per camera (ARL0 = 3600 fps / this)
  double design_theta = 4.0;            // the Gaussian CUSUMs' alternative (see above)
  double design_outlier_rate = 0.5;     // the outlier CUSUM's alternative p1 (see above)
  double window_s = 1.0;                // sliding window of the reported RMS and offset
  double confirm_s = 0.5;               // suspect: samples gathered before the decision
  double collect_s = 1.0;               // bumped: pairs gathered before the re-estimation
  double verify_s = 1.0;                // recovering: residuals checked before ok
  double settle_s = 3.0;                // ok after a recovery: refitted once more after this
  double learn_s = 2.0;                 // sigma learnt over this when unknown
  double search_gate_px = 30;           // a camera's blob is searched this far from a projection
  int min_resection_points = 40;        // pairs needed to re-estimate a camera
  // --refine-continuously: the sliding-window bundle adjustment of every
  // camera (host/lib/track/calib_refine.h) over the ok cameras' markers; a camera
  // in ok (not settling after a recovery, its pose not changed meanwhile)
  // whose window estimate differs beyond its noise takes it (a new
  // generation; its CUSUMs restart).
  bool refine_continuously = false;
  CalibRefineOptions refine;
};

struct CameraCalibStatus {
  CalibState state = CalibState::kUnused;
  double rms_px = -1;     // window RMS of the 2-D residuals (px), -1 = no samples
  double offset_px = -1;  // length of the window's mean residual (px)
  Eigen::Vector2d offset = Eigen::Vector2d::Zero();
  int samples = 0;  // in the window
  double cusum_offset = 0, cusum_scale = 0, cusum_outlier = 0;
  double outlier_p0 = 0;  // the outlier test's bound of the H0 rate now (see above)
  double correction_deg = 0, correction_mm = 0;  // the last correction's size
  int64_t state_since_us = 0, state_since_trigger = 0;
  int recoveries = 0;
  // The last re-estimation (for reports and tests): the pose, its 6x6
  // covariance (rotation rad in the camera frame, then translation m:
  // R' = exp(w) R, t' = exp(w) t + v), the points and pixels it used.
  Rigid3d recovered_pose;
  Eigen::Matrix<double, 6, 6> recovered_cov = Eigen::Matrix<double, 6, 6>::Zero();
  std::vector<Eigen::Vector3d> recovered_points;
  std::vector<Eigen::Vector2d> recovered_uv;
};

// A state change, for the summary's history.
struct CalibEvent {
  int64_t trigger = 0, t_us = 0;
  int camera = 0;
  CalibState from = CalibState::kOk, to = CalibState::kOk;
  double correction_deg = 0, correction_mm = 0;  // with -> recovering, and refined
  double sd_deg = 0;  // refined: the estimate's rotation sd (sqrt of the trace, given the others)
  bool refined =
      false;  // a continuous refinement's correction (from = to = ok), not a state change
};

class CalibMonitor {
 public:
  // The tracker's cameras are switched off and re-posed by the monitor (it
  // must outlive the monitor); calib is the calibration the tracker was made
  // from (the base of the new generations).
  CalibMonitor(Tracker* tracker, const CalibrationResult& calib,
               const CalibMonitorOptions& options = CalibMonitorOptions());

  // One tracked frame: the tracker's output and the frame's blobs (present,
  // uv as given to Tracker::Process), t_us its board time (0: from the
  // trigger and fps).
  void Process(const TrackFrame& frame, const std::vector<uint8_t>& present,
               const std::vector<std::vector<Eigen::Vector2d>>& uv, int64_t t_us);

  // About once a second of board time (tick = true) and at every state change.
  std::function<void(const std::vector<CameraCalibStatus>&, int64_t trigger, int64_t t_us,
                     bool tick)>
      on_status;
  // A camera came back with a new pose: the whole calibration now, the
  // cameras changed since the last change.
  std::function<void(const CalibrationResult&, const std::vector<int>& changed, int64_t trigger,
                     int64_t t_us)>
      on_change;

  const std::vector<CameraCalibStatus>& status() const { return cams_status_; }
  const std::vector<CalibEvent>& history() const { return history_; }
  const CalibrationResult& calibration() const { return calib_; }
  double sigma_px() const { return sigma_; }
  double threshold_offset() const { return h_offset_; }
  double threshold_scale() const { return h_scale_; }
  double threshold_outlier() const { return h_outlier_; }
  int generation() const { return generation_; }
  const CalibMonitorOptions& options() const { return opt_; }
  const CalibRefiner* refiner() const { return refiner_.get(); }
  int refinements() const { return refinements_; }  // cameras corrected by the refinement
  // The refinement's results as they were applied (for tests and reports).
  std::function<void(const RefineResult&)> on_refine;

  static constexpr int kMaxSamples = 8;  // attempts per camera and frame in the tests

 private:
  // One attempt: whether a blob was found, its r (px) and w (whitened,
  // clipped to the gate), and whether it is beyond the gate.
  struct Sample {
    Eigen::Vector2d r = Eigen::Vector2d::Zero();
    Eigen::Vector2d w = Eigen::Vector2d::Zero();
    bool found = false, outlier = false;
  };
  struct Pair {
    Eigen::Vector3d X;
    Eigen::Vector2d uv;
    Eigen::Matrix3d cov_per_px2;
  };
  struct WindowFrame {
    int64_t trigger;
    int n;
    Eigen::Vector2d sum_r;
    double sum_r2;
  };
  struct Cam {
    std::vector<WindowFrame> window;  // oldest first
    // Accumulated since the state began (suspect, recovering): n inliers
    // (sum_w, sum_w2), n_found blobs (sum_r), attempts and the outliers.
    int64_t n = 0, n_found = 0, attempts = 0, outliers = 0;
    Eigen::Vector2d sum_w = Eigen::Vector2d::Zero(), sum_r = Eigen::Vector2d::Zero();
    double sum_w2 = 0;
    // Stray blobs (farther than search_gate_px from every projection): the
    // forgotten count and the image area (px^2) it was counted over.
    double stray = 0, stray_area = 0;
    Eigen::Vector2d shift = Eigen::Vector2d::Zero();  // expected residual (bumped: the alarm's)
    std::vector<Pair> pairs;                          // bumped, recovering: for the re-estimation
    Rigid3d base;              // the pose before the bump (the correction is against it)
    int64_t seen = 0;          // pairs offered since the bump (the reservoir's count)
    uint64_t lcg = 1;          // the reservoir's generator (deterministic)
    int64_t settle_until = 0;  // ok after a recovery: pairs gathered until this trigger
  };

  void Residuals(int c, const TrackFrame& frame, const std::vector<uint8_t>& present,
                 const std::vector<std::vector<Eigen::Vector2d>>& uv, int max_loo,
                 std::vector<Sample>* out, std::vector<Pair>* pairs);
  bool Whiten(int c, const Eigen::Vector3d& X, const Eigen::Matrix3d& cov,
              const Eigen::Vector2d& uv, Sample* s) const;
  int NearestBlob(int c, const Eigen::Vector2d& pred, const std::vector<Eigen::Vector2d>& blobs,
                  const std::vector<Eigen::Vector2d>& others) const;
  bool Significant(const Cam& k) const;
  double OutlierP0(const Cam& k) const;  // the bound of the outlier rate under H0
  void CountStray(int c, const std::vector<Eigen::Vector2d>& proj,
                  const std::vector<Eigen::Vector2d>& blobs);
  static void Accumulate(Cam* k, const std::vector<Sample>& samples);
  void SetState(int c, CalibState s, int64_t trigger, int64_t t_us);
  // Re-estimates camera c from its pairs (refit: from its current pose,
  // without RANSAC) and sets it in the tracker; false when that failed.
  bool Recover(int c, bool refit);
  void CommitPose(int c, int64_t trigger, int64_t t_us);
  void AddPairs(Cam* k, const std::vector<Pair>& pairs);
  void Learn(const std::vector<double>& q);
  void ApplyRefinement(const RefineResult& r, int64_t trigger, int64_t t_us);

  Tracker* tracker_;
  CalibrationResult calib_;
  CalibMonitorOptions opt_;
  double sigma_ = 0;
  double h_offset_ = 0, h_scale_ = 0, h_outlier_ = 0;
  std::vector<double> learn_q_;  // r^T S^-1 r (sigma = 1) while learning sigma
  int64_t learn_frames_ = 0;
  std::vector<CameraCalibStatus> cams_status_;
  std::vector<Cam> cams_;
  std::vector<CalibEvent> history_;
  std::vector<int> changed_;  // cameras re-posed since the last on_change
  int generation_ = 0;
  std::unique_ptr<CalibRefiner> refiner_;  // --refine-continuously
  std::vector<int> pose_version_;          // per camera: bumped whenever its pose is replaced
  int refinements_ = 0;
  int64_t last_tick_us_ = -1;
  int64_t frames_ = 0;
};

}  // namespace vsn
