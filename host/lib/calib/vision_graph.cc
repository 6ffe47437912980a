#include "host/lib/calib/vision_graph.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <queue>
#include <tuple>

namespace vsn {

VisionGraph BuildVisionGraph(int num_cameras, const std::vector<PairCalibration>& pairs,
                             const VisionGraphOptions& options) {
  VisionGraph g;
  const int m = num_cameras;
  g.num_cameras = m;
  g.weight = Eigen::MatrixXd::Constant(m, m, VisionGraph::kInf);
  g.common_frames = Eigen::MatrixXi::Zero(m, m);
  g.why_no_edge.assign(static_cast<size_t>(m) * m, "");
  g.b_from_a.assign(static_cast<size_t>(m) * m, Rigid3d());
  for (const PairCalibration& p : pairs) {
    const int a = p.cam_a, b = p.cam_b;
    if (a < 0 || b < 0 || a >= m || b >= m || a == b) continue;
    g.common_frames(a, b) = g.common_frames(b, a) = p.num_common_frames;
    std::string why;
    char buf[160];
    if (!p.ok) {
      why = p.why.empty() ? "pairwise calibration failed" : p.why;
    } else if (p.num_common_frames < options.min_common_frames) {
      std::snprintf(buf, sizeof(buf), "%d common frames (need %d)", p.num_common_frames,
                    options.min_common_frames);
      why = buf;
    } else if (!std::isfinite(p.rms_px) || p.rms_px > options.max_rms_px) {
      std::snprintf(buf, sizeof(buf), "pairwise RMS %.3g px (limit %.3g)", p.rms_px,
                    options.max_rms_px);
      why = buf;
    }
    if (!why.empty()) {
      g.why_no_edge[a * m + b] = g.why_no_edge[b * m + a] = why;
      continue;
    }
    g.weight(a, b) = g.weight(b, a) = p.rms_px;
    g.b_from_a[a * m + b] = p.b_from_a;
    g.b_from_a[b * m + a] = p.b_from_a.Inverse();
  }
  return g;
}

ShortestPaths Dijkstra(const VisionGraph& graph, int reference) {
  const int m = graph.num_cameras;
  ShortestPaths sp;
  sp.reference = reference;
  sp.parent.assign(m, -1);
  sp.distance.assign(m, VisionGraph::kInf);
  sp.hops.assign(m, -1);
  if (reference < 0 || reference >= m) return sp;
  // (distance, hops, camera): lexicographic order gives the tie-breaking.
  using Item = std::tuple<double, int, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  std::vector<char> done(m, 0);
  sp.distance[reference] = 0;
  sp.hops[reference] = 0;
  queue.emplace(0.0, 0, reference);
  while (!queue.empty()) {
    const auto [d, h, u] = queue.top();
    queue.pop();
    if (done[u]) continue;
    done[u] = 1;
    for (int v = 0; v < m; ++v) {
      if (v == u || done[v] || !graph.HasEdge(u, v)) continue;
      const double nd = d + graph.weight(u, v);
      const int nh = h + 1;
      if (nd < sp.distance[v] || (nd == sp.distance[v] && nh < sp.hops[v])) {
        sp.distance[v] = nd;
        sp.hops[v] = nh;
        sp.parent[v] = u;
        queue.emplace(nd, nh, v);
      }
    }
  }
  return sp;
}

std::vector<std::vector<int>> ConnectedComponents(const VisionGraph& graph) {
  const int m = graph.num_cameras;
  std::vector<int> label(m, -1);
  std::vector<std::vector<int>> components;
  for (int s = 0; s < m; ++s) {
    if (label[s] >= 0) continue;
    const int id = static_cast<int>(components.size());
    components.emplace_back();
    std::vector<int> stack = {s};
    label[s] = id;
    while (!stack.empty()) {
      const int u = stack.back();
      stack.pop_back();
      components[id].push_back(u);
      for (int v = 0; v < m; ++v) {
        if (label[v] < 0 && v != u && graph.HasEdge(u, v)) {
          label[v] = id;
          stack.push_back(v);
        }
      }
    }
    std::sort(components[id].begin(), components[id].end());
  }
  return components;
}

std::string DescribeComponents(const std::vector<std::vector<int>>& components) {
  std::string s;
  for (size_t i = 0; i < components.size(); ++i) {
    if (i > 0) s += (i + 1 == components.size()) ? " and " : ", ";
    s += "{";
    for (size_t j = 0; j < components[i].size(); ++j) {
      if (j > 0) s += ", ";
      s += std::to_string(components[i][j]);
    }
    s += "}";
  }
  return s;
}

std::vector<std::optional<Rigid3d>> ChainPoses(const VisionGraph& graph,
                                               const ShortestPaths& paths) {
  const int m = graph.num_cameras;
  std::vector<std::optional<Rigid3d>> cam_from_ref(m);
  if (paths.reference < 0 || paths.reference >= m) return cam_from_ref;
  cam_from_ref[paths.reference] = Rigid3d();
  // Cameras in order of hops, so every parent is done before its children.
  std::vector<int> order;
  for (int c = 0; c < m; ++c)
    if (paths.Reachable(c) && c != paths.reference) order.push_back(c);
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return paths.hops[a] < paths.hops[b]; });
  for (int c : order) {
    const int p = paths.parent[c];
    if (p < 0 || !cam_from_ref[p]) continue;
    // eq. 12: cam_from_ref = cam_from_parent * parent_from_ref.
    cam_from_ref[c] = graph.Pose(p, c) * *cam_from_ref[p];
  }
  return cam_from_ref;
}

}  // namespace vsn
