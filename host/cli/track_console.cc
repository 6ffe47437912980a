#include "host/cli/track_console.h"

#include <cstdio>

#include "host/lib/console/console_page.h"
#include "host/lib/live/lcm_input.h"

namespace vsn {

bool TrackConsole::Start(const std::string& http, const std::vector<Camera>& cameras,
                         const std::vector<Rigid3d>& cam_from_world,
                         const std::vector<bool>& usable,
                         const std::vector<std::string>& body_names, bool live,
                         std::string* error) {
  ConsoleServerOptions so;
  if (!ParseHttpAddress(http, &so.address, error)) return false;
  so.page = ConsolePage();
  if (!server_.Start(so, error)) return false;
  state_ = std::make_unique<TrackConsoleState>(cameras, cam_from_world, usable, body_names, live);
  bodies_ = !body_names.empty();
  server_.Publish(state_->Json({}, false));  // the cameras, before any frame
  std::fprintf(stderr, "vsncal track: live page at %s\n", server_.url().c_str());
  return true;
}

void TrackConsole::OnFrame(const TrackFrame& frame, const TrackFrameInfo& info,
                           const TrackStream& stream) {
  if (!state_) return;
  const int64_t now = LiveClockUs();
  state_->OnFrame(frame, info, now);
  due_ = due_ || state_->Due(now, 0.1);
  if (due_ && !bodies_) Publish(stream, false);  // with bodies: once they are in (OnBodies)
}

void TrackConsole::OnBodies(const BodyFrame& frame, const TrackStream& stream) {
  if (!state_) return;
  state_->OnBodies(frame);
  if (due_) Publish(stream, false);
}

void TrackConsole::Finish(const TrackStream& stream) {
  if (!state_) return;
  Publish(stream, true);
  server_.Stop();
}

void TrackConsole::Publish(const TrackStream& stream, bool finished) {
  due_ = false;
  server_.Publish(state_->Json(stream.sync().Cameras(), finished,
                               stream.monitor() ? &stream.monitor()->status() : nullptr));
}

}  // namespace vsn
