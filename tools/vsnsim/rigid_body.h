// vsnsim: a rigid body of a few markers (4-5, like a drone's marker set)
// moving through a scene's volume, seen by the scene's cameras: per trigger
// and camera the blobs an edge would report (noise, lost observations,
// spurious blobs, a camera that drops out for a while), the truth, and the
// lcm-logger log of the edges' vsn.blob_list_t messages. For the tracker's
// tests and benchmark (`vsncal track`).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "host/lib/geometry/geometry.h"
#include "tools/vsnsim/sim.h"

namespace vsn {
namespace sim {

struct RigidBodyOptions {
  std::vector<Eigen::Vector3d>
      markers_in_body;         // body frame, metres; empty = DefaultRigidBody(num_markers)
  int num_markers = 5;         // for the default body (1..40)
  int num_frames = 1000;       // triggers 0..num_frames-1
  double speed = 1.0;          // scale of the trajectory's frequencies (1 = about 1 m/s)
  double pixel_noise = 0.2;    // Gaussian centroid noise, px per axis
  double spurious_rate = 0.0;  // spurious blobs per camera-frame (Poisson), uniform in the image
  double drop_rate = 0.0;      // probability that one marker observation is lost
  double merge_distance_px = 0.0;  // markers closer than this in an image merge into one blob
  int dropout_camera = -1;         // this camera sends nothing for triggers
  int64_t dropout_begin = 0;       // ... in [dropout_begin, dropout_end)
  int64_t dropout_end = 0;
  uint64_t seed = 1;  // random seed (deterministic output)
};

struct RigidBodyFrame {
  int64_t trigger = 0;
  Rigid3d world_from_body;               // the (first) body's pose
  std::vector<Rigid3d> body_poses;       // several bodies (SimulateBodies): each one's pose
  std::vector<Eigen::Vector3d> markers;  // world positions, metres
  std::vector<uint8_t> present;          // per camera: its message was sent
  std::vector<std::vector<Eigen::Vector2d>>
      uv;                               // per camera: blobs (markers and spurious, shuffled)
  std::vector<std::vector<int>> label;  // per camera and blob: marker index, -1 spurious, -2 merged
};

struct RigidBodyRun {
  std::vector<Eigen::Vector3d> markers_in_body;
  std::vector<RigidBodyFrame> frames;
  // Several bodies (SimulateBodies): the layouts (body frame, origin at the
  // centroid) and, per entry of a frame's markers, its body and marker index.
  std::vector<std::vector<Eigen::Vector3d>> layouts;
  std::vector<int> marker_body, marker_index;
};

// Several bodies at once (`vsnsim --bodies N`): drone-like flights around
// the middle of the volume, neighbours circling in opposite directions at
// 12 cm height steps (so they cross), spinning about their up axis at
// yaw_rate with pitch and roll of +-0.3 rad; markers occluded in episodes.
struct BodiesOptions {
  int num_bodies = 3;        // 1..16
  int markers_per_body = 5;  // 3..12
  int only_body = -1;        // >= 0: simulate only this body of the family (to define it)
  bool still = false;        // every body held still at its trigger-0 pose
  bool symmetric = false;    // body 0 near-symmetric (a regular polygon, 0.5 mm perturbations)
  double occlusion = 0;      // fraction of frames a marker is hidden from every camera (0..0.5)
  double yaw_rate = 2.5;     // rad/s about the body's up axis
  RigidBodyOptions base;     // frames, pixel noise, spurious and drop rates, seed
};

// The family of layouts: distinct and each identifiable (every triangle
// differs from every other, also across bodies, by >= 10 mm in a side),
// 8-17 cm from the centroid, the origin at the centroid.
std::vector<std::vector<Eigen::Vector3d>> BodyLayouts(int num_bodies, int markers_per_body,
                                                      bool symmetric);
Rigid3d BodiesPoseAt(const Scene& scene, const BodiesOptions& options, int body, int64_t trigger);
bool SimulateBodies(const Scene& scene, const BodiesOptions& options, RigidBodyRun* run,
                    std::string* error);
// CSV of the true poses: trigger,body,x,y,z,qw,qx,qy,qz (body = "body<k>",
// world_from_body, the origin at the markers' centroid).
bool WriteBodiesTruth(const std::string& path, const RigidBodyRun& run, std::string* error);
// `vsnsim --bodies N`: the log, and into out_dir calibration.yaml,
// bodies.csv (WriteBodiesTruth), body_markers.csv (trigger,body,marker,x,y,z)
// and the true layouts as body files body<k>.yaml.
bool RunBodies(const Scene& scene, const BodiesOptions& options, const std::string& log_path,
               const std::string& out_dir, std::string* error);

// A body of n markers (1..40) with distinct pairwise distances, 15-35 cm
// across (the first five hand-placed, more on a spiral).
std::vector<Eigen::Vector3d> DefaultRigidBody(int num_markers);

// The body's pose at a trigger: a smooth closed path through the middle of
// the scene's volume, turning about all three axes.
Rigid3d RigidBodyPoseAt(const Scene& scene, const RigidBodyOptions& options, int64_t trigger);

bool SimulateRigidBody(const Scene& scene, const RigidBodyOptions& options, RigidBodyRun* run,
                       std::string* error);

// The edges' vsn.blob_list_t messages as an lcm-logger log (written
// atomically): VSN_BLOBS_<c>, a per-camera sequence offset, board realtime
// clocks at the trigger time, receive times a few ms later (per camera).
bool WriteRigidBodyLog(const std::string& path, const Scene& scene, const RigidBodyRun& run,
                       std::string* error);

// CSV of the truth: trigger,marker,x,y,z (written atomically).
bool WriteRigidBodyTruth(const std::string& path, const RigidBodyRun& run, std::string* error);

// The scene's true calibration written as a calibration.yaml (the
// calibration_io writer; every camera calibrated, world = the scene's).
bool WriteTrueCalibration(const std::string& path, const Scene& scene, std::string* error);

// `vsnsim --rigid-body N`: simulates N markers over scene.num_frames triggers
// with the scene's pixel noise and spurious rate; writes the log to log_path
// (when given) and, into out_dir (when given), calibration.yaml (the truth)
// and rigid_body.csv (WriteRigidBodyTruth).
bool RunRigidBody(const Scene& scene, int num_markers, const std::string& log_path,
                  const std::string& out_dir, std::string* error);

}  // namespace sim
}  // namespace vsn
