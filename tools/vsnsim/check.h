// Coverage of a simulated capture: how many frames each camera saw the whole
// wand in, and for each camera pair how many frames both did (the pair graph
// a calibration needs connected).
#pragma once

#include <string>
#include <vector>

#include "tools/vsnsim/sim.h"

namespace vsn {
namespace sim {

struct Coverage {
  int num_cameras = 0;
  std::vector<int> full_wand_frames;  // per camera: frames with every wand marker seen (unmerged)
  std::vector<int> pair_frames;       // num_cameras^2, symmetric: frames both saw the whole wand
  int Pair(int a, int b) const { return pair_frames[static_cast<size_t>(a) * num_cameras + b]; }
  // True when the graph of pairs with >= min_pair_frames common frames connects every camera.
  bool Connected(int min_pair_frames) const;
  // One line per camera and a closing line on connectivity.
  std::string Summary(int min_pair_frames) const;
  // "pairs (common full-wand frames): 0-1 14, 0-2 2, ..." over the pairs sharing any.
  std::string PairTable() const;
};

Coverage ComputeCoverage(const Scene& scene, const SimResult& result);

}  // namespace sim
}  // namespace vsn
