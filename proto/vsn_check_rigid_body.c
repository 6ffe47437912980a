/* Bounds-checked walk over an encoded vsn.rigid_body_t; see vsn_check_rigid_body.h. */
#include "proto/vsn_check_rigid_body.h"

#include <stdint.h>
#include <stdio.h>

#include "vsn_rigid_body_t.h"

/* Encoded sizes (big-endian, no padding). */
enum {
  RB_FINGERPRINT_BYTES = 8,
  RB_FIXED_BYTES = 8 + 8 + 8 + 4 + 2 + 2,                            /* trigger .. num_bodies */
  RB_BODY_BYTES = 2 + 4 + 4 + 3 * 4 + 4 * 4 + 2 * 4 + 2 + 4 + 2 + 8, /* one rigid_body_pose_t */
};

static void rb_set_err(char *err, int errlen, const char *msg, int value) {
  if (err && errlen > 0) snprintf(err, (size_t)errlen, msg, value);
}

static int64_t rb_read_be(const uint8_t *p, int n) {
  uint64_t v = 0;
  for (int i = 0; i < n; i++) v = (v << 8) | p[i];
  if (n < 8 && (v & ((uint64_t)1 << (8 * n - 1)))) v |= ~(uint64_t)0 << (8 * n);
  return (int64_t)v;
}

int vsn_rigid_body_check(const void *buf, int len, char *err, int errlen) {
  const uint8_t *b = buf;
  if (!buf || len < 0) {
    rb_set_err(err, errlen, "no buffer%.0d", 0);
    return -1;
  }
  if (len < RB_FINGERPRINT_BYTES) {
    rb_set_err(err, errlen, "message of %d bytes is shorter than its fingerprint", len);
    return -1;
  }
  if (rb_read_be(b, 8) != __vsn_rigid_body_t_get_hash()) {
    rb_set_err(err, errlen, "wrong fingerprint (not vsn.rigid_body_t)%.0d", 0);
    return -1;
  }
  if (len < RB_FINGERPRINT_BYTES + RB_FIXED_BYTES) {
    rb_set_err(err, errlen, "truncated header: %d bytes", len);
    return -1;
  }
  const int n = (int)rb_read_be(b + RB_FINGERPRINT_BYTES + RB_FIXED_BYTES - 2, 2);
  if (n < 0 || n > VSN_RIGID_BODY_T_MAX_BODIES) {
    rb_set_err(err, errlen, "num_bodies %d outside 0..16", n);
    return -1;
  }
  if (len != RB_FINGERPRINT_BYTES + RB_FIXED_BYTES + n * RB_BODY_BYTES) {
    rb_set_err(err, errlen, "payload of %d bytes does not match num_bodies", len);
    return -1;
  }
  return 0;
}

int vsn_rigid_body_decode_checked(const void *buf, int len, vsn_rigid_body_t *msg, char *err,
                                  int errlen) {
  if (vsn_rigid_body_check(buf, len, err, errlen) < 0) return -1;
  if (vsn_rigid_body_t_decode(buf, 0, len, msg) != len) {
    rb_set_err(err, errlen, "decode failed%.0d", 0);
    return -1;
  }
  return 0;
}
