// Live 3-D tracking of markers from a calibrated network (`vsncal track`).
//
// Per synchronized frame (all cameras' blobs of one trigger):
//   1. Bearings. Every blob becomes a unit ray in the world frame (the camera
//      model's inverse, Camera::CamFromImg, then R^T).
//   2. Prediction. Every live track predicts its position (constant velocity)
//      and is projected into each camera present; blobs within a gate around
//      the projections are assigned (globally nearest first, a blob to at most
//      one track, a track to at most one blob per camera).
//   3. Discovery. The blobs left over are matched across camera pairs by
//      their epipolar geometry on bearings (distance between the two rays,
//      as an angle, against a pixel gate), each pair's point is projected into
//      the other cameras to collect supporting blobs, and the hypotheses are
//      accepted greedily, most cameras first, a blob used once.
//   4. Triangulation. Each marker from all its cameras: linear N-view
//      triangulation on bearings (the point nearest to all rays in the least
//      squares sense), refined by Gauss-Newton on the reprojection error
//      (PointReprojection<Model> evaluated with Ceres jets). A camera whose
//      residual is above the gate is dropped and the point solved again;
//      fewer than min_cameras left: no point.
//   5. Identities. Step-2 points keep their track; a discovered point joins
//      the nearest lost track within a 3-D gate, else starts a tentative
//      track. A tentative track is confirmed (and gets its public id) after
//      confirm_frames consecutive frames with a point and dies at its first
//      miss, so a chance match of spurious blobs (a ghost) never gets out; a
//      confirmed track coasts up to max_coast_frames without a point.
// Only confirmed tracks with a point in this frame are output. Cameras
// missing from a frame are simply not used (a camera dropping out degrades
// the accuracy of the markers it saw, nothing else).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "host/lib/camera/camera.h"
#include "host/lib/geometry/geometry.h"

namespace vsn {

struct TrackerOptions {
  double epipolar_gate_px = 3.0;  // two rays match when they pass this close (angle x focal, px)
  double reprojection_gate_px = 3.0;  // a blob supports / stays in a point within this (px)
  double predict_gate_px = 10.0;  // gate around a track's predicted projection (px), x (1 + misses)
  double relink_gate_m =
      0.05;                // a discovered point joins a lost track this close (m), x (1 + misses)
  int min_cameras = 2;     // cameras needed for a 3-D point
  int confirm_frames = 3;  // consecutive frames with a point that confirm a track
  int max_coast_frames = 10;  // a confirmed track without a point is dropped after these
  int refine_iterations = 3;  // Gauss-Newton iterations on the reprojection error
  int max_hypotheses = 4000;  // cap on pair hypotheses per frame (bounds the worst case)
  // Free-running cameras (Process with per-camera times): rays moved to the
  // frame's time by each track's velocity (false: the naive nearest-frame
  // grouping, for comparisons), and the fastest marker expected (metres per
  // trigger) that widens the gates of a point not yet tracked.
  bool time_shift = true;
  double max_speed_per_trigger = 0.03;
};

// One output marker of a frame.
struct TrackedMarker {
  int id = -1;                                         // track identity (0, 1, ... by confirmation)
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // world frame, metres
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // metres per trigger
  double rms_px = 0;                                   // RMS of the 2-D reprojection distances (px)
  std::vector<int> cameras;                            // cameras used, increasing
  std::vector<Eigen::Vector2d> uv;                     // the blob used in each of them (px)
  // (J^T J)^-1 of the refinement (m^2 per px^2): times the pixel variance it is
  // the position covariance propagated from the pixel noise.
  Eigen::Matrix3d cov_per_px2 = Eigen::Matrix3d::Zero();
  int age = 0;  // frames since the track was started
};

struct TrackFrame {
  int64_t trigger = 0;
  int cameras_present = 0;
  std::vector<TrackedMarker> markers;  // confirmed tracks seen in this frame, by id
  int points = 0;                      // 3-D points reconstructed (confirmed or not)
  int tentative = 0;                   // points of tentative tracks (not output)
  int unused_blobs = 0;                // blobs no point used (spurious, or seen by one camera)
};

struct TrackerStats {
  int64_t frames = 0;
  int64_t markers_out = 0;       // output markers summed over frames
  int64_t tracks_started = 0;    // tentative tracks
  int64_t tracks_confirmed = 0;  // ... that were confirmed
  int64_t tracks_lost = 0;       // confirmed tracks dropped after coasting
  int64_t cameras_dropped = 0;   // observations removed as outliers after triangulation
};

// One 3-D point from blobs of several cameras (a building block, also for
// tests): linear triangulation on world rays, then Gauss-Newton refinement.
struct PointObservation {
  int camera = 0;
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  Eigen::Vector3d ray = Eigen::Vector3d::Zero();  // unit bearing in the world frame
  // The point's displacement from the solved time to this observation's
  // (free-running cameras: velocity x time difference); the observation sees
  // x + shift. Zero for triggered cameras.
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();
};

class Tracker {
 public:
  // cameras[i] with cam_from_world[i]; a camera marked unusable (usable[i] =
  // false, e.g. not calibrated) is ignored. Sizes must match.
  Tracker(const std::vector<Camera>& cameras, const std::vector<Rigid3d>& cam_from_world,
          const std::vector<bool>& usable, const TrackerOptions& options = TrackerOptions());

