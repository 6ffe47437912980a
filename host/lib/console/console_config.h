// The live page's camera settings (POST /config of `vsncal capture --http`):
// the form's body parsed into a vsn.edge_config_t request (built and encoded
// by edge_config.h, the encoder `vsncal cameras set` uses), published on an
// lcm_t of its own on the capture's URL (so the capture thread, which owns
// the receiving one, is never waited for), and the configs sent remembered
// for the page, which shows each one's outcome from the edges' next statuses.
#pragma once

#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include "host/lib/live/edge_config.h"

typedef struct _lcm_t lcm_t;

namespace vsn {

// A POST /config body, application/x-www-form-urlencoded:
//   camera=ID|all and at least one of threshold=N, min_area=N, max_area=N,
//   exposure_us=N, gain=G, frame_rate=F, mask=learn|clear
// (empty values are ignored: the form's blank fields). False with a one-line
// *error on an unknown key, a repeated key, a value that is not a number, a
// camera outside 0..num_cameras-1, or no setting. Ranges are checked by
// EncodeEdgeConfig (the edge's own check).
bool ParseConfigForm(const std::string& body, int num_cameras, int* camera,
                     EdgeConfigRequest* request, std::string* error);

struct SentEdgeConfig {
  int camera = kAllCameras;  // or kAllCameras
  int64_t sequence = 0;
  int32_t fields = 0;  // vsn.edge_config_t FIELD_*
};

class ConsoleConfigSender {
 public:
  ConsoleConfigSender() = default;
  ~ConsoleConfigSender();
  ConsoleConfigSender(const ConsoleConfigSender&) = delete;
  ConsoleConfigSender& operator=(const ConsoleConfigSender&) = delete;

  // A publishing lcm_t on url (it subscribes to nothing). False with *error.
  bool Open(const std::string& url, int num_cameras, std::string* error);
  // One POST /config (called on a server thread): parsed, encoded and
  // published. The HTTP status: 200 with *reply one line of JSON
  // {"camera":..,"sequence":..,"fields":".."}, 400 with *reply the reason,
  // 500 when LCM refuses to send.
  int Handle(const std::string& body, std::string* reply);
  // The configs sent, oldest first (the last kKept).
  std::vector<SentEdgeConfig> Sent() const;
  static constexpr size_t kKept = 8;

 private:
  lcm_t* lcm_ = nullptr;
  int num_cameras_ = 0;
  mutable std::mutex mu_;  // guards sent_, last_sequence_ and the publishing
  std::vector<SentEdgeConfig> sent_;
  int64_t last_sequence_ = 0;
};

}  // namespace vsn
