/* A valid vsn.edge_config_t for the tests of its checked decoder
 * (tests/proto/test_edge_config.c) and of the edge's handling of it
 * (tests/edge/test_config.c): every value in range, so that a test sets only
 * what it is about. */
#pragma once

#include <stdint.h>
#include <string.h>

#include "vsn_edge_config_t.h"

static inline vsn_edge_config_t edge_config_example(int cam, int64_t seq, int32_t fields) {
  vsn_edge_config_t m;
  memset(&m, 0, sizeof(m));
  m.camera_id = (int16_t)cam;
  m.sequence = seq;
  m.fields = fields;
  m.threshold = 120;
  m.min_area = 3;
  m.max_area = 50;
  m.exposure_us = 400;
  m.gain = 2;
  m.frame_rate = 30;
  m.mask_command = VSN_EDGE_CONFIG_T_MASK_LEARN;
  m.save_command = VSN_EDGE_CONFIG_T_SAVE_START;
  return m;
}
