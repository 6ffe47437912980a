/* vsn-edge's main loop on a V4L2 camera (the fake driver of fake_v4l2.h,
 * linked with -Wl,--wrap=...): the command line parsed by options_parse()
 * and run by edge_run() (edge/run.h), as main.c does, with --device on a
 * scripted stream that has a
 * sequence gap and then an unplug (ENODEV, two failed re-opens, recovery).
 * The LCM log it writes must show every frame with the driver's sequence
 * numbers and monotonic timestamps, the drop flagged in the next message,
 * status messages that say RECONNECTING (and why) while the camera is gone,
 * and final counters. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>
#include <lcm/eventlog.h>

#include "tests/edge/fake_v4l2.h"

#include "edge/options.h"
#include "edge/run.h"
#include "proto/vsn_check.h"
#include "vsn_blob_list_t.h"
#include "vsn_edge_status_t.h"

/* main.c's steps: the exit code of `vsn-edge argv...`. */
static int vsn_edge_main(int argc, char **argv) {
  options_t o;
  char err[512];
  int rc = options_parse(argc, argv, &o, stdout, err, sizeof(err));
  if (rc == OPTIONS_DONE) return 0;
  if (rc < 0) {
    fprintf(stderr, "vsn-edge: %s\n", err);
    return 2;
  }
  return edge_run(&o);
}

static void test_stream_gap_unplug_recovery(void **state) {
  (void)state;
  fake_reset();
  dev.formats[0] = V4L2_PIX_FMT_GREY;
  dev.n_formats = 1;
  dev.gone_after_enodev = 2; /* two re-opens fail, the third works */
  const uint32_t seqs[7] = {0, 1, 2, 5, 0, 1, 2};
  for (int i = 0; i < 4; i++) script(EV_FRAME, seqs[i]);
  script(EV_EAGAIN, 0);
  script(EV_ENODEV, 0);
  for (int i = 4; i < 7; i++) script(EV_FRAME, seqs[i]);

  char dir[] = "/tmp/vsn_edge_main_XXXXXX";
  assert_non_null(mkdtemp(dir));
  char url[400], logp[300];
  snprintf(logp, sizeof(logp), "%s/edge.log", dir);
  snprintf(url, sizeof(url), "file://%s?mode=w", logp);
  char *argv[] = {"vsn-edge",    "--device", (char *)FAKE_PATH, "--camera-id", "9",
                  "--threshold", "40",       "--lcm-url",       url,           "--frames",
                  "7",           "--quiet",  "--exposure-us",   "800",         "--status-interval",
                  "0.05",        NULL};
  int argc = (int)(sizeof(argv) / sizeof(argv[0])) - 1;
  assert_int_equal(vsn_edge_main(argc, argv), 0);
  assert_false(dev.is_open);
  assert_int_equal(dev.opens, 2);

  lcm_eventlog_t *el = lcm_eventlog_create(logp, "r");
  assert_non_null(el);
  lcm_eventlog_event_t *ev;
  int n_lists = 0, n_reconnecting = 0, saw_why = 0;
  vsn_edge_status_t last;
  memset(&last, 0, sizeof(last));
  int have_last = 0;
  char why[128];
  while ((ev = lcm_eventlog_read_next_event(el)) != NULL) {
    if (!strcmp(ev->channel, "VSN_BLOBS_9")) {
      vsn_blob_list_t m;
      assert_int_equal(
          vsn_blob_list_decode_checked(ev->data, (int)ev->datalen, &m, why, sizeof(why)), 0);
      assert_true(n_lists < 7);
      uint32_t s = seqs[n_lists];
      assert_int_equal(m.sequence, s);
      assert_int_equal(m.camera_id, 9);
      assert_int_equal(m.width, 64);
      assert_int_equal(m.exposure_us, 800);
      assert_int_equal(m.t_mono_us, (int64_t)(100 + s / 100) * 1000000 + (s % 100) * 10000);
      assert_false(m.flags & VSN_BLOB_LIST_T_FLAG_TIMESTAMP_NOT_MONOTONIC);
      assert_int_equal(m.frames_dropped, n_lists == 3 ? 2 : 0);
      assert_int_equal(!!(m.flags & VSN_BLOB_LIST_T_FLAG_FRAMES_DROPPED), n_lists == 3);
      assert_int_equal(m.num_blobs, 1);
      assert_float_equal(m.blobs[0].u, (s % 60 + 0.5), 1e-5);
      assert_float_equal(m.blobs[0].v, 10.5, 1e-5);
      assert_int_equal(m.blobs[0].area, 4);
      vsn_blob_list_t_decode_cleanup(&m);
      n_lists++;
    } else if (!strcmp(ev->channel, "VSN_STATUS_9")) {
      if (have_last) vsn_edge_status_t_decode_cleanup(&last);
      assert_int_equal(
          vsn_edge_status_decode_checked(ev->data, (int)ev->datalen, &last, why, sizeof(why)), 0);
      have_last = 1;
      if (last.state == VSN_EDGE_STATUS_T_STATE_RECONNECTING) {
        n_reconnecting++;
        if (strstr(last.message, "No such device") || strstr(last.message, "retry in")) saw_why = 1;
        assert_int_equal(n_lists, 4); /* only between the unplug and the recovery */
      }
    }
    lcm_eventlog_free_event(ev);
  }
  lcm_eventlog_destroy(el);
  assert_int_equal(n_lists, 7);
  assert_true(n_reconnecting >= 1);
  assert_true(saw_why);
  assert_true(have_last);
  assert_int_equal(last.state, VSN_EDGE_STATUS_T_STATE_STOPPED);
  assert_int_equal(last.frames, 7);
  assert_int_equal(last.frames_dropped, 2);
  assert_int_equal(last.errors, 1);
  assert_int_equal(last.reconnects, 1);
  assert_string_equal(last.source, FAKE_PATH);
  assert_string_equal(last.pixel_format, "GREY");
  assert_int_equal(last.width, 64);
  assert_int_equal(last.height, 48);
  assert_int_equal(last.exposure_us, 800);
  assert_non_null(strstr(last.message, "reconnected"));
  vsn_edge_status_t_decode_cleanup(&last);
  char cmd[300];
  snprintf(cmd, sizeof(cmd), "rm -rf '%s'", dir);
  assert_int_equal(system(cmd), 0);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_stream_gap_unplug_recovery),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
