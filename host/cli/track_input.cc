#include "host/cli/track_input.h"

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdint>

namespace vsn {
namespace {

std::atomic<bool> g_stop{false};

void OnSignal(int) {
  g_stop.store(true);
}

}  // namespace

TrackInputResult RunTrackInput(const StreamArgs& source, const std::vector<Camera>& cameras,
                               TrackStream* stream, InputStats* stats, std::string* error) {
  const bool live = source.log_path.empty();
  LcmInput input;
  input.on_frame = [&](const CameraFrame& f) { stream->Add(f); };
  LcmInputOptions in_opt;
  in_opt.url = live ? source.url : LogUrl(source.log_path);
  if (!input.Open(in_opt, cameras, error)) return TrackInputResult::kOpenFailed;
  g_stop.store(false);
  struct sigaction sa = {};
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  const auto t0 = std::chrono::steady_clock::now();
  int64_t first_recv = 0;
  while (!g_stop.load()) {
    const int r = input.Poll(live ? 50 : 0);
    if (r < 0) break;
    if (r == 0 && live) stream->Advance(LiveClockUs());
    if (input.last_recv_us() && !first_recv) first_recv = input.last_recv_us();
    if (source.duration > 0) {
      const double secs =
          live ? std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()
               : (input.last_recv_us() - first_recv) * 1e-6;
      if (secs >= source.duration) break;
    }
  }
  stream->Flush();
  const bool ok = input.Close(error);
  *stats = input.stats();
  return ok ? TrackInputResult::kOk : TrackInputResult::kCloseFailed;
}

}  // namespace vsn
