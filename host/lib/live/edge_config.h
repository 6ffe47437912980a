// The host's side of the edges' settings: a vsn.edge_config_t built,
// checked and encoded (channel VSN_CONFIG_<id>, or VSN_CONFIG_all for every
// edge), and what an edge's status says about it (applied, refused,
// pending). Used by `vsncal cameras set`; no LCM here.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "host/lib/live/lcm_input.h"

namespace vsn {

constexpr int kAllCameras = -1;  // vsn.edge_config_t ALL_CAMERAS

// The settings to change; unset ones stay as they are on the edge.
struct EdgeConfigRequest {
  std::optional<int> threshold;      // DN (8-bit), 0..255
  std::optional<int> min_area;       // pixels, >= 1
  std::optional<int> max_area;       // pixels, 0 = no limit
  std::optional<int> exposure_us;    // microseconds, 1..10000000
  std::optional<double> gain;        // driver units, (0, 1e6]
  std::optional<double> frame_rate;  // frames/s, (0, 10000]
  int mask = 0;                      // 0, or vsn.edge_config_t MASK_LEARN / MASK_CLEAR
  int save = 0;                      // 0, or SAVE_START / SAVE_STOP

  // The vsn.edge_config_t FIELD_* bits of what is set.
  int32_t Fields() const;
};

// "VSN_CONFIG_3", or "VSN_CONFIG_all" for kAllCameras.
std::string EdgeConfigChannel(int camera_id);

// A sequence number that increases across runs: CLOCK_REALTIME in µs.
int64_t EdgeConfigSequenceNow();

// The encoded message, checked as the edge will check it. False with a
// one-line *error when the request is empty or a value is out of range.
bool EncodeEdgeConfig(const EdgeConfigRequest& request, int camera_id, int64_t sequence,
                      std::vector<uint8_t>* bytes, std::string* error);

// "threshold, exposure" for FIELD_* bits.
std::string EdgeConfigFieldNames(int32_t fields);

enum class EdgeConfigOutcome {
  kPending,     // the edge has not handled this sequence yet
  kApplied,     // handled, every field requested applied
  kRefused,     // handled, some field requested refused (see status.refused)
  kSuperseded,  // the edge handled a newer config since
};
EdgeConfigOutcome OutcomeOf(const EdgeStatus& status, int64_t sequence, int32_t fields);

// One line of the settings in force: "threshold 60, area 2..400 px,
// exposure 400 us, gain 1, rate 100/s, mask none".
std::string EdgeSettingsText(const EdgeStatus& status);
// "streaming", "reconnecting", "stopped".
std::string EdgeStateName(int state);

}  // namespace vsn
