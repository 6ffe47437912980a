#include "host/lib/live/edge_config.h"

#include <cstdio>
#include <ctime>

#include "proto/vsn_check_edge_config.h"
#include "vsn/edge_config_t.hpp"
#include "vsn_edge_config_t.h"
#include "vsn/edge_status_t.hpp"
#include "proto/vsn_channels.h"

namespace vsn {

int32_t EdgeConfigRequest::Fields() const {
  int32_t f = 0;
  if (threshold) f |= edge_config_t::FIELD_THRESHOLD;
  if (min_area) f |= edge_config_t::FIELD_MIN_AREA;
  if (max_area) f |= edge_config_t::FIELD_MAX_AREA;
  if (exposure_us) f |= edge_config_t::FIELD_EXPOSURE;
  if (gain) f |= edge_config_t::FIELD_GAIN;
  if (frame_rate) f |= edge_config_t::FIELD_FRAME_RATE;
  if (mask) f |= edge_config_t::FIELD_MASK;
  if (save) f |= edge_config_t::FIELD_SAVE_FRAMES;
  return f;
}

std::string EdgeConfigChannel(int camera_id) {
  return camera_id == kAllCameras ? VSN_CHANNEL_CONFIG_ALL
                                  : VSN_CHANNEL_CONFIG_PREFIX + std::to_string(camera_id);
}

int64_t EdgeConfigSequenceNow() {
  struct timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}

bool EncodeEdgeConfig(const EdgeConfigRequest& r, int camera_id, int64_t sequence,
                      std::vector<uint8_t>* bytes, std::string* error) {
  edge_config_t m{};
  m.camera_id = static_cast<int16_t>(camera_id);
  m.sequence = sequence;
  m.fields = r.Fields();
  // Values out of the message's types are refused before they are narrowed.
  auto fits = [](long long v, long long lo, long long hi) { return v >= lo && v <= hi; };
  if (camera_id != kAllCameras && !fits(camera_id, 0, 32767)) {
    *error = "camera id " + std::to_string(camera_id) + " is not in 0..32767";
    return false;
  }
  if (r.threshold && !fits(*r.threshold, 0, 255)) {
    *error = "threshold " + std::to_string(*r.threshold) + " is not in 0..255";
    return false;
  }
  m.threshold = static_cast<int16_t>(r.threshold.value_or(0));
  m.min_area = r.min_area.value_or(0);
  m.max_area = r.max_area.value_or(0);
  m.exposure_us = r.exposure_us.value_or(0);
  m.gain = static_cast<float>(r.gain.value_or(0.0));
  m.frame_rate = static_cast<float>(r.frame_rate.value_or(0.0));
  m.mask_command = static_cast<int8_t>(r.mask);
  m.save_command = static_cast<int8_t>(r.save);
  bytes->assign(static_cast<size_t>(m.getEncodedSize()), 0);
  if (m.encode(bytes->data(), 0, static_cast<int>(bytes->size())) != VSN_EDGE_CONFIG_BYTES) {
    *error = "cannot encode vsn.edge_config_t";
    return false;
  }
  // The edge's own check, on the bytes it will receive.
  char err[128] = "";
  vsn_edge_config_t decoded;
  if (vsn_edge_config_decode_checked(bytes->data(), static_cast<int>(bytes->size()), &decoded, err,
                                     sizeof(err)) != 0) {
    *error = err;
    return false;
  }
  return true;
}

std::string EdgeConfigFieldNames(int32_t fields) {
  static const struct {
    int32_t bit;
    const char* name;
  } kNames[] = {{edge_config_t::FIELD_THRESHOLD, "threshold"},
                {edge_config_t::FIELD_MIN_AREA, "min area"},
                {edge_config_t::FIELD_MAX_AREA, "max area"},
                {edge_config_t::FIELD_EXPOSURE, "exposure"},
                {edge_config_t::FIELD_GAIN, "gain"},
                {edge_config_t::FIELD_FRAME_RATE, "frame rate"},
                {edge_config_t::FIELD_MASK, "mask"},
                {edge_config_t::FIELD_SAVE_FRAMES, "save frames"}};
  std::string out;
  for (const auto& n : kNames)
    if (fields & n.bit) out += (out.empty() ? "" : ", ") + std::string(n.name);
  return out;
}

EdgeConfigOutcome OutcomeOf(const EdgeStatus& s, int64_t sequence, int32_t fields) {
  if (!s.seen || s.config_sequence < sequence) return EdgeConfigOutcome::kPending;
  if (s.config_sequence > sequence) return EdgeConfigOutcome::kSuperseded;
  return (s.refused_fields & fields) ? EdgeConfigOutcome::kRefused : EdgeConfigOutcome::kApplied;
}

std::string EdgeStateName(int state) {
  switch (state) {
    case edge_status_t::STATE_STREAMING:
      return "streaming";
    case edge_status_t::STATE_RECONNECTING:
      return "reconnecting";
    case edge_status_t::STATE_STOPPED:
      return "stopped";
    default:
      return "state " + std::to_string(state);
  }
}

std::string EdgeSettingsText(const EdgeStatus& s) {
  char buf[256];
  const char* mask = s.mask_state == edge_status_t::MASK_IN_FORCE   ? "in force"
                     : s.mask_state == edge_status_t::MASK_LEARNING ? "learning"
                                                                    : "none";
  std::snprintf(
      buf, sizeof(buf), "threshold %d, area %d..%s px, exposure %s, gain %s, rate %s, mask %s%s",
      s.threshold, s.min_area, s.max_area > 0 ? std::to_string(s.max_area).c_str() : "any",
      s.exposure_us > 0 ? (std::to_string(s.exposure_us) + " us").c_str() : "default",
      s.gain > 0 ? std::to_string(s.gain).substr(0, 6).c_str() : "default",
      s.frame_rate > 0 ? (std::to_string(s.frame_rate).substr(0, 6) + "/s").c_str() : "default",
      mask, s.saving_frames ? ", saving frames" : "");
  return buf;
}

}  // namespace vsn
