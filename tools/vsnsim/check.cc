// Coverage summary of a simulation: per-camera wand frames and the pair graph.
#include "tools/vsnsim/check.h"

#include <algorithm>
#include <cstdio>
#include <map>

namespace vsn {
namespace sim {

Coverage ComputeCoverage(const Scene& scene, const SimResult& result) {
  const int M = static_cast<int>(scene.cameras.size());
  const int nm = scene.wand.markers;
  Coverage cov;
  cov.num_cameras = M;
  cov.full_wand_frames.assign(M, 0);
  cov.pair_frames.assign(static_cast<size_t>(M) * M, 0);
  // Per frame: which cameras saw every wand marker (clean, unmerged).
  const auto& blobs = result.truth.blobs;
  std::vector<int> seen;
  size_t i = 0;
  while (i < blobs.size()) {
    const int64_t f = blobs[i].frame;
    seen.clear();
    while (i < blobs.size() && blobs[i].frame == f) {
      const int c = blobs[i].camera;
      int mask = 0;
      while (i < blobs.size() && blobs[i].frame == f && blobs[i].camera == c) {
        if (blobs[i].marker >= 0 && blobs[i].marker < nm) mask |= 1 << blobs[i].marker;
        ++i;
      }
      if (mask == (1 << nm) - 1) seen.push_back(c);
    }
    for (size_t a = 0; a < seen.size(); ++a) {
      ++cov.full_wand_frames[seen[a]];
      for (size_t b = a + 1; b < seen.size(); ++b) {
        ++cov.pair_frames[static_cast<size_t>(seen[a]) * M + seen[b]];
        ++cov.pair_frames[static_cast<size_t>(seen[b]) * M + seen[a]];
      }
    }
  }
  return cov;
}

bool Coverage::Connected(int min_pair_frames) const {
  if (num_cameras == 0) return false;
  std::vector<int> stack = {0};
  std::vector<char> done(num_cameras, 0);
  done[0] = 1;
  int reached = 1;
  while (!stack.empty()) {
    const int a = stack.back();
    stack.pop_back();
    for (int b = 0; b < num_cameras; ++b) {
      if (done[b] || Pair(a, b) < min_pair_frames) continue;
      done[b] = 1;
      ++reached;
      stack.push_back(b);
    }
  }
  return reached == num_cameras;
}

std::string Coverage::Summary(int min_pair_frames) const {
  std::string out;
  char buf[160];
  for (int c = 0; c < num_cameras; ++c) {
    int partners = 0;
    for (int b = 0; b < num_cameras; ++b)
      if (b != c && Pair(c, b) >= min_pair_frames) ++partners;
    std::snprintf(buf, sizeof buf,
                  "camera %d: %d full-wand frames, %d partners with >= %d common\n", c,
                  full_wand_frames[c], partners, min_pair_frames);
    out += buf;
  }
  std::snprintf(buf, sizeof buf, "pair graph (edges with >= %d common frames): %s\n",
                min_pair_frames, Connected(min_pair_frames) ? "connected" : "NOT connected");
  out += buf;
  return out;
}

std::string Coverage::PairTable() const {
  std::string out = "pairs (common full-wand frames):";
  bool any = false;
  for (int a = 0; a < num_cameras; ++a)
    for (int b = a + 1; b < num_cameras; ++b) {
      if (Pair(a, b) == 0) continue;
      out += (any ? ", " : " ") + std::to_string(a) + "-" + std::to_string(b) + " " +
             std::to_string(Pair(a, b));
      any = true;
    }
  return out + (any ? "\n" : " none\n");
}

}  // namespace sim
}  // namespace vsn
