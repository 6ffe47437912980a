// A rigid body: a few markers fixed on one object (a drone), in the body's own
// frame, and what makes such a layout identifiable among unlabelled 3-D markers.
//
// Body file (OpenCV FileStorage YAML, written by `vsncal body define`):
//   name: drone1
//   markers: !!opencv-matrix N x 3 (metres, body frame: origin at the markers'
//            centroid, x toward the forward marker, z up)
//   definition quality: frames (averaged), marker_std_mm (RMS scatter of a
//   marker over those frames), min_distance_difference_mm (the closest other
//   assignment of 3 markers, see SelfSwapRisk), swap_error_mm, swap_error_deg
//   (the pose error that swap would cause).
//
// Identifiability. The tracker identifies a body from any 3 of its markers by
// their inter-marker distances, so every triangle of the body must differ from
// every other triangle (as an ordered triple: also its own mirror images) by
// more than the matcher's tolerance in at least one side. The smallest such
// difference over all alternative assignments is the layout's separation;
// the same between the triangles of two bodies says whether they can be
// confused.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "host/lib/geometry/geometry.h"

namespace vsn {

constexpr int kMaxBodyMarkers = 32;  // marker_mask of vsn.rigid_body_pose_t is 32 bits

struct RigidBody {
  std::string name;
  std::vector<Eigen::Vector3d> markers;  // body frame, metres
  // Definition quality (0 when not known).
  int frames = 0;                         // frames averaged
  double marker_std_mm = 0;               // RMS scatter of a marker's position over the frames
  double min_distance_difference_mm = 0;  // separation of the layout (SelfSwapRisk)
  double swap_error_mm = 0;               // pose error of that swap: largest marker displacement
  double swap_error_deg = 0;              // ... and rotation
};

// The closest alternative assignment of 3 markers (of one body to itself, or
// of body a to body b).
struct SwapRisk {
  bool found = false;                   // false: fewer than 3 markers
  double distance_difference_mm = 1e9;  // largest side difference of the two triangles (mm)
  int from[3] = {-1, -1, -1};           // markers of the first body
  int to[3] = {-1, -1, -1};             // ... taken for these (of the same or the other body)
  double pose_error_mm = 0;   // self swap: largest displacement of a marker under the wrong pose
  double pose_error_deg = 0;  // ... and the wrong pose's rotation
};

struct LayoutOptions {
  double min_separation_mm = 6.0;  // refuse layouts (and body pairs) closer than this
};

SwapRisk SelfSwapRisk(const std::vector<Eigen::Vector3d>& markers);
SwapRisk CrossSwapRisk(const std::vector<Eigen::Vector3d>& a,
                       const std::vector<Eigen::Vector3d>& b);

// Whether one layout can be tracked: >= 3 markers (<= kMaxBodyMarkers), no
// two closer than 2 cm, a separation of at least min_separation_mm. *why
// says what is wrong (one line).
bool CheckLayout(const std::vector<Eigen::Vector3d>& markers, const LayoutOptions& options,
                 std::string* why);
// Whether the bodies can be told apart (every pair's CrossSwapRisk).
bool CheckDistinct(const std::vector<RigidBody>& bodies, const LayoutOptions& options,
                   std::string* why);

// The body frame of markers measured in the world: origin at their centroid;
// z the layout's normal (least-variance axis) pointing to world +z, or toward
// marker `up` when up >= 0; x toward marker `forward` (default: the marker
// farthest from the centroid) made perpendicular to z; y = z x x. Fills
// body->markers (same order) and *world_from_body. False when the axes are
// undefined (forward marker at the centroid or along z).
bool BodyFrameFromMarkers(const std::vector<Eigen::Vector3d>& world, int forward, int up,
                          std::vector<Eigen::Vector3d>* in_body, Rigid3d* world_from_body,
                          std::string* why);

// Least-squares rigid transform dst_from_src (Umeyama, no scale) of >= 3
// pairs; false when degenerate.
bool FitRigid(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst,
              Rigid3d* dst_from_src);

// FNV-1a 32-bit of the name (vsn.rigid_body_pose_t.name_hash).
uint32_t BodyNameHash(const std::string& name);

// Body file I/O. The reader validates everything (name non-empty, markers
// 3..kMaxBodyMarkers rows of 3 finite values) and fails with "PATH: reason".
bool ReadRigidBody(const std::string& path, RigidBody* body, std::string* error);
bool WriteRigidBody(const std::string& path, const RigidBody& body, std::string* error);

}  // namespace vsn
