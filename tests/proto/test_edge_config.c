/* vsn.edge_config_t: a good config decodes; truncated, extended, foreign
 * and out-of-range ones are refused by vsn_edge_config_decode_checked (under
 * ASan), each with a reason. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "proto/vsn_check_edge_config.h"
#include "tests/proto/edge_config_example.h"
#include "vsn_edge_config_t.h"

/* A config with every field set (edge_config_example.h). */
static vsn_edge_config_t good(void) {
  return edge_config_example(3, 1767225600000000LL, VSN_EDGE_CONFIG_T_FIELDS_ALL);
}

/* Encodes m and returns the checked decode's result (reason in err). */
static int round_trip(const vsn_edge_config_t *m, vsn_edge_config_t *out, char *err, int errlen) {
  uint8_t buf[VSN_EDGE_CONFIG_BYTES];
  assert_int_equal(vsn_edge_config_t_encoded_size(m), VSN_EDGE_CONFIG_BYTES);
  assert_int_equal(vsn_edge_config_t_encode(buf, 0, sizeof buf, m), VSN_EDGE_CONFIG_BYTES);
  err[0] = 0;
  return vsn_edge_config_decode_checked(buf, sizeof buf, out, err, errlen);
}

static void test_good_config(void **state) {
  (void)state;
  vsn_edge_config_t m = good(), d;
  char err[128];
  assert_int_equal(round_trip(&m, &d, err, sizeof err), 0);
  assert_int_equal(d.camera_id, 3);
  assert_true(d.sequence == m.sequence);
  assert_int_equal(d.threshold, 120);
  assert_int_equal(d.exposure_us, 400);
  /* ALL_CAMERAS, and one field with the others' values garbage. */
  m.camera_id = VSN_EDGE_CONFIG_T_ALL_CAMERAS;
  m.fields = VSN_EDGE_CONFIG_T_FIELD_THRESHOLD;
  m.exposure_us = -5;
  m.gain = 0.0f / 0.0f;
  m.mask_command = 99;
  assert_int_equal(round_trip(&m, &d, err, sizeof err), 0);
}

static void test_bad_values(void **state) {
  (void)state;
  vsn_edge_config_t d;
  char err[128];
  vsn_edge_config_t m;
#define EXPECT_BAD(stmt, word)                                    \
  do {                                                            \
    m = good();                                                   \
    stmt;                                                         \
    assert_int_not_equal(round_trip(&m, &d, err, sizeof err), 0); \
    assert_non_null(strstr(err, word));                           \
  } while (0)
  EXPECT_BAD(m.camera_id = -2, "camera_id");
  EXPECT_BAD(m.sequence = 0, "sequence");
  EXPECT_BAD(m.sequence = -7, "sequence");
  EXPECT_BAD(m.fields = 0, "no field");
  EXPECT_BAD(m.fields = 256, "unknown field");
  EXPECT_BAD(m.fields = (int32_t)0x80000001u, "unknown field");
  EXPECT_BAD(m.threshold = 256, "threshold");
  EXPECT_BAD(m.threshold = -1, "threshold");
  EXPECT_BAD(m.min_area = 0, "min_area");
  EXPECT_BAD(m.max_area = -1, "max_area");
  EXPECT_BAD(m.max_area = 1, "below min_area");
  EXPECT_BAD(m.exposure_us = 0, "exposure_us");
  EXPECT_BAD(m.exposure_us = 10000001, "exposure_us");
  EXPECT_BAD(m.gain = 0, "gain");
  EXPECT_BAD(m.gain = 0.0f / 0.0f, "gain");
  EXPECT_BAD(m.gain = 2e6f, "gain");
  EXPECT_BAD(m.frame_rate = -1, "frame_rate");
  EXPECT_BAD(m.frame_rate = 1.0f / 0.0f, "frame_rate");
  EXPECT_BAD(m.mask_command = 0, "mask_command");
  EXPECT_BAD(m.save_command = 3, "save_command");
#undef EXPECT_BAD
}

static void test_bad_structure(void **state) {
  (void)state;
  vsn_edge_config_t m = good(), d;
  uint8_t buf[VSN_EDGE_CONFIG_BYTES + 8];
  memset(buf, 0, sizeof buf);
  assert_int_equal(vsn_edge_config_t_encode(buf, 0, VSN_EDGE_CONFIG_BYTES, &m),
                   VSN_EDGE_CONFIG_BYTES);
  char err[128];
  for (int cut = 0; cut < VSN_EDGE_CONFIG_BYTES; cut++) {
    uint8_t *t = malloc(cut > 0 ? (size_t)cut : 1);
    memcpy(t, buf, (size_t)cut);
    assert_int_not_equal(vsn_edge_config_decode_checked(t, cut, &d, err, sizeof err), 0);
    free(t);
  }
  assert_int_not_equal(
      vsn_edge_config_decode_checked(buf, VSN_EDGE_CONFIG_BYTES + 1, &d, err, sizeof err), 0);
  assert_non_null(strstr(err, "bytes"));
  assert_int_not_equal(vsn_edge_config_decode_checked(NULL, 46, &d, err, sizeof err), 0);
  /* Another message type of the same size: its fingerprint differs. */
  buf[3] ^= 0x40;
  assert_int_not_equal(
      vsn_edge_config_decode_checked(buf, VSN_EDGE_CONFIG_BYTES, &d, err, sizeof err), 0);
  assert_non_null(strstr(err, "fingerprint"));
  /* Garbage of the right size. */
  srand(7);
  int accepted = 0;
  for (int k = 0; k < 2000; k++) {
    for (int i = 0; i < VSN_EDGE_CONFIG_BYTES; i++) buf[i] = (uint8_t)rand();
    accepted +=
        vsn_edge_config_decode_checked(buf, VSN_EDGE_CONFIG_BYTES, &d, err, sizeof err) == 0;
  }
  assert_int_equal(accepted, 0);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_good_config),
      cmocka_unit_test(test_bad_values),
      cmocka_unit_test(test_bad_structure),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
