// Matching the blobs of one camera-frame to the predicted pixels of known
// 3-D markers (a wand frame the other cameras fix, projected into a camera
// that sees it only in part or was not identified).
//
// A blob j becomes marker k when each is the other's nearest, within the
// gate, and both choices are clear: the runner-up blob of marker k and the
// runner-up marker of blob j are each farther by at least `margin_px` in
// squared distance (d2^2 - d1^2 >= margin_px^2, a likelihood-ratio margin
// on the 2-D error). Two markers that project close together therefore
// take no blob between them (a merged blob would be a guess), and a
// spurious blob beside a marker's true blob leaves that marker unlabelled;
// a blob far from every marker is never a candidate.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace vsn {

struct ProjectionMatchOptions {
  double gate_px = 3.0;    // a blob farther from the projection is not a candidate
  double margin_px = 3.0;  // the runner-up's squared distance exceeds the best's by margin_px^2
};

// projections[k]: the predicted pixel of marker k, used when valid[k];
// returns per marker the index of its blob in `blobs`, -1 when none.
std::vector<int> MatchProjections(const std::vector<Eigen::Vector2d>& projections,
                                  const std::vector<char>& valid,
                                  const std::vector<Eigen::Vector2d>& blobs,
                                  const ProjectionMatchOptions& options);

}  // namespace vsn
