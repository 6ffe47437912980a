/* Checked decoder of vsn.edge_config_t; see vsn_check_edge_config.h. */
#include "proto/vsn_check_edge_config.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>

#include "vsn_edge_config_t.h"

static int ec_fail(char *err, int errlen, const char *msg, long long value) {
  if (err && errlen > 0) snprintf(err, (size_t)errlen, msg, value);
  return -1;
}

static int64_t ec_read_be64(const uint8_t *p) {
  uint64_t v = 0;
  for (int i = 0; i < 8; i++) v = (v << 8) | p[i];
  return (int64_t)v;
}

int vsn_edge_config_check(const void *buf, int len, char *err, int errlen) {
  if (!buf || len < 0) return ec_fail(err, errlen, "no buffer%.0lld", 0);
  if (len < 8)
    return ec_fail(err, errlen, "message of %lld bytes is shorter than its fingerprint", len);
  if (ec_read_be64(buf) != __vsn_edge_config_t_get_hash())
    return ec_fail(err, errlen, "wrong fingerprint (not vsn.edge_config_t)%.0lld", 0);
  if (len != VSN_EDGE_CONFIG_BYTES)
    return ec_fail(err, errlen, "message of %lld bytes, vsn.edge_config_t has 46", len);
  return 0;
}

int vsn_edge_config_check_values(const vsn_edge_config_t *m, char *err, int errlen) {
  if (m->camera_id < 0 && m->camera_id != VSN_EDGE_CONFIG_T_ALL_CAMERAS)
    return ec_fail(err, errlen, "camera_id %lld is neither 0..32767 nor ALL_CAMERAS", m->camera_id);
  if (m->sequence <= 0)
    return ec_fail(err, errlen, "sequence %lld is not > 0", (long long)m->sequence);
  const int32_t f = m->fields;
  if (f == 0) return ec_fail(err, errlen, "no field set%.0lld", 0);
  if (f & ~VSN_EDGE_CONFIG_T_FIELDS_ALL)
    return ec_fail(err, errlen, "unknown field bits 0x%llx",
                   (long long)(f & ~VSN_EDGE_CONFIG_T_FIELDS_ALL));
  if ((f & VSN_EDGE_CONFIG_T_FIELD_THRESHOLD) &&
      (m->threshold < 0 || m->threshold > VSN_EDGE_CONFIG_MAX_THRESHOLD))
    return ec_fail(err, errlen, "threshold %lld outside 0..255", m->threshold);
  if ((f & VSN_EDGE_CONFIG_T_FIELD_MIN_AREA) && m->min_area < 1)
    return ec_fail(err, errlen, "min_area %lld is not >= 1", m->min_area);
  if ((f & VSN_EDGE_CONFIG_T_FIELD_MAX_AREA) && m->max_area < 0)
    return ec_fail(err, errlen, "max_area %lld is negative", m->max_area);
  if ((f & VSN_EDGE_CONFIG_T_FIELD_MIN_AREA) && (f & VSN_EDGE_CONFIG_T_FIELD_MAX_AREA) &&
      m->max_area != 0 && m->max_area < m->min_area)
    return ec_fail(err, errlen, "max_area %lld is below min_area", m->max_area);
  if ((f & VSN_EDGE_CONFIG_T_FIELD_EXPOSURE) &&
      (m->exposure_us < 1 || m->exposure_us > VSN_EDGE_CONFIG_MAX_EXPOSURE_US))
    return ec_fail(err, errlen, "exposure_us %lld outside 1..10000000", m->exposure_us);
  /* The negated comparisons also refuse NaN. */
  if ((f & VSN_EDGE_CONFIG_T_FIELD_GAIN) && !(m->gain > 0 && m->gain <= VSN_EDGE_CONFIG_MAX_GAIN))
    return ec_fail(err, errlen, "gain is not in (0, 1e6]%.0lld", 0);
  if ((f & VSN_EDGE_CONFIG_T_FIELD_FRAME_RATE) &&
      !(m->frame_rate > 0 && m->frame_rate <= VSN_EDGE_CONFIG_MAX_FRAME_RATE))
    return ec_fail(err, errlen, "frame_rate is not in (0, 10000]%.0lld", 0);
  if ((f & VSN_EDGE_CONFIG_T_FIELD_MASK) && m->mask_command != VSN_EDGE_CONFIG_T_MASK_LEARN &&
      m->mask_command != VSN_EDGE_CONFIG_T_MASK_CLEAR)
    return ec_fail(err, errlen, "mask_command %lld is neither MASK_LEARN nor MASK_CLEAR",
                   m->mask_command);
  if ((f & VSN_EDGE_CONFIG_T_FIELD_SAVE_FRAMES) &&
      m->save_command != VSN_EDGE_CONFIG_T_SAVE_START &&
      m->save_command != VSN_EDGE_CONFIG_T_SAVE_STOP)
    return ec_fail(err, errlen, "save_command %lld is neither SAVE_START nor SAVE_STOP",
                   m->save_command);
  return 0;
}

int vsn_edge_config_decode_checked(const void *buf, int len, vsn_edge_config_t *msg, char *err,
                                   int errlen) {
  if (vsn_edge_config_check(buf, len, err, errlen) < 0) return -1;
  if (vsn_edge_config_t_decode(buf, 0, len, msg) != len)
    return ec_fail(err, errlen, "decode failed%.0lld", 0);
  return vsn_edge_config_check_values(msg, err, errlen);
}
