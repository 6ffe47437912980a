/* vsn.rigid_body_t: round trip through the generated C code, MAX_BODIES
 * bodies against the one-datagram budget, and truncated, extended and
 * corrupted buffers rejected by vsn_rigid_body_check (under ASan). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "proto/vsn_check_rigid_body.h"
#include "vsn_rigid_body_t.h"

/* LCM 1.3 sends a message unfragmented when channel + NUL + payload < 1400. */
enum { LCM_SHORT_MESSAGE_MAX = 1400 };
static const char kChannel[] = "VSN_BODIES";

static void fill(vsn_rigid_body_t *m, vsn_rigid_body_pose_t *bodies, int n) {
  memset(m, 0, sizeof(*m));
  m->trigger = 1234567;
  m->t_realtime_us = 1767225600000000LL;
  m->t_host_us = 1767225600001234LL;
  m->flags = VSN_RIGID_BODY_T_FLAG_CAMERAS_MISSING;
  m->num_cameras_present = 7;
  m->num_bodies = (int16_t)n;
  m->bodies = bodies;
  for (int i = 0; i < n; i++) {
    memset(&bodies[i], 0, sizeof bodies[i]);
    bodies[i].id = (int16_t)i;
    bodies[i].name_hash = (int32_t)(0x9e3779b9u * (unsigned)(i + 1));
    bodies[i].flags = i % 2 ? VSN_RIGID_BODY_POSE_T_FLAG_COASTING : 0;
    bodies[i].x = -1.25f + 0.1f * (float)i;
    bodies[i].y = 0.5f;
    bodies[i].z = 1.0f;
    bodies[i].qw = 1.0f;
    bodies[i].std_pos_mm = 0.25f;
    bodies[i].std_rot_deg = 0.05f;
    bodies[i].num_markers = 5;
    bodies[i].marker_mask = 0x1f;
    bodies[i].num_cameras = 8;
    bodies[i].camera_mask = 0xff;
  }
}

static uint8_t *encode(const vsn_rigid_body_t *m, int *len) {
  *len = vsn_rigid_body_t_encoded_size(m);
  uint8_t *buf = malloc((size_t)*len + 8);
  assert_non_null(buf);
  assert_int_equal(vsn_rigid_body_t_encode(buf, 0, *len, m), *len);
  return buf;
}

static void test_round_trip(void **state) {
  (void)state;
  for (int n = 0; n <= VSN_RIGID_BODY_T_MAX_BODIES; n += 4) {
    vsn_rigid_body_pose_t bodies[VSN_RIGID_BODY_T_MAX_BODIES];
    vsn_rigid_body_t m, d;
    fill(&m, bodies, n);
    int len = 0;
    uint8_t *buf = encode(&m, &len);
    assert_int_equal(len, 40 + 62 * n);
    char err[128];
    assert_int_equal(vsn_rigid_body_decode_checked(buf, len, &d, err, sizeof err), 0);
    assert_int_equal(d.trigger, m.trigger);
    assert_int_equal(d.t_realtime_us, m.t_realtime_us);
    assert_int_equal(d.t_host_us, m.t_host_us);
    assert_int_equal(d.flags, m.flags);
    assert_int_equal(d.num_bodies, n);
    for (int i = 0; i < n; i++) {
      assert_int_equal(d.bodies[i].id, bodies[i].id);
      assert_int_equal(d.bodies[i].name_hash, bodies[i].name_hash);
      assert_int_equal(d.bodies[i].flags, bodies[i].flags);
      assert_true(d.bodies[i].x == bodies[i].x && d.bodies[i].qw == bodies[i].qw);
      assert_int_equal(d.bodies[i].marker_mask, bodies[i].marker_mask);
      assert_int_equal(d.bodies[i].camera_mask, bodies[i].camera_mask);
    }
    vsn_rigid_body_t_decode_cleanup(&d);
    free(buf);
  }
}

static void test_cap_fits_one_datagram(void **state) {
  (void)state;
  assert_int_equal(VSN_RIGID_BODY_T_MAX_BODIES, 16);
  vsn_rigid_body_pose_t bodies[VSN_RIGID_BODY_T_MAX_BODIES];
  vsn_rigid_body_t m;
  fill(&m, bodies, VSN_RIGID_BODY_T_MAX_BODIES);
  const int len = vsn_rigid_body_t_encoded_size(&m);
  assert_true((int)sizeof(kChannel) + len < LCM_SHORT_MESSAGE_MAX);
}

static void test_truncated_and_extended(void **state) {
  (void)state;
  vsn_rigid_body_pose_t bodies[VSN_RIGID_BODY_T_MAX_BODIES];
  vsn_rigid_body_t m, d;
  fill(&m, bodies, 5);
  int len = 0;
  uint8_t *buf = encode(&m, &len);
  char err[128];
  for (int cut = 0; cut < len; cut++) {
    uint8_t *part = malloc((size_t)cut + 1);
    assert_non_null(part);
    memcpy(part, buf, (size_t)cut);
    err[0] = 0;
    assert_int_equal(vsn_rigid_body_check(part, cut, err, sizeof err), -1);
    assert_true(err[0] != 0);
    free(part);
  }
  buf[len] = 0; /* trailing byte */
  assert_int_equal(vsn_rigid_body_check(buf, len + 1, err, sizeof err), -1);
  assert_int_equal(vsn_rigid_body_check(NULL, 10, err, sizeof err), -1);
  assert_int_equal(vsn_rigid_body_check(buf, -1, NULL, 0), -1);
  assert_int_equal(vsn_rigid_body_decode_checked(buf, len, &d, NULL, 0), 0);
  vsn_rigid_body_t_decode_cleanup(&d);
  free(buf);
}

static void test_corrupted(void **state) {
  (void)state;
  vsn_rigid_body_pose_t bodies[VSN_RIGID_BODY_T_MAX_BODIES];
  vsn_rigid_body_t m, d;
  fill(&m, bodies, 3);
  int len = 0;
  uint8_t *buf = encode(&m, &len);
  char err[128];
  const int count_at = 8 + 32 - 2; /* num_bodies, big-endian int16 */
  const int16_t bad[] = {-1, 4, 17, 32767, -32768};
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    buf[count_at] = (uint8_t)((uint16_t)bad[i] >> 8);
    buf[count_at + 1] = (uint8_t)((uint16_t)bad[i] & 0xff);
    assert_int_equal(vsn_rigid_body_check(buf, len, err, sizeof err), -1);
    assert_int_equal(vsn_rigid_body_decode_checked(buf, len, &d, err, sizeof err), -1);
  }
  buf[count_at] = 0;
  buf[count_at + 1] = 3;
  assert_int_equal(vsn_rigid_body_check(buf, len, err, sizeof err), 0);
  buf[0] ^= 0x40; /* fingerprint */
  assert_int_equal(vsn_rigid_body_check(buf, len, err, sizeof err), -1);
  assert_non_null(strstr(err, "fingerprint"));
  free(buf);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_round_trip),
      cmocka_unit_test(test_cap_fits_one_datagram),
      cmocka_unit_test(test_truncated_and_extended),
      cmocka_unit_test(test_corrupted),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
