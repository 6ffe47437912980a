// vsncal cameras: the edges on the network, from their status messages, and
// their settings changed from the host (vsn.edge_config_t, host/lib/live/edge_config.h).
#include <poll.h>

#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <lcm/lcm.h>

#include "host/cli/command.h"
#include "host/lib/util/args.h"
#include "host/lib/live/edge_config.h"
#include "host/lib/live/lcm_input.h"
#include "vsn/edge_config_t.hpp"
#include "proto/vsn_channels.h"

namespace vsn {
namespace {

constexpr int kMaxCameraId = 32767;

void Usage(FILE* out) {
  std::fprintf(
      out,
      "usage: vsncal cameras --lcm-url URL [--duration S]\n"
      "       vsncal cameras set ID|all [settings] --lcm-url URL [--timeout S]\n\n"
      "Lists every edge heard on the network (vsn.edge_status_t on VSN_STATUS_<id>): id,\n"
      "state, rate, dropped frames, the settings in force, the host's configs it handled,\n"
      "its version. `set` sends new settings (vsn.edge_config_t on VSN_CONFIG_<id>, or\n"
      "VSN_CONFIG_all for every edge) and waits for the edges' status to confirm them.\n"
      "  --lcm-url URL      LCM provider (default: LCM's)\n"
      "  --duration S       list: listen S seconds (default 2; edges report about once a second)\n"
      "  --timeout S        set: wait S seconds for the confirmation (default 3)\n"
      "settings of `set` (at least one):\n"
      "  --threshold N      detection threshold, DN 0..255\n"
      "  --min-area N       smallest blob, pixels (>= 1)\n"
      "  --max-area N       largest blob, pixels (0 = no limit)\n"
      "  --exposure-us N    exposure, microseconds (the camera's control)\n"
      "  --gain G           gain, driver units\n"
      "  --frame-rate F     frames per second\n"
      "  --mask learn|clear learn the static mask from the next frames (wand out of view), or drop "
      "it\n"
      "  --save-frames start|stop   saving frames for intrinsics (vsn-edge --save-frames DIR)\n"
      "A config carries a sequence number (the realtime clock, µs): an edge ignores one\n"
      "it has handled, so a repeat is harmless; `set` repeats it every 0.5 s until answered.\n"
      "exit status: 0 edges heard / every setting applied; 1 none heard, a setting refused\n"
      "(the edge's reason is printed) or no confirmation in time; 2 bad usage.\n");
}

// The edges' statuses of one LCM URL, and a publisher to them.
class EdgeLink {
 public:
  ~EdgeLink() {
    if (lcm_) lcm_destroy(lcm_);
  }
  bool Open(const std::string& url, std::string* error) {
    lcm_ = lcm_create(url.empty() ? nullptr : url.c_str());
    if (!lcm_) {
      *error = "cannot open LCM provider '" + (url.empty() ? std::string("(default)") : url) + "'";
      return false;
    }
    if (!lcm_subscribe(lcm_, VSN_CHANNEL_STATUS_PREFIX ".*", &EdgeLink::OnStatus, this)) {
      *error = "cannot subscribe to VSN_STATUS_*";
      return false;
    }
    return true;
  }
  // Handles what arrives within timeout_ms.
  void Poll(int timeout_ms) {
    const int fd = lcm_get_fileno(lcm_);
    struct pollfd p = {fd, POLLIN, 0};
    if (poll(&p, 1, timeout_ms) > 0 && (p.revents & POLLIN)) lcm_handle(lcm_);
  }
  bool Publish(const std::string& channel, const std::vector<uint8_t>& bytes) {
    return lcm_publish(lcm_, channel.c_str(), bytes.data(), static_cast<unsigned>(bytes.size())) ==
           0;
  }
  const std::map<int, EdgeStatus>& edges() const { return edges_; }
  int64_t bad() const { return bad_; }

 private:
  static void OnStatus(const lcm_recv_buf_t* rb, const char* channel, void* user) {
    auto* self = static_cast<EdgeLink*>(user);
    int camera = -1;
    EdgeStatus status;
    BadReason reason;
    std::string why;
    if (rb->data_size > (1u << 20) ||
        !ParseEdgeStatus(channel, rb->data, static_cast<int>(rb->data_size), LiveClockUs(),
                         kMaxCameraId + 1, &camera, &status, &reason, &why)) {
      self->bad_++;
      return;
    }
    self->edges_[camera] = status;
  }

