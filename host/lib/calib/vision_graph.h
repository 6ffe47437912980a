// The vision graph of the paper's Section III-C: one node per camera, an edge
// between two cameras whose pairwise calibration succeeded, weighted by the
// pair's RMS reprojection error (px). Pairs with too few common wand frames or
// an insane error get no edge (the paper's INF). Dijkstra from the reference
// camera picks, for every camera, the chain of pairs with the smallest summed
// error; the initial poses are chained along it (eq. 12):
//   cam_j_from_ref = cam_j_from_parent(j) * parent(j)_from_ref.
#pragma once

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "host/lib/geometry/geometry.h"
#include "host/lib/calib/observations.h"

namespace vsn {

struct VisionGraphOptions {
  int min_common_frames = 15;  // fewer full-wand frames shared by a pair: no edge
  double max_rms_px = 5.0;     // pairwise RMS above this (px) is insane: no edge
};

struct VisionGraph {
  static constexpr double kInf = std::numeric_limits<double>::infinity();

  int num_cameras = 0;
  // weight(a, b) = weight(b, a): the pair's RMS (px), kInf where no edge.
  Eigen::MatrixXd weight;
  // Full-wand frames shared by the pair, as reported by the pairwise step.
  Eigen::MatrixXi common_frames;
  // Why a pair has no edge ("" where it has one, or when never calibrated).
  std::vector<std::string> why_no_edge;  // row-major, num_cameras^2
  // b_from_a(a, b) for every edge, both directions (row-major a * M + b).
  std::vector<Rigid3d> b_from_a;

  bool HasEdge(int a, int b) const { return weight(a, b) < kInf; }
  const Rigid3d& Pose(int a, int b) const { return b_from_a[a * num_cameras + b]; }
  const std::string& WhyNoEdge(int a, int b) const { return why_no_edge[a * num_cameras + b]; }
};

// Builds the graph from the pairwise results (pairs not listed have no edge).
VisionGraph BuildVisionGraph(int num_cameras, const std::vector<PairCalibration>& pairs,
                             const VisionGraphOptions& options);

struct ShortestPaths {
  int reference = 0;
  std::vector<int> parent;       // -1 for the reference and unreachable cameras
  std::vector<double> distance;  // summed RMS along the path (px); kInf when unreachable
  std::vector<int> hops;         // edges on the path; -1 when unreachable
  bool Reachable(int cam) const { return hops[cam] >= 0; }
};

// Dijkstra from `reference` (ties broken by fewer hops, then lower index, so
// the result is deterministic).
ShortestPaths Dijkstra(const VisionGraph& graph, int reference);

// Connected components, each sorted, ordered by their smallest camera.
std::vector<std::vector<int>> ConnectedComponents(const VisionGraph& graph);

// "{0, 1, 2} and {3, 4}": the components for an error message.
std::string DescribeComponents(const std::vector<std::vector<int>>& components);

// The initial cam_from_ref poses chained along the shortest paths (eq. 12);
// nullopt for unreachable cameras.
std::vector<std::optional<Rigid3d>> ChainPoses(const VisionGraph& graph,
                                               const ShortestPaths& paths);

}  // namespace vsn
