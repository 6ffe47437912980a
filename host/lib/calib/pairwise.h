// Pairwise calibration of two cameras from their common full-wand frames
// (the paper's Section III-B):
//   1. common frames (every marker seen by both cameras); too few: not ok
//   2. optionally a well-spread subset of them (k-means++ on (u1,v1,u2,v2),
//      point_selection.h; or a random subset, or all) for speed
//   3. bearings -> essential matrix in a seeded RANSAC (essential.h) -> R, t
//      with |t| = 1, the decomposition in front of both cameras; up to
//      ransac_starts runs, the pose whose frames give the most consistent
//      wand lengths kept (a far pair's epipolar fit alone is ambiguous)
//   4. scale from the known wand length (eq. 9): every marker triangulated,
//      scale = L / median(|A - last|); frames whose scaled length is off by
//      more than length_tol (1 %) are dropped (the tolerance widens to 3
//      robust sigmas of the lengths when the data are noisier than that)
//   5. pairwise bundle adjustment in Ceres: camera a fixed at the identity,
//      camera b's pose free (6 dof), each wand frame a point and a unit
//      direction (5 dof, eq. 11); DENSE_SCHUR, a few iterations; on at most
//      ba_max_frames (300; 100 on large networks: ba_max_frames_large) of
//      the frames kept, the first chosen by k-means++
//      (the most spread): it only initialises the global BA, and its cost
//      (autodiff Jacobians) dominated the stage
//   6. rms_px = RMS of the 2-D reprojection distances over every observation
//      in the BA; not ok when it exceeds max_rms_px.
//
// Speed on large networks (CalibrateAllPairs):
//   - the k-means++ seeding runs on a seeded uniformly random pre-sample of
//     at most 20 * max_frames common frames (point_selection.h,
//     PointSelectionOptions::max_candidates_per_k), so a pair with 40 000
//     common frames costs about as much as one with 6 000;
//   - partner limit: a pair is calibrated only when it is among the
//     max_partners_per_camera (12) pairs with most common full-wand frames of
//     either of its cameras; the others come back not ok with why =
//     "skipped: not among the 12 pairs with most common frames of camera 3
//     or 17" (IsSkippedPair()). Networks of up to 13 cameras calibrate every
//     pair. The vision graph is never disconnected by it: while the ok pairs
//     leave the cameras that share >= min_common_frames with someone in more
//     than one component, skipped pairs that join two components are
//     calibrated too (most common frames first), until connected or none left.
//
// A 2-marker wand (WandObservations::labels_ambiguous): A and B are not
// matched between the views of a frame, so every frame enters the RANSAC
// with both matchings (4 correspondences, 2 of them wrong); the essential
// matrix then decides each frame's matching (frames where both or neither
// fit are dropped), and PairCalibration::b_swapped lists the frames where
// camera b's labels are the other way round from a's.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "host/lib/camera/camera.h"
#include "host/lib/dataset/dataset.h"
#include "host/lib/calib/observations.h"

namespace vsn {

enum class PairSelection {
  kKMeansPP,  // the paper's Algorithm 1 (point_selection.h)
  kRandom,    // a uniformly random subset of the same size (baseline)
  kAll,       // every common frame
};

struct PairwiseOptions {
  int min_common_frames = 30;  // fewer common full-wand frames: no calibration (INF edge)
  int max_frames = 300;        // frames used for RANSAC and BA (the selected subset)
  PairSelection selection = PairSelection::kKMeansPP;  // how the subset is chosen
  int kmeans_candidates_per_k = 20;  // k-means++ pre-sample: <= this * max_frames (<= 0: all)
  uint64_t seed = 1;                 // RANSAC and selection seed (reproducible)
  double pixel_sigma = 1.0;          // assumed pixel noise (px), sets the RANSAC threshold
  double ransac_sigmas = 5.0;        // RANSAC threshold in sigmas (tangent Sampson error)
  int ransac_max_trials = 2000;      // RANSAC trial cap
  int ransac_starts = 8;             // seeded RANSAC runs; the pose whose frames give the most
                                     // consistent wand lengths is kept (a far pair's epipolar
                                     // fit alone can prefer a pose tens of degrees off)
  int ransac_max_starts = 32;        // ... up to this many while no run's median relative wand-
  double ransac_good_spread = 0.2;   // length error is below this (right poses: 0.02-0.15)
  double length_tol = 0.01;  // frames whose scaled wand length is off by more (fraction) dropped
  int min_used_frames = 15;  // fewer frames left after RANSAC / length checks: not ok
  int ba_max_frames = 300;   // pairwise BA on at most this many of them (<= 0 or kAll:
                             // all), the first in k-means++ order (the most spread)
  int ba_max_frames_large = 100;  // ... at most this many when the partner limit applies
                                  // (> max_partners_per_camera + 1 cameras); 100 for paper8 at
                                  // sigma 2 px (seed 2) gave 14.5 mm RMS instead of 3.6 mm
  int ba_max_iterations = 15;     // pairwise BA iteration cap (it only initialises the global BA)
  double ba_tolerance = 1e-10;    // Ceres function / gradient / parameter tolerance
  double max_rms_px = 5.0;        // larger RMS after BA: not ok ("insane error")
  int num_threads = 2;            // CalibrateAllPairs: pairs solved in parallel
  int max_partners_per_camera = 12;  // CalibrateAllPairs: top pairs by common frames per camera
                                     // calibrated (<= 0: every pair); connectivity kept
  // CalibrateAllPairs: called after each pair with the pairs done and those to
  // do in all so far (connectivity rounds add some); from the worker threads,
  // one call at a time. Empty: none.
  std::function<void(int done, int total)> on_pair_done;
};

// Prefix of PairCalibration::why for a pair CalibrateAllPairs did not try
// (the partner limit).
inline constexpr const char* kSkippedPairWhy = "skipped: ";

// Calibrates the pair (a, b), a < b or not (b_from_a either way). Returns
// out->ok; out->why says why not.
bool CalibratePair(const std::vector<Camera>& cameras, const WandObservations& obs, int a, int b,
                   const WandSpec& wand, const PairwiseOptions& opt, PairCalibration* out);

// Every pair a < b, in row-major order (0-1, 0-2, ..., 1-2, ...), ok or not;
// num_common_frames is set for every pair, also the skipped ones.
std::vector<PairCalibration> CalibrateAllPairs(const std::vector<Camera>& cameras,
                                               const WandObservations& obs, const WandSpec& wand,
                                               const PairwiseOptions& opt);

// True when CalibrateAllPairs skipped the pair (partner limit): not a
// failure, the pair was simply not needed (no retry with another method).
bool IsSkippedPair(const PairCalibration& p);

}  // namespace vsn