  lcm_t* lcm_ = nullptr;
  std::map<int, EdgeStatus> edges_;
  int64_t bad_ = 0;
};

void PrintEdge(int id, const EdgeStatus& s) {
  std::printf("camera %d: %s, %.1f frames/s, %lld frames, %lld dropped, %lld errors\n", id,
              EdgeStateName(s.state).c_str(), s.fps, static_cast<long long>(s.frames),
              static_cast<long long>(s.frames_dropped), static_cast<long long>(s.errors));
  std::printf("  source %s, %dx%d, %s\n", s.source.c_str(), s.width, s.height, s.version.c_str());
  std::printf("  settings: %s\n", EdgeSettingsText(s).c_str());
  std::printf("  configs: %d applied, %d refused, %d malformed, last sequence %lld%s%s\n",
              s.configs_applied, s.configs_refused, s.configs_malformed,
              static_cast<long long>(s.config_sequence),
              s.refused.empty() ? "" : "; refused: ", s.refused.c_str());
  if (!s.message.empty()) std::printf("  message: %s\n", s.message.c_str());
}

int RunList(const std::string& url, double duration) {
  EdgeLink link;
  std::string error;
  if (!link.Open(url, &error)) {
    std::fprintf(stderr, "vsncal cameras: %s\n", error.c_str());
    return kExitError;
  }
  const int64_t end = LiveClockUs() + static_cast<int64_t>(duration * 1e6);
  while (LiveClockUs() < end) link.Poll(50);
  if (link.edges().empty()) {
    std::fprintf(stderr, "vsncal cameras: no edge heard on %s in %g s\n",
                 url.empty() ? "LCM's default URL" : url.c_str(), duration);
    return kExitError;
  }
  std::printf("%zu edge%s heard in %g s\n", link.edges().size(),
              link.edges().size() == 1 ? "" : "s", duration);
  for (const auto& [id, s] : link.edges()) PrintEdge(id, s);
  if (link.bad() > 0)
    std::printf("%lld malformed status messages ignored\n", static_cast<long long>(link.bad()));
  return kExitOk;
}

int RunSet(const std::string& url, int camera, const EdgeConfigRequest& request, double timeout) {
  const int64_t sequence = EdgeConfigSequenceNow();
  std::vector<uint8_t> bytes;
  std::string error;
  if (!EncodeEdgeConfig(request, camera, sequence, &bytes, &error)) {
    std::fprintf(stderr, "vsncal cameras set: %s (see --help)\n", error.c_str());
    return kExitUsage;
  }
  EdgeLink link;
  if (!link.Open(url, &error)) {
    std::fprintf(stderr, "vsncal cameras set: %s\n", error.c_str());
    return kExitError;
  }
  const int32_t fields = request.Fields();
  const std::string channel = EdgeConfigChannel(camera);
  // `all`: the edges that answer within the timeout (every one reports
  // about once a second); the wait ends once each heard has answered and a
  // status interval has passed.
  const int64_t start = LiveClockUs(), end = start + static_cast<int64_t>(timeout * 1e6);
  int64_t next_send = start;
  auto answered = [&](int id) {
    auto it = link.edges().find(id);
    return it != link.edges().end() &&
           OutcomeOf(it->second, sequence, fields) != EdgeConfigOutcome::kPending;
  };
  while (LiveClockUs() < end) {
    if (LiveClockUs() >= next_send) {
      if (!link.Publish(channel, bytes)) {
        std::fprintf(stderr, "vsncal cameras set: cannot publish on %s\n", channel.c_str());
        return kExitError;
      }
      next_send = LiveClockUs() + 500000;  // a lost datagram is sent again (same sequence)
    }
    link.Poll(20);
    if (camera != kAllCameras) {
      if (answered(camera)) break;
    } else if (!link.edges().empty() && LiveClockUs() - start > 1500000) {
      bool all = true;
      for (const auto& [id, s] : link.edges()) all = all && answered(id);
      if (all) break;
    }
  }
  int rc = kExitOk;
  std::vector<int> ids;
  if (camera != kAllCameras) {
    ids.push_back(camera);
  } else {
    for (const auto& [id, s] : link.edges()) ids.push_back(id);
  }
  if (ids.empty()) {
    std::fprintf(stderr, "vsncal cameras set all: no edge heard on %s in %g s\n",
                 url.empty() ? "LCM's default URL" : url.c_str(), timeout);
    return kExitError;
  }
  for (int id : ids) {
    auto it = link.edges().find(id);
    const EdgeConfigOutcome outcome = it == link.edges().end()
                                          ? EdgeConfigOutcome::kPending
                                          : OutcomeOf(it->second, sequence, fields);
    switch (outcome) {
      case EdgeConfigOutcome::kApplied:
        std::printf("camera %d: applied %s; %s\n", id, EdgeConfigFieldNames(fields).c_str(),
                    EdgeSettingsText(it->second).c_str());
        break;
      case EdgeConfigOutcome::kRefused: {
        const int32_t refused = it->second.refused_fields & fields;
        const int32_t applied = fields & ~refused;
        std::fprintf(stderr, "vsncal cameras set: camera %d refused %s: %s\n", id,
                     EdgeConfigFieldNames(refused).c_str(), it->second.refused.c_str());
        if (applied)
          std::printf("camera %d: applied %s; %s\n", id, EdgeConfigFieldNames(applied).c_str(),
                      EdgeSettingsText(it->second).c_str());
        rc = kExitError;
        break;
      }
      case EdgeConfigOutcome::kSuperseded:
        std::fprintf(
            stderr,
            "vsncal cameras set: camera %d handled a newer config meanwhile (another host?)\n", id);
        rc = kExitError;
        break;
      case EdgeConfigOutcome::kPending:
      default:
        std::fprintf(stderr, "vsncal cameras set: camera %d: %s in %g s on %s\n", id,
                     it == link.edges().end() ? "no status heard" : "no confirmation", timeout,
                     url.empty() ? "LCM's default URL" : url.c_str());
        rc = kExitError;
        break;
    }
  }
  return rc;
}

int RunCameras(int argc, char** argv) {
  std::string url;
  double duration = 2.0, timeout = 3.0;
  bool set = false;
  std::string target;
  EdgeConfigRequest request;
  ArgParser args("vsncal cameras", argc, argv);
  while (args.Next()) {
    int i = 0;
    double d = 0;
    std::string v;
    if (args.Is("-h", "--help")) {
      Usage(stdout);
      return kExitOk;
    } else if (args.Is("--lcm-url")) {
      if (!args.Value(&url)) return kExitUsage;
    } else if (args.Is("--duration")) {
      if (!args.Double(&duration, 0.1, 3600)) return kExitUsage;
    } else if (args.Is("--timeout")) {
      if (!args.Double(&timeout, 0.1, 3600)) return kExitUsage;
    } else if (args.Is("--threshold")) {
      if (!args.Int(&i, 0, 255)) return kExitUsage;
      request.threshold = i;
    } else if (args.Is("--min-area")) {
      if (!args.Int(&i, 1, 1 << 30)) return kExitUsage;
      request.min_area = i;
    } else if (args.Is("--max-area")) {
      if (!args.Int(&i, 0, 1 << 30)) return kExitUsage;
      request.max_area = i;
    } else if (args.Is("--exposure-us")) {
      if (!args.Int(&i, 1, 10000000)) return kExitUsage;
      request.exposure_us = i;
    } else if (args.Is("--gain")) {
      if (!args.Double(&d, ArgParser::kAboveZero, 1e6)) return kExitUsage;
      request.gain = d;
    } else if (args.Is("--frame-rate")) {
      if (!args.Double(&d, ArgParser::kAboveZero, 10000)) return kExitUsage;
      request.frame_rate = d;
    } else if (args.Is("--mask")) {
      if (!args.Value(&v, "learn or clear")) return kExitUsage;
      if (v == "learn")
        request.mask = edge_config_t::MASK_LEARN;
      else if (v == "clear")
        request.mask = edge_config_t::MASK_CLEAR;
      else
        return args.Usage("--mask needs learn or clear, not '" + v + "'");
    } else if (args.Is("--save-frames")) {
      if (!args.Value(&v, "start or stop")) return kExitUsage;
      if (v == "start")
        request.save = edge_config_t::SAVE_START;
      else if (v == "stop")
        request.save = edge_config_t::SAVE_STOP;
      else
        return args.Usage("--save-frames needs start or stop, not '" + v + "'");
    } else if (args.Positional() && !set && args.arg() == "set") {
      set = true;
    } else if (args.Positional() && set && target.empty()) {
      target = args.arg();
    } else {
      return args.Unknown();
    }
  }
  if (args.failed()) return kExitUsage;
  if (!set) {
    if (request.Fields() != 0)
      return args.Usage("settings are given with `vsncal cameras set ID|all`");
    return RunList(url, duration);
  }
  if (target.empty()) return args.Usage("set needs a camera id or `all`");
  int camera = kAllCameras;
  long long id = 0;
  if (target != "all") {
    if (!ParseInt64(target, &id) || id < 0 || id > kMaxCameraId)
      return args.Usage("camera '" + target + "' is neither an id 0..32767 nor `all`");
    camera = static_cast<int>(id);
  }
  if (request.Fields() == 0) return args.Usage("set needs at least one setting");
  return RunSet(url, camera, request, timeout);
}

const bool kRegistered = RegisterCommand(
    {"cameras", "list the edges on the network and change their settings", &RunCameras});

}  // namespace
}  // namespace vsn
