// The wand frames' and unpaired points' initial values, given the cameras'
// poses, and the labels of partly seen wands: the calibration pipeline's
// stages 4 and 5 (calibrate.h), which calibrate.cc's Pipeline calls before
// and between its bundle-adjustment passes.
//
// Every function reads the cameras from a BundleState (cameras, cam_from_ref,
// camera_active, offsets: the wand's marker distances from A, metres) and
// changes only what it names: a frame's WandFrame (its point, dir and
// active; never its `frame` id), or observations appended to state.obs.
// Views are full views: one camera's pixel of every marker of the wand in a
// frame (RegistrationView, uv[k] = marker k). Nothing here solves a bundle
// adjustment; frames are triangulated (geometry/triangulation.h) or fitted
// with the cameras held (optim/frame_fit.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "host/lib/calib/observations.h"
#include "host/lib/calib/registration.h"
#include "host/lib/dataset/dataset.h"
#include "host/lib/optim/bundle.h"

namespace vsn {

// The blobs of each camera-frame of a dataset's blobs (sorted by (frame,
// camera): ForEachCameraFrame's precondition). Holds a reference to `blobs`,
// which must outlive it.
class BlobIndex {
 public:
  explicit BlobIndex(const std::vector<BlobObservation>& blobs);
  // [begin, end) into the blobs of that camera-frame; {0, 0} when it has none.
  std::pair<size_t, size_t> Find(int64_t frame, int camera) const;
  const BlobObservation& operator[](size_t i) const { return blobs_[i]; }

 private:
  const std::vector<BlobObservation>& blobs_;
  std::vector<std::pair<int64_t, int>> keys_;      // sorted (frame, camera)
  std::vector<std::pair<size_t, size_t>> ranges_;  // their [begin, end)
};

// The full views of every frame, grouped by frame in frame order: the
// cameras 0..m-1 whose observations (full_views.obs, sorted by (frame,
// camera, marker)) hold every marker 0..nm-1; frames with no such view are
// left out.
std::vector<std::pair<int64_t, std::vector<RegistrationView>>> GroupFullViews(
    const WandObservations& full_views, int m, int nm);

// A frame's wand from its full views (>= 2), triangulated: accepted when the
// length is within `length_tol` (a fraction of the wand's length) or, with
// sigma > 0 (px), when its squared error is within `chi2` times its own
// predicted variance; every marker must lie in front of every view's camera.
// With >= 3 views and a failed test, each view is left out in turn (a camera
// with a wrong initial pose must not take the frame with it); the passing
// subset with the smallest standardised length error wins. On success
// *frame's point and dir are set and active is true; false leaves it as it was.
bool InitFrame(const BundleState& st, const std::vector<RegistrationView>& views, double length_tol,
               double sigma, double chi2, WandFrame* frame);

// A wand frame seen whole by one camera only, placed from that view and the
// blobs of the other cameras (other_blobs[c], c = 0..m-1, pixels; only the
// active cameras other than the view's are read): every blob that
// triangulates with one of the view's markers (within `gate` px in both)
// fixes that marker, and the others lie on the view's rays at the wand's
// distances. Each candidate is a hypothesis of which blob is which marker:
// its blobs are assigned to the nearest projected markers, the wand fitted
// to the view and them (frame_fit.h), and the hypothesis with the most blobs
// and the least error wins, when its error passes a chi-square test at
// `sigma` (px, at least 0.05) and no other labelling fits within 9 sigma^2
// of it (a 2-marker wand seen partly by one other camera, markers that
// project together: ambiguous, refused). On success *frame is placed and
// active, and *labels holds the winner's blobs as partial observations
// (frame_index 0: the caller sets it); false leaves both as they were.
bool InitFrameOneView(const BundleState& st, const RegistrationView& view,
                      const std::vector<Eigen::Vector2d>* other_blobs, double gate, double sigma,
                      WandFrame* frame, std::vector<BundleObservation>* labels);

// The unpaired point state->frames[f] from its observations
// (state->obs[i] for i in obs_of_point) of active cameras: triangulated and
// made active; false (the point untouched) with fewer than 2 such
// observations, or a point behind one of them, or an error above `gate` px
// in one.
bool InitPoint(BundleState* state, int f, const std::vector<int>& obs_of_point, double gate);

// 2-marker wand: the blob order of each view is arbitrary; swaps the views'
// labels to agree with the first view (the assignment with the smaller
// two-view reprojection error). Fewer than 2 views: nothing to do.
void ResolveTwoMarkerLabels(const BundleState& st, std::vector<RegistrationView>* views);

// Labels the blobs of active cameras without a full view (has_full[f][c] ==
// 0) in every active wand frame f by projecting the frame's markers: a blob
// and a projected marker that are each other's nearest, within `gate` px,
// with every runner-up farther by a gate in squared distance
// (estimators/projection_match.h), become a partial observation, appended to
// st->obs. A (frame, camera) that already has
// partial observations is left as it is. Returns how many were added.
int LabelPartialViews(const BlobIndex& blobs, const std::vector<std::vector<char>>& has_full,
                      double gate, BundleState* st);

}  // namespace vsn
