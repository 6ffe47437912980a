/* edge/config.c: config_handle() applies a good config field by field,
 * refuses what the source lacks (with a reason), ignores a repeated or older
 * sequence, and counts malformed configs without applying anything. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "edge/config.h"
#include "tests/proto/edge_config_example.h"
#include "vsn_edge_config_t.h"

static int exposure_calls;
static int fake_set_exposure(void *src, int32_t us, char *err, int errlen) {
  (void)src;
  exposure_calls++;
  if (us > 5000) {
    snprintf(err, (size_t)errlen, "out of the driver's range");
    return -22;
  }
  return 0;
}

typedef struct fixture {
  config_t c;
  blobs_config_t det;
  int32_t exposure_us;
  float gain, frame_rate;
  config_target_t t;
} fixture_t;

static void setup(fixture_t *f) {
  memset(f, 0, sizeof(*f));
  config_init(&f->c, NULL, 3);
  f->det = blobs_config_default();
  f->t.det = &f->det;
  f->t.exposure_us = &f->exposure_us;
  f->t.gain = &f->gain;
  f->t.frame_rate = &f->frame_rate;
  f->t.src_name = "the image-file source";
  exposure_calls = 0;
}

static int send(fixture_t *f, const char *channel, const vsn_edge_config_t *m) {
  uint8_t buf[64];
  int n = vsn_edge_config_t_encode(buf, 0, sizeof buf, m);
  assert_int_equal(n, 46);
  return config_handle(&f->c, channel, buf, n, &f->t);
}

static void test_applies_and_ignores_repeats(void **state) {
  (void)state;
  fixture_t f;
  setup(&f);
  vsn_edge_config_t m =
      edge_config_example(3, 100,
                          VSN_EDGE_CONFIG_T_FIELD_THRESHOLD | VSN_EDGE_CONFIG_T_FIELD_MIN_AREA |
                              VSN_EDGE_CONFIG_T_FIELD_MAX_AREA | VSN_EDGE_CONFIG_T_FIELD_MASK);
  assert_int_equal(send(&f, "VSN_CONFIG_3", &m), CONFIG_APPLIED);
  assert_int_equal(f.det.threshold, 120);
  assert_int_equal(f.det.min_area, 3);
  assert_int_equal(f.det.max_area, 50);
  assert_int_equal(f.c.mask_request, VSN_EDGE_CONFIG_T_MASK_LEARN);
  assert_int_equal(f.c.refused_fields, 0);
  assert_true(f.c.last_sequence == 100);
  /* The same sequence again, or an older one: ignored, nothing changes. */
  m.threshold = 10;
  assert_int_equal(send(&f, "VSN_CONFIG_3", &m), CONFIG_IGNORED);
  m.sequence = 99;
  assert_int_equal(send(&f, "VSN_CONFIG_3", &m), CONFIG_IGNORED);
  assert_int_equal(f.det.threshold, 120);
  assert_int_equal(f.c.applied, 1);
  /* To every camera. */
  m = edge_config_example(VSN_EDGE_CONFIG_T_ALL_CAMERAS, 101, VSN_EDGE_CONFIG_T_FIELD_THRESHOLD);
  m.threshold = 70;
  assert_int_equal(send(&f, "VSN_CONFIG_all", &m), CONFIG_APPLIED);
  assert_int_equal(f.det.threshold, 70);
  assert_int_equal(f.c.malformed, 0);
}

