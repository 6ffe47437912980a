/* No heap allocation in the per-frame path: malloc, calloc, realloc and free
 * are rebound at link time (-Wl,--wrap=..., tests/edge/edge.mk) for the
 * calls made from the edge library's objects, and counted. Start-up may
 * allocate; detecting, reading a file frame, and publishing a frame (LCM
 * encode into the preallocated buffer + CSV row) must not. (Calls that liblcm
 * makes inside lcm_publish are the provider's, not counted here.) The whole
 * run, edge_run() (edge/run.h), must allocate the same for 2 frames as for
 * 8: everything before the first frame. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "edge/blobs.h"
#include "edge/filesrc.h"
#include "edge/pgm.h"
#include "edge/options.h"
#include "edge/publish.h"
#include "edge/run.h"

static long n_alloc;
void *__real_malloc(size_t n);
void *__real_calloc(size_t n, size_t m);
void *__real_realloc(void *p, size_t n);
void *__wrap_malloc(size_t n) {
  n_alloc++;
  return __real_malloc(n);
}
void *__wrap_calloc(size_t n, size_t m) {
  n_alloc++;
  return __real_calloc(n, m);
}
void *__wrap_realloc(void *p, size_t n) {
  n_alloc++;
  return __real_realloc(p, n);
}

enum { W = 320, H = 240, N = 8 };

static void test_frame_path_does_not_allocate(void **state) {
  (void)state;
  char dir[] = "/tmp/vsn_noalloc_XXXXXX";
  assert_non_null(mkdtemp(dir));
  static uint8_t img[W * H];
  for (int f = 0; f < N; f++) {
    memset(img, 8, sizeof(img));
    for (int k = 0; k < 5; k++)
      for (int y = 0; y < 3; y++)
        for (int x = 0; x < 3; x++) img[(40 + 30 * k + y) * W + 20 + 50 * k + x + f] = 200;
    char p[256];
    snprintf(p, sizeof(p), "%s/f%02d.pgm", dir, f);
    assert_int_equal(pgm_write_8bit(p, img, W, H, W), 0);
  }
  char csv[256], err[256];
  snprintf(csv, sizeof(csv), "%s/out.csv", dir);

  /* Start-up: allowed to allocate. */
  long before = n_alloc;
  filesrc_t src;
  assert_int_equal(filesrc_open_images(&src, dir, 0, err, sizeof(err)), 0);
  blobs_t det;
  assert_int_equal(blobs_init(&det, W, H), 0);
  static publish_t pub;
  assert_int_equal(publish_init(&pub, 1, "memq://", 5, err, sizeof(err)), 0);
  assert_int_equal(publish_open_csv(&pub, csv, err, sizeof(err)), 0);
  assert_true(n_alloc > before);

  /* The frame loop: none. */
  blobs_config_t cfg = blobs_config_default();
  cfg.threshold = 40;
  long at_start = n_alloc;
  int frames = 0;
  source_frame_t f;
  while (filesrc_next(&src, &f, err, sizeof(err)) == 1) {
    blobs_result_t r;
    assert_int_equal(blobs_detect(&det, &f.img, &cfg, &r), 0);
    assert_int_equal(r.num_blobs, 5);
    publish_meta_t m;
    memset(&m, 0, sizeof(m));
    m.sequence = f.sequence;
    m.threshold = cfg.threshold;
    assert_int_equal(publish_blobs(&pub, &f.img, &m, &r, f.index), 0);
    frames++;
  }
  assert_int_equal(frames, N);
  assert_int_equal(pub.sent, N);
  assert_int_equal(n_alloc, at_start);

  assert_int_equal(publish_close(&pub), 0);
  blobs_release(&det);
  filesrc_close(&src);
  char cmd[300];
  snprintf(cmd, sizeof(cmd), "rm -rf '%s'", dir);
  assert_int_equal(system(cmd), 0);
}

/* The allocations of one `vsn-edge --images dir ... --frames n` run. */
static long run_allocs(const char *dir, const char *csv, const char *frames) {
  char *argv[] = {"vsn-edge",     (char *)"--images",  (char *)dir, "--threshold", "40",
                  "--lcm-url",    "memq://",           "--csv",     (char *)csv,   "--frames",
                  (char *)frames, "--status-interval", "0.01",      "--quiet",     NULL};
  options_t o;
  char err[256];
  assert_int_equal(options_parse(14, argv, &o, stdout, err, sizeof(err)), OPTIONS_RUN);
  long before = n_alloc;
  assert_int_equal(edge_run(&o), 0);
  return n_alloc - before;
}

static void test_run_allocates_before_the_first_frame(void **state) {
  (void)state;
  char dir[] = "/tmp/vsn_noalloc_run_XXXXXX";
  assert_non_null(mkdtemp(dir));
  static uint8_t img[W * H];
  for (int f = 0; f < N; f++) {
    memset(img, 8, sizeof(img));
    for (int y = 0; y < 3; y++)
      for (int x = 0; x < 3; x++) img[(40 + y) * W + 20 + x + 7 * f] = 200;
    char p[256];
    snprintf(p, sizeof(p), "%s/f%02d.pgm", dir, f);
    assert_int_equal(pgm_write_8bit(p, img, W, H, W), 0);
  }
  char csv[256];
  snprintf(csv, sizeof(csv), "%s/out.csv", dir);
  const long a2 = run_allocs(dir, csv, "2");
  const long a8 = run_allocs(dir, csv, "8");
  assert_true(a2 > 0); /* the counter sees edge_run's start-up */
  assert_int_equal(a8, a2);
  FILE *f = fopen(csv, "r");
  assert_non_null(f);
  int lines = 0, c;
  while ((c = fgetc(f)) != EOF) lines += c == '\n';
  fclose(f);
  assert_int_equal(lines, 1 + N); /* header + one blob per frame */
  char cmd[300];
  snprintf(cmd, sizeof(cmd), "rm -rf '%s'", dir);
  assert_int_equal(system(cmd), 0);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_frame_path_does_not_allocate),
      cmocka_unit_test(test_run_allocates_before_the_first_frame),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
