// A second, minimal pairwise initialisation: Calibrate() runs it for every
// pair the full stage (host/lib/calib/pairwise.h: essential matrix on bearings in
// a seeded RANSAC, the four decompositions, scale from the wand, pairwise
// BA) failed, and for all pairs with --fallback-pairwise (tests/host/
// test_pair_init.cc measures it): OpenCV's 5-point RANSAC on normalised image
// coordinates of the bearings, cv::recoverPose's cheirality test, scale from
// the median reconstructed wand length, and the pair's two-view RMS (px)
// without a pairwise BA, as the vision graph's weight. Good enough to start
// the global bundle adjustment, which does the real work.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "host/lib/dataset/dataset.h"
#include "host/lib/calib/observations.h"

namespace vsn {

struct PairInitOptions {
  int min_common_frames = 15;             // fewer full-wand frames shared: the pair is not tried
  int max_frames = 300;                   // frames used per pair (evenly spread), for speed
  double ransac_threshold_px = 2;         // RANSAC inlier threshold (px at the mean focal length)
  uint64_t seed = 1;                      // OpenCV's RNG seed (reproducible RANSAC)
  std::vector<std::pair<int, int>> only;  // calibrate just these pairs (a < b); empty = all
};

std::vector<PairCalibration> InitialPairs(const Dataset& dataset, const WandObservations& views,
                                          const PairInitOptions& options);

}  // namespace vsn
