// The drift filter of the continuous refinement (calib_refine.h): a Kalman
// filter over every camera's pose and its rate of change (a constant-velocity
// model: thermal drift and clamp creep turn a camera slowly and smoothly, so a
// window's pose is best predicted from the previous estimate moved on by the
// estimated rate, not held where it was).
//
// State. Per camera c its pose x_c (cam_from_world) and velocity v_c (6, in
// the tangent [w, dt]: R' = Exp(w) R, t' = t + dt, per second), and the joint
// covariance P of [dx (6M); v (6M)] (all cameras: a window couples them
// through the points and the gauge). The model, stated per axis:
//   - the rate: sd rate_deg_per_min (rotation) and rate_mm_per_min (centre)
//     at the start, and the rate changes by that sd per minute (a random walk
//     of the velocity);
//   - the pose also random-walks by walk_fraction of that rate per sqrt(s)
//     (what a smooth drift does not explain);
//   - the start (and a recovered camera): the pose's covariance as given.
// Predict(t) moves the poses on by v (t - t_now) and grows P by F P F^T + Q.
// Update() takes a window's estimate of some cameras' poses (a) with their
// joint covariance: the window's solve used the predicted marginal P_aa as
// its prior, so its posterior is the filter's posterior on a; every other
// entry u of the state (the other cameras' poses, all velocities) follows by
// the Gaussian conditional: u+ = u + K (a+ - a), K = P_ua P_aa^-1, P_uu+ =
// P_uu - K P_au + K P_aa+ K^T, P_ua+ = K P_aa+.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "host/lib/geometry/geometry.h"

namespace vsn {

// A pose's change in that tangent: PoseTangent / PoseStep (geometry.h).

struct DriftModel {
  double rate_deg_per_min = 0.1;  // rotation rate, sd per axis; its change per minute
  double rate_mm_per_min = 0.01;  // the centre's rate, sd per axis; its change per minute
  double walk_fraction = 0.1;     // the pose's own random walk: this x the rate per sqrt(s)
};

class DriftFilter {
 public:
  // Starts at t_s with these poses, velocity 0, pose covariance pose_cov (6M
  // x 6M, the tangent above).
  void Init(const std::vector<Rigid3d>& poses, const Eigen::MatrixXd& pose_cov, double t_s,
            const DriftModel& model);
  bool initialized() const { return !poses_.empty(); }
  int num_cameras() const { return static_cast<int>(poses_.size()); }
  double time_s() const { return t_s_; }

  // Advances the state to t_s (>= time_s()).
  void Predict(double t_s);
  // A copy advanced to t_s (the estimate "now" without changing the filter).
  DriftFilter PredictedAt(double t_s) const;

  const std::vector<Rigid3d>& poses() const { return poses_; }
  Eigen::MatrixXd PoseCovariance() const { return P_.topLeftCorner(6 * n(), 6 * n()); }
  Eigen::Matrix<double, 6, 6> CameraCovariance(int c) const { return P_.block<6, 6>(6 * c, 6 * c); }
  Eigen::Matrix<double, 6, 1> Velocity(int c) const { return v_.segment<6>(6 * c); }

  // A window's posterior of the cameras in `active` (the others' entries
  // unused): their poses and the joint covariance (6M x 6M, the active
  // cameras' rows and columns). False (nothing changed) when P_aa is singular.
  bool Update(const std::vector<char>& active, const std::vector<Rigid3d>& posterior,
              const Eigen::MatrixXd& posterior_cov);
  // Camera c re-estimated elsewhere (the monitor's recovery): its pose and
  // covariance, velocity 0 with the model's prior, no correlation left.
  void Reset(int c, const Rigid3d& pose, const Eigen::Matrix<double, 6, 6>& cov);

  // The model's covariances in the tangent above at a pose: a rotation of
  // sd_rot (rad) and a centre of sd_pos (m) per axis.
  static Eigen::Matrix<double, 6, 6> TangentCovariance(const Rigid3d& pose, double sd_rot,
                                                       double sd_pos);

 private:
  int n() const { return static_cast<int>(poses_.size()); }
  Eigen::Matrix<double, 6, 6> RateCovariance(int c) const;  // (rad/s, m/s)^2

  std::vector<Rigid3d> poses_;
  Eigen::VectorXd v_;  // 6M
  Eigen::MatrixXd P_;  // 12M x 12M: [dx; v]
  double t_s_ = 0;
  DriftModel model_;
};

}  // namespace vsn
