// What the output says of each camera: how its initial pose was found
// through the vision graph, and, for a camera left out, with whom it shares
// whole-wand frames and where to wave.
#pragma once

#include <string>

#include "host/lib/calib/calibrate.h"
#include "host/lib/calib/vision_graph.h"

namespace vsn {

// "vision graph: 0-3-5 (pairwise RMS sum 2.1 px)", "reference camera", or ""
// when the graph does not reach camera c.
std::string InitDescription(const ShortestPaths& paths, int c);

// "; shares 4 whole-wand frames with cam3 and 2 with cam1: wave where cam2
// and cam3 both see the wand (4 frames, need about 6)" for camera c left out
// (R's common_frames and calibrated cameras; nm markers on the wand).
std::string LeftOutAdvice(const CalibrationResult& R, int c, int nm);

}  // namespace vsn
