// The live page of `vsncal track --http` (host/lib/console/console_server.h): the
// tracking thread hands each output frame here; a snapshot
// (host/lib/console/console_state.h) is built and published at most 10 times a
// second, so the server never holds the tracking.
#pragma once

#include <string>
#include <vector>

#include "host/lib/console/console_server.h"
#include "host/lib/console/console_state.h"
#include "host/lib/track/track_stream.h"

namespace vsn {

class TrackConsole {
 public:
  // Serves the page on http ("PORT" or "ADDR:PORT"); prints its URL on
  // stderr. False with *error (bad address, port taken).
  bool Start(const std::string& http, const std::vector<Camera>& cameras,
             const std::vector<Rigid3d>& cam_from_world, const std::vector<bool>& usable,
             const std::vector<std::string>& body_names, bool live, std::string* error);
  bool started() const { return state_ != nullptr; }

  void OnFrame(const TrackFrame& frame, const TrackFrameInfo& info, const TrackStream& stream);
  void OnBodies(const BodyFrame& frame, const TrackStream& stream);
  // The last snapshot (finished), then the server stops.
  void Finish(const TrackStream& stream);

 private:
  void Publish(const TrackStream& stream, bool finished);

  ConsoleServer server_;
  std::unique_ptr<TrackConsoleState> state_;
  bool bodies_ = false;
  bool due_ = false;
};

}  // namespace vsn
