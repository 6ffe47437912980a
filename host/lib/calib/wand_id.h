// Wand and floor-triangle identification in one camera-frame of unlabelled
// blobs (reflections and other spurious blobs among them).
//
// Everything is tested on unit bearings (Camera::CamFromImg), not pixels, so
// "collinear" holds for fisheye lenses too: three markers on a line are seen
// along three bearings coplanar with the camera centre, i.e. on one great
// circle. Angular tolerances are given in pixels and turned into radians with
// the camera's mean focal length (pixels per radian near the axis).
//
// 3-marker wand (A, B, C; B between, |AB| = L_AB, |BC| = L_BC): the unique
// triple of blobs that is collinear with its middle blob between the outer
// two; A and C told apart by the spacing ratio |AB|:|BC| measured as angles
// along the great circle (perspective changes it only with strong
// foreshortening). A frame is rejected, never guessed, when no triple or more
// than one triple passes, when the ratio fits neither orientation clearly, or
// when the wand spans too few pixels. Blobs not in the triple are dropped as
// spurious. A symmetric wand (L_AB == L_BC) cannot be oriented from one view:
// its frames are rejected as kAmbiguousRatio.
//
// 2-marker wand (A, B): frames with exactly two blobs. A and B cannot be told
// apart in one view, so the labels are the blob order and
// WandObservations::labels_ambiguous is set: the pairwise stage resolves the
// A/B correspondence per frame and pair with a label-free RANSAC (see
// pairwise.h), and the back half makes the labels consistent across cameras.
//
// Floor triangle (E, F, G collinear, D off the line): the unique collinear
// triple plus one blob clearly off its line; E told from G by the spacing
// ratio |EF|:|FG| and the position of D's foot along E->G, both from the known
// world coordinates; D must fit the world shape too (its foot along E->G and
// its distance from the line, loosely: perspective distorts both), which
// keeps a reflection off the line from passing as D.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "host/lib/camera/camera.h"
#include "host/lib/dataset/dataset.h"
#include "host/lib/calib/observations.h"

namespace vsn {

struct WandIdOptions {
  double collinearity_tol_px =
      5.0;  // max distance of the middle bearing from the outer two's great circle, px
  double collinearity_rel_tol =
      0.2;  // ... and at most this fraction of the outer markers' angular spread
  double ratio_tol =
      0.35;  // max |log(measured / expected spacing ratio)| for the chosen orientation
  double ratio_margin = 0.25;  // the other orientation must be worse by this much (log units)
  double min_span_px = 8.0;    // reject wands spanning fewer pixels (far away or end-on)
  double min_off_line = 0.1;   // triangle: D at least this far from the E-G line (fraction of E-G)
  double triangle_foot_tol = 0.35;  // triangle: max error of D's foot along E->G (fraction of E-G)
  double triangle_shape_tol =
      4.0;  // triangle: D's distance from the line within this factor of the world's
};

// Why a camera-frame was (not) identified.
enum class WandIdReason {
  kOk = 0,
  kTooFewBlobs,      // fewer blobs (with a valid bearing) than markers
  kTooManyBlobs,     // 2-marker wand: more than two blobs (A/B would be a guess)
  kNoCollinear,      // no triple is collinear with its middle between the outer two
  kAmbiguousTriple,  // more than one triple (or triangle candidate) passes
  kAmbiguousRatio,   // the spacing ratio fits neither orientation clearly
  kTooShort,         // the wand spans fewer than min_span_px
};
const char* WandIdReasonName(WandIdReason r);

// Counts of camera-frames per outcome over a dataset.
struct WandIdStats {
  int64_t camera_frames = 0;     // camera-frames with at least one blob
  int64_t identified = 0;        // camera-frames with the whole wand labelled
  int64_t rejected[7] = {};      // indexed by WandIdReason (kOk unused)
  int64_t spurious_removed = 0;  // blobs dropped from identified camera-frames
  int64_t Rejected(WandIdReason r) const { return rejected[static_cast<int>(r)]; }
};

// Angle (radians) of bearing `b` from the great circle through `a` and `c`
// and, in *t_along, the fraction of b's projection along the arc a -> c
// (0 at a, 1 at c). Bearings must be unit vectors. Returns a negative value
// when a and c are (anti)parallel.
double BearingLineDeviation(const Eigen::Vector3d& a, const Eigen::Vector3d& c,
                            const Eigen::Vector3d& b, double* t_along);

// True when three pixels of `cam` are collinear in bearing space with the
// second strictly between the others, by the tolerances of `opt` (a helper
// for labelling partially seen wands once poses exist).
bool PixelsCollinear(const Camera& cam, const Eigen::Vector2d& uv_a, const Eigen::Vector2d& uv_b,
                     const Eigen::Vector2d& uv_c, const WandIdOptions& opt);

// Identifies the whole wand among the blobs of one camera-frame.
// On success fills blob_index_of_marker[k] (k = A, B[, C]; the third entry is
// -1 for a 2-marker wand) and returns true; otherwise *why (optional) says why.
bool IdentifyWandInView(const Camera& cam, const std::vector<Eigen::Vector2d>& blobs,
                        const WandSpec& wand, const WandIdOptions& opt,
                        std::array<int, 3>* blob_index_of_marker, WandIdReason* why = nullptr);

// Every camera-frame of ds.blobs; only full-wand views are returned, sorted by
// (frame, camera, marker). stats (optional) counts the outcomes.
WandObservations IdentifyWand(const Dataset& ds, const WandIdOptions& opt, WandIdStats* stats);

// The blobs' centroid noise (px per coordinate) estimated from identified
// 3-marker views: the middle marker's distance from the outer two's line,
// divided by its standard deviation in units of the noise, sqrt(1 + t^2 +
// (1 - t)^2) at fraction t, robustly (1.4826 x the median). 0 with fewer than
// 50 such views or a 2-marker wand (its views carry no such test).
double EstimateCentroidSigma(const Dataset& ds, const WandObservations& views);

// The tolerances of `opt` (collinearity, its relative form, the spacing
// ratio) are set for centroid noise up to kWandIdDesignSigmaPx: for noisier
// blobs they widen in proportion, so that the identification keeps the same
// share of the views; `opt` unchanged at or below it.
inline constexpr double kWandIdDesignSigmaPx = 1.2;
WandIdOptions WandIdOptionsForNoise(const WandIdOptions& opt, double sigma_px);

// IdentifyWand, then, when EstimateCentroidSigma of its views is above
// kWandIdDesignSigmaPx, again with WandIdOptionsForNoise (at 2 px the fixed
// tolerances kept 63 % of paper8's whole-wand views). *sigma_px (optional):
// the estimate, 0 when none.
WandObservations IdentifyWandForNoise(const Dataset& ds, const WandIdOptions& opt,
                                      WandIdStats* stats, double* sigma_px = nullptr);

// The floor triangle in one camera-frame: blob_index_of_marker in the order of
// tri.names (E, F, G, D).
bool IdentifyTriangleInView(const Camera& cam, const std::vector<Eigen::Vector2d>& blobs,
                            const TriangleSpec& tri, const WandIdOptions& opt,
                            std::array<int, 4>* blob_index_of_marker, WandIdReason* why = nullptr);

// Every camera-frame of ds.triangle_blobs: observations with marker = index
// in tri.names (0..3), sorted by (frame, camera, marker).
std::vector<MarkerObservation> IdentifyTriangle(const Dataset& ds, const WandIdOptions& opt,
                                                WandIdStats* stats);

}  // namespace vsn
