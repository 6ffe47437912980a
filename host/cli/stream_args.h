// The options of the commands that read the edges' streams (capture, track):
// --lcm-url URL | --log FILE, --duration S, --fps F, --window-ms MS.
#pragma once

#include <string>

#include "host/lib/util/args.h"
#include "host/lib/live/sync.h"

namespace vsn {

struct StreamArgs {
  std::string url;         // --lcm-url (empty: LCM's default, $LCM_DEFAULT_URL)
  bool have_url = false;   // --lcm-url given
  std::string log_path;    // --log: an lcm-logger log instead of live input
  double duration = 0;     // --duration S (log time for --log); 0 = to the end or Ctrl-C
  double fps = 0;          // --fps F; 0 = measured from the board clocks
  double window_ms = 250;  // --window-ms MS, the reorder window

  // Takes the current argument when it is one of these options: true when
  // it was; *ok is false after a usage error (printed).
  bool Take(ArgParser* args, bool* ok);
  // After the loop: --lcm-url and --log exclude each other (printed;
  // returns kExitUsage) or kExitOk.
  int Check(const ArgParser& args) const;
  // The trigger period and the reorder window.
  void ApplyTo(SyncOptions* sync) const;
};

}  // namespace vsn