  // One frame: present[i] says whether camera i's blob list arrived, uv[i]
  // its blobs (pixels). Triggers must increase.
  // Free-running cameras (host/lib/track/time_sync.h): dt[i] is camera i's frame
  // time minus the frame's time, in trigger periods; each track's velocity
  // (a fit over its recent points, this frame's included) moves every
  // camera's observation to the frame's time before triangulation, solved
  // twice (the track's last velocity, then the refit one). Null: triggered.
  void Process(int64_t trigger, const std::vector<uint8_t>& present,
               const std::vector<std::vector<Eigen::Vector2d>>& uv, TrackFrame* out,
               const std::vector<double>* dt = nullptr);

  // Triangulates and refines one point; drops cameras above the gate.
  // Returns false with fewer than min_cameras left. *kept lists the
  // observations used (indices into obs).
  bool Triangulate(const std::vector<PointObservation>& obs, Eigen::Vector3d* x, double* rms_px,
                   Eigen::Matrix3d* cov_per_px2, std::vector<int>* kept) const;

  // World ray of a pixel of camera c (false where the model has no inverse).
  bool Ray(int c, const Eigen::Vector2d& uv, Eigen::Vector3d* ray) const;
  // Projection of a world point into camera c (false behind it or outside the image).
  bool Project(int c, const Eigen::Vector3d& x, Eigen::Vector2d* uv) const;
  // Reprojection residual (projection of x minus uv, px) in camera c and its
  // Jacobian with respect to x (the shared PointReprojection functor on jets).
  bool Residual(int c, const Eigen::Vector3d& x, const Eigen::Vector2d& uv, Eigen::Vector2d* r,
                Eigen::Matrix<double, 2, 3>* J) const;
  bool usable(int c) const { return c >= 0 && c < num_cameras() && cams_[c].usable; }

  // Calibration monitoring (host/lib/track/calib_monitor.h): a camera left out of
  // matching and triangulation (its blobs ignored, Project/Residual still
  // work), and a camera's pose replaced (a recovered camera).
  void SetCameraEnabled(int c, bool enabled);
  bool enabled(int c) const { return usable(c) && cams_[c].enabled; }
  void SetCameraPose(int c, const Rigid3d& cam_from_world);
  const Rigid3d& pose(int c) const { return cams_[c].cam_from_world; }
  const Camera& camera(int c) const { return cams_[c].camera; }

  int num_cameras() const { return static_cast<int>(cams_.size()); }
  int live_tracks() const { return static_cast<int>(tracks_.size()); }
  const TrackerStats& stats() const { return stats_; }
  const TrackerOptions& options() const { return opt_; }

 private:
  struct Cam {
    bool usable = false;
    bool enabled = true;  // SetCameraEnabled
    Camera camera;
    Rigid3d cam_from_world;
    Eigen::Matrix3d R_world_from_cam;
    Eigen::Vector3d center;
    double focal = 1;  // px per radian near the axis
  };
  struct Blob {
    int camera;
    Eigen::Vector2d uv;
    Eigen::Vector3d ray;
    int used;  // -1 free, else the point it went to
  };
  struct Track {
    int id = -1;  // -1 while tentative
    Eigen::Vector3d position, velocity;
    int64_t last_trigger = 0;
    int hits = 0;    // consecutive frames with a point
    int misses = 0;  // consecutive frames without
    int age = 0;
    bool updated = false;
    // Free-running cameras: the recent points (trigger, position), oldest first.
    std::vector<std::pair<int64_t, Eigen::Vector3d>> recent;
  };
  struct Point {
    Eigen::Vector3d x;
    double rms_px;
    Eigen::Matrix3d cov;
    std::vector<int> blobs;  // indices into blobs_
    int track = -1;
  };

  bool Refine(const std::vector<PointObservation>& obs, const std::vector<int>& use,
              Eigen::Vector3d* x, Eigen::Matrix3d* JtJ, std::vector<double>* r2) const;
  bool MakePoint(const std::vector<int>& blob_ids, Point* p,
                 const Eigen::Vector3d* velocity = nullptr);
  // Free-running cameras: a track's velocity at `trigger` from its recent
  // points and x (this frame's), metres per trigger.
  Eigen::Vector3d FitVelocity(const Track& tr, int64_t trigger, const Eigen::Vector3d& x) const;
  void Predict(int64_t trigger, const std::vector<uint8_t>& present);
  void Discover(const std::vector<uint8_t>& present);

  std::vector<Cam> cams_;
  TrackerOptions opt_;
  TrackerStats stats_;
  std::vector<Track> tracks_;
  int next_id_ = 0;
  // Per-frame scratch, kept to avoid reallocation.
  std::vector<Blob> blobs_;
  std::vector<int> cam_begin_;  // blobs of camera c: [cam_begin_[c], cam_begin_[c + 1])
  std::vector<Point> points_;
  const std::vector<double>* dt_ = nullptr;  // this frame's camera times (free-running)
};

}  // namespace vsn
