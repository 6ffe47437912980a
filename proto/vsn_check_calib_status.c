/* Bounds-checked walk over an encoded vsn.calib_status_t; see vsn_check_calib_status.h. */
#include "proto/vsn_check_calib_status.h"

#include <stdint.h>
#include <stdio.h>

#include "vsn_calib_status_t.h"

/* Encoded sizes (big-endian, no padding). */
enum {
  CS_FINGERPRINT_BYTES = 8,
  CS_FIXED_BYTES = 8 + 8 + 8 + 4 + 4 + 4 + 2, /* trigger .. num_cameras */
  CS_CAMERA_BYTES = 2 + 1 + 4 * 4 + 4 + 8,    /* one calib_camera_status_t */
  CS_STATE_OFFSET = 2,                        /* state inside a camera entry */
};

static void cs_set_err(char *err, int errlen, const char *msg, int value) {
  if (err && errlen > 0) snprintf(err, (size_t)errlen, msg, value);
}

static int64_t cs_read_be(const uint8_t *p, int n) {
  uint64_t v = 0;
  for (int i = 0; i < n; i++) v = (v << 8) | p[i];
  if (n < 8 && (v & ((uint64_t)1 << (8 * n - 1)))) v |= ~(uint64_t)0 << (8 * n);
  return (int64_t)v;
}

int vsn_calib_status_check(const void *buf, int len, char *err, int errlen) {
  const uint8_t *b = buf;
  if (!buf || len < 0) {
    cs_set_err(err, errlen, "no buffer%.0d", 0);
    return -1;
  }
  if (len < CS_FINGERPRINT_BYTES) {
    cs_set_err(err, errlen, "message of %d bytes is shorter than its fingerprint", len);
    return -1;
  }
  if (cs_read_be(b, 8) != __vsn_calib_status_t_get_hash()) {
    cs_set_err(err, errlen, "wrong fingerprint (not vsn.calib_status_t)%.0d", 0);
    return -1;
  }
  if (len < CS_FINGERPRINT_BYTES + CS_FIXED_BYTES) {
    cs_set_err(err, errlen, "truncated header: %d bytes", len);
    return -1;
  }
  const int n = (int)cs_read_be(b + CS_FINGERPRINT_BYTES + CS_FIXED_BYTES - 2, 2);
  if (n < 0 || n > VSN_CALIB_STATUS_T_MAX_CAMERAS) {
    cs_set_err(err, errlen, "num_cameras %d outside 0..64", n);
    return -1;
  }
  if (len != CS_FINGERPRINT_BYTES + CS_FIXED_BYTES + n * CS_CAMERA_BYTES) {
    cs_set_err(err, errlen, "payload of %d bytes does not match num_cameras", len);
    return -1;
  }
  for (int i = 0; i < n; i++) {
    const int s = (int)(int8_t)
        b[CS_FINGERPRINT_BYTES + CS_FIXED_BYTES + i * CS_CAMERA_BYTES + CS_STATE_OFFSET];
    if (s < 0 || s > 4) {
      cs_set_err(err, errlen, "camera state %d outside 0..4", s);
      return -1;
    }
  }
  return 0;
}

int vsn_calib_status_decode_checked(const void *buf, int len, vsn_calib_status_t *msg, char *err,
                                    int errlen) {
  if (vsn_calib_status_check(buf, len, err, errlen) < 0) return -1;
  if (vsn_calib_status_t_decode(buf, 0, len, msg) != len) {
    cs_set_err(err, errlen, "decode failed%.0d", 0);
    return -1;
  }
  return 0;
}
