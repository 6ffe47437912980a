// Fuzzes the host's configs as an edge receives them: the checked decoder
// of vsn.edge_config_t (checked_roundtrip.h: a buffer that passes the check
// re-encodes to exactly the same bytes and satisfies every range), then
// config_handle() of edge/config.c on the same bytes (on a per-camera and on
// the broadcast channel): it must leave a valid detector config, and apply
// nothing from a buffer the check refuses.
#include <cstdint>
#include <cstring>
#include <initializer_list>

extern "C" {
#include "edge/config.h"
#include "proto/vsn_check_edge_config.h"
#include "vsn_edge_config_t.h"
}
#include "tests/fuzz/checked_roundtrip.h"
#include "vsn/edge_config_t.hpp"

namespace {

using vsn_fuzz::Require;

int SetExposure(void*, int32_t us, char*, int) {
  return us > 100000 ? -22 : 0;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > 1 << 12) return 0;
  const int len = static_cast<int>(size);
  const vsn_fuzz::CCodec<vsn_edge_config_t> codec = {
      vsn_edge_config_decode_checked, vsn_edge_config_t_encoded_size, vsn_edge_config_t_encode,
      vsn_edge_config_t_decode_cleanup};
  const bool valid = vsn_fuzz::CheckedRoundTrip<vsn::edge_config_t>(
      codec, data, len, [len](const vsn_edge_config_t& c) {
        Require(len == VSN_EDGE_CONFIG_BYTES);
        Require(c.fields != 0 && (c.fields & ~VSN_EDGE_CONFIG_T_FIELDS_ALL) == 0 && c.sequence > 0);
      });
  for (const char* channel : {"VSN_CONFIG_3", "VSN_CONFIG_all"}) {
    config_t cf;
    config_init(&cf, nullptr, 3);
    blobs_config_t det = blobs_config_default();
    int32_t exposure = 0;
    float gain = 0, rate = 0;
    config_target_t t{};
    t.det = &det;
    t.exposure_us = &exposure;
    t.gain = &gain;
    t.frame_rate = &rate;
    t.set_exposure = SetExposure;
    const int rc = config_handle(&cf, channel, data, len, &t);
    Require(blobs_config_check(&det, nullptr, 0) == 0);
    if (!valid) {
      Require(rc == CONFIG_MALFORMED && cf.malformed == 1 && cf.applied == 0);
      const blobs_config_t d0 = blobs_config_default();
      Require(det.threshold == d0.threshold && det.min_area == d0.min_area &&
              det.max_area == d0.max_area && exposure == 0);
    }
    if (rc == CONFIG_APPLIED) {
      // A second time: a harmless repeat.
      const blobs_config_t before = det;
      Require(config_handle(&cf, channel, data, len, &t) == CONFIG_IGNORED);
      Require(std::memcmp(&before, &det, sizeof det) == 0 && cf.applied == 1);
    }
  }
  return 0;
}
