// The input loop of the commands that track (track, body define): the
// edges' blob lists from --log or --lcm-url into a TrackStream until the log
// ends, --duration passes (log time for a log) or SIGINT/SIGTERM; then the
// stream is flushed.
#pragma once

#include <string>
#include <vector>

#include "host/cli/stream_args.h"
#include "host/lib/camera/camera.h"
#include "host/lib/live/lcm_input.h"
#include "host/lib/track/track_stream.h"

namespace vsn {

enum class TrackInputResult {
  kOk,
  kOpenFailed,   // nothing was read (*error says why)
  kCloseFailed,  // read and flushed, but the input ended with an error (*error)
};

// *stats gets the input's counters.
TrackInputResult RunTrackInput(const StreamArgs& source, const std::vector<Camera>& cameras,
                               TrackStream* stream, InputStats* stats, std::string* error);

}  // namespace vsn
