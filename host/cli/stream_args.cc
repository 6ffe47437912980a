#include "host/cli/stream_args.h"

namespace vsn {

bool StreamArgs::Take(ArgParser* args, bool* ok) {
  constexpr double kPos = ArgParser::kAboveZero, kInf = ArgParser::kInf;
  if (args->Is("--lcm-url")) {
    *ok = args->Value(&url, "a URL");
    have_url = true;
  } else if (args->Is("--log")) {
    *ok = args->Value(&log_path, "a file");
  } else if (args->Is("--duration")) {
    *ok = args->Double(&duration, kPos, kInf, "seconds > 0");
  } else if (args->Is("--fps")) {
    *ok = args->Double(&fps, kPos, 10000, "0 < F <= 10000");
  } else if (args->Is("--window-ms")) {
    *ok = args->Double(&window_ms, 1, 60000, "1..60000");
  } else {
    return false;
  }
  return true;
}

int StreamArgs::Check(const ArgParser& args) const {
  if (have_url && !log_path.empty()) return args.Usage("give --lcm-url or --log, not both");
  return kExitOk;
}

void StreamArgs::ApplyTo(SyncOptions* sync) const {
  sync->frame_period_us = fps > 0 ? 1e6 / fps : 0.0;
  sync->window_us = window_ms * 1000.0;
}

}  // namespace vsn
