/* Round trips of every vsn LCM message type through the generated C code,
 * the largest message against the one-datagram budget, and truncated and
 * corrupted buffers rejected by the checked decoders (under ASan). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "proto/vsn_check.h"
#include "vsn_blob_list_t.h"
#include "vsn_edge_status_t.h"

/* LCM 1.3 sends a message unfragmented when channel + NUL + payload < 1400. */
enum { LCM_SHORT_MESSAGE_MAX = 1400, LONGEST_CHANNEL = 16 /* "VSN_BLOBS_32767" + slack */ };

static void fill_list(vsn_blob_list_t *m, vsn_blob_t *blobs, int n) {
  memset(m, 0, sizeof(*m));
  m->camera_id = 7;
  m->sequence = 123456789012LL;
  m->t_mono_us = 987654321LL;
  m->t_realtime_us = 1765500000000000LL;
  m->exposure_us = 500;
  m->gain = 2.5f;
  m->width = 1280;
  m->height = 1024;
  m->threshold = 40;
  m->flags = VSN_BLOB_LIST_T_FLAG_FRAMES_DROPPED;
  m->frames_dropped = 3;
  m->num_blobs = (int16_t)n;
  m->blobs = blobs;
  for (int i = 0; i < n; i++) {
    blobs[i].u = 10.25f + (float)i;
    blobs[i].v = 20.5f - (float)i;
    blobs[i].area = 30 + i;
    blobs[i].intensity = 1000.0f * (float)i;
    blobs[i].peak = 65535 - i;
    blobs[i].mxx = 1.5f;
    blobs[i].mxy = -0.25f;
    blobs[i].myy = 2.0f;
  }
}

static uint8_t *encode_list(const vsn_blob_list_t *m, int *len) {
  *len = vsn_blob_list_t_encoded_size(m);
  uint8_t *buf = malloc((size_t)*len);
  assert_non_null(buf);
  assert_int_equal(vsn_blob_list_t_encode(buf, 0, *len, m), *len);
  return buf;
}

static void test_blob_list_round_trip(void **state) {
  (void)state;
  for (int n = 0; n <= VSN_BLOB_LIST_T_MAX_BLOBS; n += 5) {
    vsn_blob_t blobs[VSN_BLOB_LIST_T_MAX_BLOBS];
    vsn_blob_list_t m, d;
    fill_list(&m, blobs, n);
    int len;
    uint8_t *buf = encode_list(&m, &len);
    assert_int_equal(len, 8 + 50 + 32 * n);
    char err[128];
    assert_int_equal(vsn_blob_list_decode_checked(buf, len, &d, err, sizeof err), 0);
    assert_int_equal(d.camera_id, m.camera_id);
    assert_true(d.sequence == m.sequence && d.t_mono_us == m.t_mono_us &&
                d.t_realtime_us == m.t_realtime_us);
    assert_int_equal(d.exposure_us, m.exposure_us);
    assert_true(d.gain == m.gain);
    assert_int_equal(d.width, m.width);
    assert_int_equal(d.height, m.height);
    assert_int_equal(d.threshold, m.threshold);
    assert_int_equal(d.flags, m.flags);
    assert_int_equal(d.frames_dropped, m.frames_dropped);
    assert_int_equal(d.num_blobs, n);
    for (int i = 0; i < n; i++) {
      assert_memory_equal(&d.blobs[i], &m.blobs[i], sizeof(vsn_blob_t));
    }
    vsn_blob_list_t_decode_cleanup(&d);
    free(buf);
  }
}

static void test_largest_blob_list_fits_one_datagram(void **state) {
  (void)state;
  vsn_blob_t blobs[VSN_BLOB_LIST_T_MAX_BLOBS];
  vsn_blob_list_t m;
  fill_list(&m, blobs, VSN_BLOB_LIST_T_MAX_BLOBS);
  int len = vsn_blob_list_t_encoded_size(&m);
  assert_true(LONGEST_CHANNEL + 1 + len < LCM_SHORT_MESSAGE_MAX);
}

static void test_blob_list_truncated(void **state) {
  (void)state;
  vsn_blob_t blobs[12];
  vsn_blob_list_t m, d;
  fill_list(&m, blobs, 12);
  int len;
  uint8_t *full = encode_list(&m, &len);
  char err[128];
  for (int cut = 0; cut < len; cut++) {
    /* an exact-size heap copy so ASan sees any read past the end */
    uint8_t *buf = malloc(cut > 0 ? (size_t)cut : 1);
    memcpy(buf, full, (size_t)cut);
    assert_int_not_equal(vsn_blob_list_decode_checked(buf, cut, &d, err, sizeof err), 0);
    /* (the generated decoder alone refuses it too, but leaks the blob array
     * it allocated before failing: one more reason to check first) */
    free(buf);
  }
  free(full);
}

