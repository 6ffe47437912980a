// Continuous refinement of the camera poses while tracking (`vsncal track
// --refine-continuously`, issue 18): a sliding-window bundle adjustment over
// recent tracked markers that follows a slow drift of every camera.
//
// Window. Of the tracked frames one every 1/decimate_hz s is kept (its
// markers seen by >= 2 cameras in the monitor's ok state, at most
// max_points_per_frame of them). Every period_s a job is taken of the frames
// kept since the last job (the windows do not overlap: each frame informs the
// filter once) and solved off the per-frame path: in a worker thread, whose
// result is taken period_s later (joined then: a log replay gives the same
// result at the same trigger as a live run), or at once (threaded = false,
// for tests).
//
// Filter (host/lib/track/drift_filter.h). One window of a small body fixes a
// camera's rotation to about 0.014 deg, no better than what the monitor
// flags, so the windows' information is accumulated: a Kalman filter over
// every camera's pose and rate (constant velocity, the rate's sd and its
// change per minute stated in `drift`). A job's prior is the filter's
// prediction at the window's mean observation time (mean and joint
// covariance of every camera's pose), the window's solve is the update, and
// the result the filter's estimate predicted to the time it is taken.
//
// Solve. The project's bundle adjustment problem (host/lib/optim/bundle.h:
// BuildBundleProblem with every marker an unpaired point and no reference
// camera, so every camera's pose is free), Huber loss at 5 sigma, plus a
// gauge term. Points alone fix neither the world frame nor the scale (7
// degrees of freedom), so the gauge is held by 7 constraints on the camera
// centres against the calibration's (the gauge centres, C0): the centroid of
// the centres (3), their spread sum (C0_i - c0) . (C_i - c) = sum |C0_i -
// c0|^2 (scale, 1) and their mean rotation sum (C0_i - c0) x (C_i - c) = 0
// (3). The data do not see these directions, so at the optimum they hold
// exactly and the data's fit is untouched: the world frame and the scale are
// the calibration's (a wand's), whatever the window's cameras do. A camera
// drift that turns the camera (the usual thermal and clamp creep) leaves its
// centre, and so the gauge, where it was; a camera that moves by d shifts the
// gauge by at most d / (number of cameras). The gauge centres are the
// calibration's, updated when the monitor recovers a bumped camera, never by
// the refinement itself (so its noise cannot random-walk the world frame).
//
// Covariance. sigma^2 times the top-left block of [S G^T; G 0]^-1, S the
// reduced camera system of the window's data (bundle_lm.h, the points
// eliminated) plus sigma^2 times the prior's information, G the gauge
// constraints' Jacobian: the pose covariance of the gauge-constrained
// estimate. Evaluated at the truth, with the prior the filter run on the
// truth's information gives, it is the bound of the data the filter has used
// (tests).
//
// Tangent of a pose (as ComputeReducedCameraSystem): [w (3): R' = Exp(w) R,
// dt (3): t' = t + dt], cam_from_world.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Core>

#include "host/lib/camera/camera.h"
#include "host/lib/track/drift_filter.h"
#include "host/lib/geometry/geometry.h"
#include "host/lib/track/track.h"

