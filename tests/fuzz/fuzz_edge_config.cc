// Fuzzes the host's configs as an edge receives them: the checked decoder
// of vsn.edge_config_t, then config_handle() of edge/config.c on the same
// bytes (on a per-camera and on the broadcast channel). A buffer that passes
// the check must re-encode to exactly the same bytes and satisfy every range;
// config_handle() must leave a valid detector config, and apply nothing
// from a buffer the check refuses.
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <initializer_list>

extern "C" {
#include "edge/config.h"
#include "proto/vsn_check_edge_config.h"
#include "vsn_edge_config_t.h"
}
#include "vsn/edge_config_t.hpp"

namespace {

void Require(bool ok) {
  if (!ok) std::abort();
}

int SetExposure(void*, int32_t us, char*, int) {
  return us > 100000 ? -22 : 0;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > 1 << 12) return 0;
  const int len = static_cast<int>(size);
  char err[128];
  vsn_edge_config_t c;
  const bool valid = vsn_edge_config_decode_checked(data, len, &c, err, sizeof err) == 0;
  if (valid) {
    Require(len == VSN_EDGE_CONFIG_BYTES);
    Require(c.fields != 0 && (c.fields & ~VSN_EDGE_CONFIG_T_FIELDS_ALL) == 0 && c.sequence > 0);
    uint8_t out[VSN_EDGE_CONFIG_BYTES];
    Require(vsn_edge_config_t_encode(out, 0, len, &c) == len);
    Require(std::memcmp(out, data, size) == 0);
    vsn::edge_config_t cpp;
    Require(cpp.decode(data, 0, len) == len);
    Require(cpp.encode(out, 0, len) == len && std::memcmp(out, data, size) == 0);
  }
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