static void test_blob_list_corrupted(void **state) {
  (void)state;
  vsn_blob_t blobs[3];
  vsn_blob_list_t m, d;
  fill_list(&m, blobs, 3);
  int len;
  uint8_t *buf = encode_list(&m, &len);
  char err[128];
  /* wrong fingerprint */
  buf[0] ^= 0x55;
  assert_int_not_equal(vsn_blob_list_decode_checked(buf, len, &d, err, sizeof err), 0);
  assert_non_null(strstr(err, "fingerprint"));
  buf[0] ^= 0x55;
  /* num_blobs negative, too large, and larger than the payload */
  const int count_at = 8 + 48;
  const int16_t bad[] = {-1, -32768, VSN_BLOB_LIST_T_MAX_BLOBS + 1, 4, 32767};
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    buf[count_at] = (uint8_t)((uint16_t)bad[i] >> 8);
    buf[count_at + 1] = (uint8_t)((uint16_t)bad[i] & 0xff);
    assert_int_not_equal(vsn_blob_list_decode_checked(buf, len, &d, err, sizeof err), 0);
  }
  buf[count_at] = 0;
  buf[count_at + 1] = 3;
  assert_int_equal(vsn_blob_list_decode_checked(buf, len, &d, err, sizeof err), 0);
  vsn_blob_list_t_decode_cleanup(&d);
  /* trailing garbage */
  uint8_t *longer = calloc((size_t)len + 5, 1);
  memcpy(longer, buf, (size_t)len);
  assert_int_not_equal(vsn_blob_list_decode_checked(longer, len + 5, &d, err, sizeof err), 0);
  free(longer);
  free(buf);
}

static void fill_status(vsn_edge_status_t *s, char *source, char *fmt, char *ver, char *msg) {
  memset(s, 0, sizeof(*s));
  s->camera_id = 3;
  s->t_realtime_us = 1765500000000000LL;
  s->state = VSN_EDGE_STATUS_T_STATE_RECONNECTING;
  s->fps = 100.0f;
  s->frames = 1000;
  s->frames_dropped = 2;
  s->errors = 1;
  s->reconnects = 1;
  s->source = source;
  s->pixel_format = fmt;
  s->width = 640;
  s->height = 480;
  s->threshold = 50;
  s->min_area = 4;
  s->max_area = 5000;
  s->max_elongation = 3.0f;
  s->max_blobs = 40;
  s->exposure_us = 800;
  s->gain = 1.0f;
  s->frame_rate = 100.0f;
  s->version = ver;
  s->message = msg;
  s->mask_state = VSN_EDGE_STATUS_T_MASK_IN_FORCE;
  s->config_sequence = 1767225600000000LL;
  s->configs_applied = 2;
  s->configs_refused = 1;
  s->configs_malformed = 5;
  s->refused_fields = 8;
  s->refused = msg;
}

static void test_edge_status_round_trip_and_corruption(void **state) {
  (void)state;
  char source[] = "/dev/video0", fmt[] = "GREY", ver[] = "0.1.0", msg[] = "EIO: retrying in 1 s";
  vsn_edge_status_t s, d;
  fill_status(&s, source, fmt, ver, msg);
  int len = vsn_edge_status_t_encoded_size(&s);
  uint8_t *buf = malloc((size_t)len);
  assert_int_equal(vsn_edge_status_t_encode(buf, 0, len, &s), len);
  char err[128];
  assert_int_equal(vsn_edge_status_decode_checked(buf, len, &d, err, sizeof err), 0);
  assert_int_equal(d.camera_id, 3);
  assert_int_equal(d.state, VSN_EDGE_STATUS_T_STATE_RECONNECTING);
  assert_string_equal(d.source, source);
  assert_string_equal(d.pixel_format, fmt);
  assert_string_equal(d.version, ver);
  assert_string_equal(d.message, msg);
  assert_int_equal(d.max_blobs, 40);
  assert_true(d.frame_rate == 100.0f);
  assert_int_equal(d.configs_malformed, 5);
  assert_int_equal(d.refused_fields, 8);
  assert_string_equal(d.refused, msg);
  vsn_edge_status_t_decode_cleanup(&d);

  for (int cut = 0; cut < len; cut++) {
    uint8_t *t = malloc(cut > 0 ? (size_t)cut : 1);
    memcpy(t, buf, (size_t)cut);
    assert_int_not_equal(vsn_edge_status_decode_checked(t, cut, &d, err, sizeof err), 0);
    free(t);
  }
  /* the first string's length field: 8 + 2 + 8 + 1 + 4 + 32 */
  const int str_at = 8 + 47;
  const uint32_t bad_lengths[] = {0, 0x7fffffff, 0x80000000u, 1000, 5};
  for (size_t i = 0; i < sizeof bad_lengths / sizeof bad_lengths[0]; i++) {
    uint8_t *t = malloc((size_t)len);
    memcpy(t, buf, (size_t)len);
    t[str_at] = (uint8_t)(bad_lengths[i] >> 24);
    t[str_at + 1] = (uint8_t)(bad_lengths[i] >> 16);
    t[str_at + 2] = (uint8_t)(bad_lengths[i] >> 8);
    t[str_at + 3] = (uint8_t)bad_lengths[i];
    assert_int_not_equal(vsn_edge_status_decode_checked(t, len, &d, err, sizeof err), 0);
    free(t);
  }
  free(buf);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_blob_list_round_trip),
      cmocka_unit_test(test_largest_blob_list_fits_one_datagram),
      cmocka_unit_test(test_blob_list_truncated),
      cmocka_unit_test(test_blob_list_corrupted),
      cmocka_unit_test(test_edge_status_round_trip_and_corruption),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