namespace vsn {

struct CalibRefineOptions {
  double period_s = 2.0;         // a job (a window) every period_s, its result period_s later
  double decimate_hz = 25;       // frames kept per second
  int max_points_per_frame = 8;  // markers kept per frame
  int min_points = 100;          // a job needs this many points
  int min_camera_obs = 30;       // a camera enters a job with this many observations
  // A camera changed "beyond its noise": the Mahalanobis^2 of the rotation
  // of the filter's estimate (given the other cameras at their poses in use)
  // against the pose in use, above the chi^2(3) upper 1e-3 point
  // (RefineSignificant).
  double significance_chi2 = 16.27;
  // The calibration's uncertainty at the start (the filter's first prior; a
  // job without a prior_cov uses it too): sd per axis.
  double prior_deg = 0.02;  // rotation
  double prior_mm = 0.1;    // the centre
  DriftModel drift;         // the filter's model (drift_filter.h)
  int max_iterations = 25;
  bool threaded = true;
};

// One job: the cameras, their poses at the start (cam_from_world), which
// take part, the gauge centres, the points (world) and their blobs.
struct RefineObservation {
  int point = 0, camera = 0;
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  int64_t trigger = 0;
};
struct RefineJob {
  std::vector<Camera> cameras;
  std::vector<Rigid3d> poses;
  std::vector<char> active;                    // per camera: may take part
  std::vector<Eigen::Vector3d> gauge_centres;  // per camera, world (m)
  std::vector<char> in_gauge;                  // per camera: its centre holds the gauge
  std::vector<Eigen::Vector3d> points;
  std::vector<RefineObservation> obs;
  std::vector<int> versions;      // per camera: the monitor's pose version at the snapshot
  int64_t trigger = 0, t_us = 0;  // when taken
  double sigma_px = 0.2;
  // The prior on the poses (6M x 6M, the tangent of drift_filter.h) centred
  // at `poses`; empty: independent, prior_deg and prior_mm per axis.
  Eigen::MatrixXd prior_cov;
  double t_s = 0;  // the window's mean observation time (board time, s)
};

struct RefineResult {
  bool ok = false;
  std::string why;                               // when !ok
  std::vector<char> active;                      // per camera: solved
  std::vector<Rigid3d> poses;                    // per camera (the job's when not active)
  std::vector<Eigen::Matrix<double, 6, 6>> cov;  // per camera, the tangent above (rad, m)
  Eigen::MatrixXd joint_cov;                     // 6M x 6M, the solved cameras' rows
  std::vector<double> mean_trigger;              // per camera: its observations' mean trigger
  // The filter's estimate after this window, predicted to filtered_t_us (when
  // the result was taken): per camera its pose and covariance given the
  // other cameras at their poses in use (CalibRefiner: the conditional
  // Gaussian; what the monitor's leave-one-out residuals test).
  std::vector<Rigid3d> filtered_poses;
  std::vector<Eigen::Matrix<double, 6, 6>> filtered_cov;
  int64_t filtered_t_us = 0;
  std::vector<int> versions;  // the job's
  int points = 0, observations = 0, iterations = 0;
  double rms_px = 0, seconds = 0;
  int64_t trigger = 0, t_us = 0;         // the job's
  std::shared_ptr<const RefineJob> job;  // what was solved (CalibRefiner's results)
};

// The window's bundle adjustment (see above), from the job's poses.
bool SolveRefineJob(const RefineJob& job, const CalibRefineOptions& options, RefineResult* out);
// The gauge-constrained covariance at the job's poses and points as given (no
// solve): the bound when they are the truth. cov per camera (zero when not
// active); joint (optional): 6M x 6M.
bool RefineJobCovariance(const RefineJob& job, const CalibRefineOptions& options,
                         std::vector<char>* active, std::vector<Eigen::Matrix<double, 6, 6>>* cov,
                         std::string* error, Eigen::MatrixXd* joint = nullptr);

// Whether the filter's estimate of a camera differs from the pose in use
// beyond its noise: the rotation's Mahalanobis^2 under cov's rotation block
// above chi2 (m2: that value). The rotation only: given the other cameras the
// gauge pins the camera's centre, so its conditional variance is tiny and
// says nothing about a drift (which turns the camera).
bool RefineSignificant(const Rigid3d& in_use, const Rigid3d& estimate,
                       const Eigen::Matrix<double, 6, 6>& cov, double chi2, double* m2 = nullptr);

class CalibRefiner {
 public:
  CalibRefiner(const std::vector<Camera>& cameras, const std::vector<Eigen::Vector3d>& centres,
               const std::vector<char>& in_gauge, const CalibRefineOptions& options);
  ~CalibRefiner();  // waits for a job in flight
  CalibRefiner(const CalibRefiner&) = delete;
  CalibRefiner& operator=(const CalibRefiner&) = delete;

  // One tracked frame; camera_ok[c]: c's blobs may be used.
  void Add(const TrackFrame& frame, const std::vector<char>& camera_ok, int64_t t_us);
  // Starts a job when one is due (from these poses, versions: see RefineJob)
  // and returns true with a result when one is due.
  bool Step(int64_t trigger, int64_t t_us, const std::vector<Rigid3d>& poses,
            const std::vector<int>& versions, double sigma_px, RefineResult* out);
  // The monitor recovered camera c: its centre now holds the gauge there.
  void SetGaugeCentre(int c, const Eigen::Vector3d& centre) { centres_[c] = centre; }
  // The monitor re-estimated camera c (pose, covariance in the tangent of
  // drift_filter.h): the filter restarts that camera there (also after a job
  // in flight is taken).
  void ResetCamera(int c, const Rigid3d& pose, const Eigen::Matrix<double, 6, 6>& cov);
  const CalibRefineOptions& options() const { return opt_; }
  int jobs() const { return jobs_; }
  const DriftFilter& filter() const { return filter_; }  // at the last window's time

 private:
  struct Point {
    Eigen::Vector3d X;
    std::vector<int> cameras;
    std::vector<Eigen::Vector2d> uv;
  };
  struct Frame {
    int64_t trigger, t_us;
    std::vector<Point> points;
  };
  void Join();
  // The filter's update with a job's result; the estimates given the poses in use.
  void Finish(int64_t t_us, const std::vector<Rigid3d>& in_use, const std::vector<int>& versions,
              RefineResult* r);
  struct Reset {
    int camera;
    Rigid3d pose;
    Eigen::Matrix<double, 6, 6> cov;
  };

  std::vector<Camera> cameras_;
  std::vector<Eigen::Vector3d> centres_;
  std::vector<char> in_gauge_;
  CalibRefineOptions opt_;
  std::deque<Frame> window_;
  int64_t last_kept_us_ = INT64_MIN / 2;
  int64_t last_start_us_ = INT64_MIN / 2;
  bool in_flight_ = false;
  std::thread worker_;
  std::shared_ptr<RefineJob> job_;
  std::unique_ptr<RefineResult> result_;
  int jobs_ = 0;
  DriftFilter filter_;
  std::vector<Reset> resets_;  // made while a job was in flight
};

}  // namespace vsn