static void test_refuses_what_the_source_lacks(void **state) {
  (void)state;
  fixture_t f;
  setup(&f);
  vsn_edge_config_t m =
      edge_config_example(3, 5,
                          VSN_EDGE_CONFIG_T_FIELD_THRESHOLD | VSN_EDGE_CONFIG_T_FIELD_EXPOSURE |
                              VSN_EDGE_CONFIG_T_FIELD_GAIN | VSN_EDGE_CONFIG_T_FIELD_SAVE_FRAMES);
  assert_int_equal(send(&f, "VSN_CONFIG_3", &m), CONFIG_APPLIED);
  assert_int_equal(f.det.threshold, 120); /* the rest is applied */
  assert_int_equal(f.c.refused_fields, VSN_EDGE_CONFIG_T_FIELD_EXPOSURE |
                                           VSN_EDGE_CONFIG_T_FIELD_GAIN |
                                           VSN_EDGE_CONFIG_T_FIELD_SAVE_FRAMES);
  assert_non_null(
      strstr(f.c.refused_text, "exposure: the image-file source has no exposure control"));
  assert_non_null(strstr(f.c.refused_text, "--save-frames"));
  assert_int_equal(f.exposure_us, 0);
  assert_int_equal(f.c.refused, 1);
  assert_int_equal(f.c.save_request, 0);
  /* A source with an exposure setter: in range applied, out of range refused. */
  f.t.set_exposure = fake_set_exposure;
  m = edge_config_example(3, 6, VSN_EDGE_CONFIG_T_FIELD_EXPOSURE);
  assert_int_equal(send(&f, "VSN_CONFIG_3", &m), CONFIG_APPLIED);
  assert_int_equal(f.exposure_us, 400);
  assert_int_equal(f.c.refused_fields, 0);
  assert_string_equal(f.c.refused_text, "");
  m = edge_config_example(3, 7, VSN_EDGE_CONFIG_T_FIELD_EXPOSURE);
  m.exposure_us = 9000;
  assert_int_equal(send(&f, "VSN_CONFIG_3", &m), CONFIG_APPLIED);
  assert_int_equal(f.exposure_us, 400);
  assert_non_null(strstr(f.c.refused_text, "out of the driver's range"));
  assert_int_equal(exposure_calls, 2);
  /* Areas that together make no detector: refused, the old ones kept. */
  m = edge_config_example(3, 8, VSN_EDGE_CONFIG_T_FIELD_MIN_AREA);
  m.min_area = 1000;
  f.det.max_area = 100;
  assert_int_equal(send(&f, "VSN_CONFIG_3", &m), CONFIG_APPLIED);
  assert_int_equal(f.c.refused_fields, VSN_EDGE_CONFIG_T_FIELD_MIN_AREA);
  assert_int_equal(f.det.min_area, blobs_config_default().min_area);
}

static void test_malformed_counted_never_applied(void **state) {
  (void)state;
  fixture_t f;
  setup(&f);
  vsn_edge_config_t m =
      edge_config_example(4, 10, VSN_EDGE_CONFIG_T_FIELD_THRESHOLD); /* another camera's id */
  assert_int_equal(send(&f, "VSN_CONFIG_3", &m), CONFIG_MALFORMED);
  m = edge_config_example(3, 10,
                          VSN_EDGE_CONFIG_T_FIELD_THRESHOLD); /* our id on the broadcast channel */
  assert_int_equal(send(&f, "VSN_CONFIG_all", &m), CONFIG_MALFORMED);
  m.threshold = 300;
  assert_int_equal(send(&f, "VSN_CONFIG_3", &m), CONFIG_MALFORMED);
  m.threshold = 100;
  m.fields = 1 << 12;
  assert_int_equal(send(&f, "VSN_CONFIG_3", &m), CONFIG_MALFORMED);
  uint8_t junk[46];
  memset(junk, 0xab, sizeof junk);
  assert_int_equal(config_handle(&f.c, "VSN_CONFIG_3", junk, sizeof junk, &f.t), CONFIG_MALFORMED);
  assert_int_equal(config_handle(&f.c, "VSN_CONFIG_3", junk, 3, &f.t), CONFIG_MALFORMED);
  assert_int_equal(f.c.malformed, 6);
  assert_int_equal(f.c.applied, 0);
  assert_true(f.c.last_sequence == 0);
  assert_int_equal(f.det.threshold, blobs_config_default().threshold);
  assert_true(strlen(f.c.malformed_text) > 0);
  /* A good one after them still applies. */
  m = edge_config_example(3, 11, VSN_EDGE_CONFIG_T_FIELD_THRESHOLD);
  assert_int_equal(send(&f, "VSN_CONFIG_3", &m), CONFIG_APPLIED);
  assert_int_equal(f.det.threshold, 120);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_applies_and_ignores_repeats),
      cmocka_unit_test(test_refuses_what_the_source_lacks),
      cmocka_unit_test(test_malformed_counted_never_applied),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
