/* vsn.calib_status_t: round trip through the generated C code and the
 * checked decoder; truncated, extended, oversized and bad-state buffers
 * rejected by vsn_calib_status_check (under ASan). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "proto/vsn_check_calib_status.h"
#include "vsn_calib_status_t.h"

static void fill(vsn_calib_status_t *m, vsn_calib_camera_status_t *cams, int n) {
  memset(m, 0, sizeof(*m));
  m->trigger = 4321;
  m->t_realtime_us = 1767225600000000LL;
  m->t_host_us = 1767225600001234LL;
  m->generation = 2;
  m->sigma_px = 0.2f;
  m->false_alarms_per_hour = 1e-3f;
  m->num_cameras = (int16_t)n;
  m->cameras = cams;
  for (int i = 0; i < n; i++) {
    memset(&cams[i], 0, sizeof cams[i]);
    cams[i].camera = (int16_t)i;
    cams[i].state = (int8_t)(i % 5);
    cams[i].rms_px = 0.3f;
    cams[i].offset_px = 0.05f;
    cams[i].correction_deg = 0.5f;
    cams[i].correction_mm = 5.0f;
    cams[i].samples = 400;
    cams[i].state_since_us = 1767225600000000LL + i;
  }
}

static uint8_t *encode(const vsn_calib_status_t *m, int *len) {
  *len = vsn_calib_status_t_encoded_size(m);
  uint8_t *buf = malloc((size_t)*len + 64);
  assert_non_null(buf);
  assert_int_equal(vsn_calib_status_t_encode(buf, 0, *len, m), *len);
  return buf;
}

static void test_round_trip(void **state) {
  (void)state;
  vsn_calib_camera_status_t cams[64];
  vsn_calib_status_t m;
  fill(&m, cams, 8);
  int len = 0;
  uint8_t *buf = encode(&m, &len);
  assert_int_equal(len, 8 + 38 + 31 * 8);
  vsn_calib_status_t d;
  char err[128];
  assert_int_equal(vsn_calib_status_decode_checked(buf, len, &d, err, sizeof err), 0);
  assert_int_equal(d.num_cameras, 8);
  assert_int_equal(d.cameras[3].state, 3);
  assert_int_equal(d.generation, 2);
  vsn_calib_status_t_decode_cleanup(&d);
  free(buf);
}

static void test_rejects(void **state) {
  (void)state;
  vsn_calib_camera_status_t cams[65];
  vsn_calib_status_t m;
  fill(&m, cams, 4);
  int len = 0;
  uint8_t *buf = encode(&m, &len);
  char err[128];
  for (int n = 0; n < len; n++)
    assert_int_equal(vsn_calib_status_check(buf, n, err, sizeof err), -1);
  assert_int_equal(vsn_calib_status_check(buf, len + 1, err, sizeof err), -1);
  buf[8 + 38 + 31 * 2 + 2] = 9; /* camera 2's state */
  assert_int_equal(vsn_calib_status_check(buf, len, err, sizeof err), -1);
  assert_non_null(strstr(err, "state"));
  buf[8] ^= 0x55; /* no longer matters: the fingerprint */
  buf[0] ^= 0x01;
  assert_int_equal(vsn_calib_status_check(buf, len, err, sizeof err), -1);
  free(buf);
  fill(&m, cams, 65);
  buf = encode(&m, &len);
  assert_int_equal(vsn_calib_status_check(buf, len, err, sizeof err), -1);
  assert_non_null(strstr(err, "num_cameras"));
  free(buf);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_round_trip),
      cmocka_unit_test(test_rejects),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
