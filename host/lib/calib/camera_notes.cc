// What the output says of each camera; see camera_notes.h.
#include "host/lib/calib/camera_notes.h"

#include <algorithm>
#include <cstdio>
#include <utility>
#include <vector>

namespace vsn {

// How a camera's initial pose was found through the vision graph.
std::string InitDescription(const ShortestPaths& paths, int c) {
  if (c == paths.reference) return "reference camera";
  if (!paths.Reachable(c)) return "";
  std::vector<int> chain;
  for (int k = c; k >= 0; k = paths.parent[k]) chain.push_back(k);
  std::string s = "vision graph: ";
  for (size_t i = chain.size(); i-- > 0;) s += std::to_string(chain[i]) + (i ? "-" : "");
  char buf[64];
  std::snprintf(buf, sizeof buf, " (pairwise RMS sum %.3g px)", paths.distance[c]);
  return s + buf;
}

// "; shares 4 whole-wand frames with cam3 and 2 with cam1: wave where cam2
// and cam3 both see the wand (4 frames, need about 6)" for a camera left out.
std::string LeftOutAdvice(const CalibrationResult& R, int c, int nm) {
  const int m = R.num_cameras;
  if (R.common_frames.rows() != m) return "";
  std::vector<std::pair<int, int>> partners;  // (-frames, camera)
  for (int o = 0; o < m; ++o)
    if (o != c && R.common_frames(c, o) > 0) partners.emplace_back(-R.common_frames(c, o), o);
  std::sort(partners.begin(), partners.end());
  // a resection needs about 12 marker correspondences with the others
  const int need = (12 + nm - 1) / nm;
  const std::string name = "cam" + std::to_string(c);
  if (partners.empty())
    return "; it shares no whole-wand frame with another camera: wave where " + name +
           " and a neighbour both see the whole wand (need about " + std::to_string(need) +
           " frames)";
  std::string s = "; shares";
  for (size_t i = 0; i < partners.size() && i < 3; ++i)
    s += (i ? (i + 1 == std::min<size_t>(3, partners.size()) ? " and " : ", ") : " ") +
         std::to_string(-partners[i].first) + (i ? "" : " whole-wand frames") + " with cam" +
         std::to_string(partners[i].second);
  // The link to the calibrated cameras is what is missing.
  int best = -1, n = 0;
  for (int o = 0; o < m; ++o)
    if (o != c && R.cameras[o].calibrated && (best < 0 || R.common_frames(c, o) > n)) {
      best = o;
      n = R.common_frames(c, o);
    }
  if (best < 0) {
    best = partners[0].second;
    n = -partners[0].first;
  }
  if (n == 0)
    return s + ": wave where " + name +
           " and a calibrated camera both see the whole wand (need "
           "about " +
           std::to_string(need) + " frames)";
  s += ": wave where " + name + " and cam" + std::to_string(best) + " both see the wand (" +
       std::to_string(n) + " frames, need about " + std::to_string(std::max(need, n + 1)) + ")";
  return s;
}

}  // namespace vsn
