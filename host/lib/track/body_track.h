// Rigid bodies among the tracked 3-D markers (`vsncal track --bodies`).
//
// Per frame (the marker tracker's output, host/lib/track/track.h):
//   1. Prediction. A body seen recently predicts its pose (constant linear
//      and angular velocity) and so its markers; (body marker, point) pairs
//      closer than predict_gate_m are assigned globally nearest first (a point
//      to one body marker). A body with >= 3 assigned markers gets its 3-D fit
//      (Umeyama); markers farther than fit_gate_m from it are dropped.
//   2. Search. A body not found so (new, lost, or its prediction failed) is
//      searched among the points left: every pair of points whose distance
//      matches a pair of the body's markers within match_tolerance_m, every
//      third point that closes a matching triangle, the pose of that triangle,
//      all the body's markers near that pose; the hypothesis with the most
//      markers (then the smallest RMS) wins. Missing markers and extra points
//      are tolerated; 3 markers suffice.
//   3. Refinement. The pose from the 2-D blobs of every camera that saw a
//      matched marker: Gauss-Newton on the reprojection errors of the body's
//      markers (the ML pose with known calibration and body), started from
//      the 3-D fit. Its covariance is sigma^2 (J^T J)^-1 (6x6: rotation as a
//      small world-frame angle vector, then position), sigma the
//      calibration's pixel sigma (or, without one, the pooled residuals').
// A marker track (its id) that a body used stays that body's while the body
// is not lost: other bodies do not take it (bodies crossing, occlusions).
// Flags: COASTING (not found: the predicted pose, up to max_coast_frames),
// LOST (not found for longer, or never), AMBIGUOUS (another assignment fitted
// almost as well, a matched point was as close to another body's marker, or
// the body was found by search from 3 markers only: not verifiable).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "host/lib/geometry/geometry.h"
#include "host/lib/track/rigid_body.h"
#include "host/lib/track/track.h"

namespace vsn {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

struct BodyTrackerOptions {
  double match_tolerance_m = 0.004;  // inter-marker distances match within this (search)
  double predict_gate_m = 0.025;     // a predicted marker takes a point this close (m)
  double fit_gate_m = 0.006;         // a matched marker lies this close to the fitted pose (m)
  double reprojection_gate_px = 4;   // a blob farther than this from the refined pose is dropped
  int max_coast_frames = 10;         // frames a body not found is predicted before it is lost
  int refine_iterations = 6;         // Gauss-Newton iterations of the 2-D refinement (at most)
  double sigma_px = 0;               // pixel sigma of the covariance; 0 = from the residuals
};

// Flag bits, the same values as vsn.rigid_body_pose_t's FLAG_*.
constexpr int kBodyLost = 1;
constexpr int kBodyCoasting = 2;
constexpr int kBodyAmbiguous = 4;

// One blob of one body marker (for the refinement and its bound).
struct BodyObservation {
  int marker = 0;  // index into the body's markers
  int camera = 0;
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
};

struct BodyPose {
  int body = 0;  // index in the body list
  int flags = kBodyLost;
  bool measured = false;       // found in this frame (>= 3 markers)
  Rigid3d world_from_body;     // refined (measured), predicted (coasting) or last (lost)
  Rigid3d world_from_body_3d;  // the 3-D fit alone (Umeyama on the matched markers)
  Matrix6d covariance = Matrix6d::Zero();  // [rotation (rad), position (m)]
  double std_pos_mm = 0;                   // sqrt(trace) of the position block, mm
  double std_rot_deg = 0;                  // sqrt(trace) of the rotation block, degrees
  double rms_px = 0;                       // RMS reprojection residual of the refinement
  std::vector<int> markers;                // body markers matched, increasing
  std::vector<int> points;                 // ... the TrackFrame marker index of each
  std::vector<int> cameras;                // cameras with a blob used, increasing
};

struct BodyFrame {
  int64_t trigger = 0;
  std::vector<BodyPose> bodies;  // one per body, in list order
  std::vector<uint8_t> in_body;  // per TrackFrame marker: 1 when a body took it
};

struct BodyTrackerStats {
  int64_t frames = 0;
  int64_t measured = 0;  // (frame, body) with a measured pose
  int64_t coasting = 0;
  int64_t lost = 0;
  int64_t searches = 0;  // bodies searched by distance matching
  int64_t ambiguous = 0;
};

class BodyTracker {
 public:
  // tracker supplies the cameras (projection, Jacobians); it must outlive this.
  BodyTracker(const Tracker* tracker, std::vector<RigidBody> bodies,
              const BodyTrackerOptions& options = BodyTrackerOptions());

  void Process(const TrackFrame& markers, BodyFrame* out);

  // The refinement (building block, also for the bound): Gauss-Newton from
  // *world_from_body on the observations; drops blobs above the gate when
  // drop_outliers. *JtJ is J^T J at the solution (px^-2 units: times sigma^2
  // inverse it is the covariance), *sum_r2 the squared residuals, *used the
  // observations kept. False when < 3 markers' blobs or it diverges.
  bool Refine(const RigidBody& body, const std::vector<BodyObservation>& obs, bool drop_outliers,
              Rigid3d* world_from_body, Matrix6d* JtJ, double* sum_r2,
              std::vector<int>* used) const;
  // J^T J of the observations at a pose (the Fisher information / sigma^-2).
  bool Information(const RigidBody& body, const std::vector<BodyObservation>& obs,
                   const Rigid3d& world_from_body, Matrix6d* JtJ) const;

  const std::vector<RigidBody>& bodies() const { return bodies_; }
  const BodyTrackerStats& stats() const { return stats_; }
  double sigma_px() const;  // the sigma used for the covariances

 private:
  struct State {
    bool seen = false;                                   // ever measured
    int misses = 0;                                      // frames since the last measurement
    Rigid3d pose;                                        // last measured
    Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // m per trigger
    Eigen::Vector3d omega = Eigen::Vector3d::Zero();     // rad per trigger (world frame)
    int64_t last_trigger = 0;
    Matrix6d covariance = Matrix6d::Zero();
  };
  struct Hypothesis {
    std::vector<int> markers, points;
    Rigid3d pose;
    double rms = 0;
  };

  Rigid3d Predict(const State& s, int64_t trigger) const;
  bool FitAndGate(const RigidBody& body, const std::vector<Eigen::Vector3d>& points,
                  Hypothesis* h) const;
  bool Search(int b, const std::vector<Eigen::Vector3d>& points, const std::vector<uint8_t>& free,
              Hypothesis* best, bool* ambiguous) const;
  // The point's marker track belongs to another body that is not lost.
  bool OwnedByOther(int b, int track_id) const;
  void Measure(int b, const Hypothesis& h, const TrackFrame& markers, BodyPose* pose);

  const Tracker* tracker_;
  std::vector<RigidBody> bodies_;
  std::vector<Eigen::MatrixXd> distances_;  // per body: marker distance table
  BodyTrackerOptions opt_;
  std::vector<State> states_;
  BodyTrackerStats stats_;
  std::vector<std::pair<int, int>> owner_;  // (marker track id, body) of the last measurements
  double pooled_r2_ = 0, pooled_dof_ = 0;   // residuals of every refinement (sigma estimate)
};

}  // namespace vsn
