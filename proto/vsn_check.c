/* Bounds-checked walk over encoded vsn messages; see vsn_check.h. */
#include "proto/vsn_check.h"

#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "vsn_blob_list_t.h"
#include "vsn_edge_status_t.h"

/* Encoded sizes of the fixed parts (big-endian, no padding). */
enum {
  FINGERPRINT_BYTES = 8,
  BLOB_LIST_FIXED_BYTES = 50, /* camera_id .. num_blobs */
  BLOB_BYTES = 32,
};

typedef struct {
  const uint8_t *buf;
  int len;
  int pos;
} reader_t;

static void set_err(char *err, int errlen, const char *msg, int value) {
  if (err && errlen > 0) snprintf(err, (size_t)errlen, msg, value);
}

static int reader_skip(reader_t *r, int n) {
  if (n < 0 || r->len - r->pos < n) return -1;
  r->pos += n;
  return 0;
}

static int64_t read_be(const uint8_t *p, int n) {
  uint64_t v = 0;
  for (int i = 0; i < n; i++) v = (v << 8) | p[i];
  /* sign-extend */
  if (n < 8 && (v & ((uint64_t)1 << (8 * n - 1)))) v |= ~(uint64_t)0 << (8 * n);
  return (int64_t)v;
}

static int check_fingerprint(reader_t *r, int64_t expected, char *err, int errlen) {
  if (r->len < FINGERPRINT_BYTES) {
    set_err(err, errlen, "message of %d bytes is shorter than its fingerprint", r->len);
    return -1;
  }
  if (read_be(r->buf, 8) != expected) {
    set_err(err, errlen, "wrong fingerprint (not this message type)%.0d", 0);
    return -1;
  }
  r->pos = FINGERPRINT_BYTES;
  return 0;
}

/* A string: int32 length including the NUL, then the bytes. */
static int check_string(reader_t *r, const char *field, char *err, int errlen) {
  if (r->len - r->pos < 4) {
    set_err(err, errlen, "truncated before a string length at byte %d", r->pos);
    return -1;
  }
  int64_t n = read_be(r->buf + r->pos, 4);
  r->pos += 4;
  if (n < 1 || n > r->len - r->pos) {
    if (err && errlen > 0)
      snprintf(err, (size_t)errlen, "string %s has length %lld beyond the payload", field,
               (long long)n);
    return -1;
  }
  if (r->buf[r->pos + n - 1] != 0 || memchr(r->buf + r->pos, 0, (size_t)n - 1) != NULL) {
    if (err && errlen > 0) snprintf(err, (size_t)errlen, "string %s is not NUL-terminated", field);
    return -1;
  }
  r->pos += (int)n;
  return 0;
}

int vsn_blob_list_check(const void *buf, int len, char *err, int errlen) {
  reader_t r = {buf, len, 0};
  if (!buf || len < 0) {
    set_err(err, errlen, "no buffer%.0d", 0);
    return -1;
  }
  if (check_fingerprint(&r, __vsn_blob_list_t_get_hash(), err, errlen) < 0) return -1;
  if (reader_skip(&r, BLOB_LIST_FIXED_BYTES) < 0) {
    set_err(err, errlen, "truncated header: %d bytes", len);
    return -1;
  }
  int n = (int)read_be(r.buf + r.pos - 2, 2);
  if (n < 0 || n > VSN_BLOB_LIST_T_MAX_BLOBS) {
    set_err(err, errlen, "num_blobs %d outside 0..40", n);
    return -1;
  }
  if (len != r.pos + n * BLOB_BYTES) {
    set_err(err, errlen, "payload of %d bytes does not match num_blobs", len);
    return -1;
  }
  return 0;
}

int vsn_edge_status_check(const void *buf, int len, char *err, int errlen) {
  reader_t r = {buf, len, 0};
  if (!buf || len < 0) {
    set_err(err, errlen, "no buffer%.0d", 0);
    return -1;
  }
  if (check_fingerprint(&r, __vsn_edge_status_t_get_hash(), err, errlen) < 0) return -1;
  /* camera_id 2, t_realtime_us 8, state 1, fps 4, frames, dropped, errors, reconnects 8 each */
  if (reader_skip(&r, 2 + 8 + 1 + 4 + 4 * 8) < 0) goto truncated;
  if (check_string(&r, "source", err, errlen) < 0) return -1;
  if (check_string(&r, "pixel_format", err, errlen) < 0) return -1;
  /* width, height, threshold 2 each; min_area, max_area 4; max_elongation 4;
   * max_blobs 2; exposure_us, gain, frame_rate 4 each */
  if (reader_skip(&r, 2 + 2 + 2 + 4 + 4 + 4 + 2 + 4 + 4 + 4) < 0) goto truncated;
  if (check_string(&r, "version", err, errlen) < 0) return -1;
  if (check_string(&r, "message", err, errlen) < 0) return -1;
  /* mask_state, saving_frames 1 each; config_sequence 8; configs_applied,
   * configs_refused, configs_malformed, refused_fields 4 each */
  if (reader_skip(&r, 1 + 1 + 8 + 4 * 4) < 0) goto truncated;
  if (check_string(&r, "refused", err, errlen) < 0) return -1;
  if (r.pos != len) {
    set_err(err, errlen, "%d trailing bytes", len - r.pos);
    return -1;
  }
  return 0;
truncated:
  set_err(err, errlen, "truncated at byte %d", r.pos);
  return -1;
}

int vsn_blob_list_decode_checked(const void *buf, int len, vsn_blob_list_t *msg, char *err,
                                 int errlen) {
  if (vsn_blob_list_check(buf, len, err, errlen) < 0) return -1;
  if (vsn_blob_list_t_decode(buf, 0, len, msg) != len) {
    set_err(err, errlen, "decode failed%.0d", 0);
    return -1;
  }
  return 0;
}

int vsn_edge_status_decode_checked(const void *buf, int len, vsn_edge_status_t *msg, char *err,
                                   int errlen) {
  if (vsn_edge_status_check(buf, len, err, errlen) < 0) return -1;
  if (vsn_edge_status_t_decode(buf, 0, len, msg) != len) {
    set_err(err, errlen, "decode failed%.0d", 0);
    return -1;
  }
  return 0;
}
