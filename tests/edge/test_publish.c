/* vsn-edge end to end: frames written as PGM (8- and 16-bit) and as a raw
 * stream, run through the vsn-edge binary ($VSN_BIN/vsn-edge) with a file://
 * LCM provider and --csv; the log is read back with LCM's eventlog API,
 * checked with vsn_blob_list_check() and decoded, and must hold exactly the
 * blobs the detector finds in the same frames in-process; the CSV must agree
 * with the log; status messages, overflow and mask flags, --save-frames and
 * the one-line errors for bad input. */
#include <dirent.h>
#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmocka.h>
#include <lcm/eventlog.h>

#include "edge/blobs.h"
#include "edge/pgm.h"
#include "proto/vsn_check.h"
#include "vsn_blob_list_t.h"
#include "vsn_edge_status_t.h"

enum { W = 160, H = 120, NFRAMES = 6, THR = 40 };

/* Files of dir whose names end in ".partial" (temporaries left behind). */
static int count_partial(const char *dir) {
  DIR *d = opendir(dir);
  if (!d) return -1;
  int n = 0;
  struct dirent *e;
  while ((e = readdir(d)) != NULL) {
    size_t l = strlen(e->d_name);
    if (l > 8 && strcmp(e->d_name + l - 8, ".partial") == 0) n++;
  }
  closedir(d);
  return n;
}

static char tmpdir[512];
static char edge_bin[1024];
static uint8_t frames[NFRAMES][W * H];

/* Gaussian markers; frame 3 is empty, frame 5 has three markers close to
 * the border. */
static void make_frames(void) {
  for (int f = 0; f < NFRAMES; f++) {
    for (int y = 0; y < H; y++) {
      for (int x = 0; x < W; x++) {
        double v = 12 + 0.02 * x;
        if (f != 3) {
          for (int k = 0; k < 3; k++) {
            double cx = f == 5 ? (k == 0 ? 1.2 : 40 + 50 * k) : 20.3 + 45.1 * k + 3.7 * f;
            double cy = f == 5 ? (k == 1 ? 118.5 : 60) : 30.6 + 20.2 * k + 1.3 * f;
            double dx = x - cx, dy = y - cy, s = 1.5 + 0.5 * k;
            v += 180 * exp(-(dx * dx + dy * dy) / (2 * s * s));
          }
        }
        long q = lround(v);
        frames[f][y * W + x] = (uint8_t)(q > 255 ? 255 : q);
      }
    }
  }
}

/* Frames 0, 2, 4 as 8-bit PGM, 1, 3, 5 as 16-bit (value * 257, maxval
 * 65535: the scaling back to 8 bits is exact). */
static void write_pgms(const char *dir) {
  mkdir(dir, 0755);
  for (int f = 0; f < NFRAMES; f++) {
    char path[1024];
    snprintf(path, sizeof(path), "%s/img_%03d.pgm", dir, f);
    FILE *fp = fopen(path, "wb");
    assert_non_null(fp);
    if (f % 2 == 0) {
      fprintf(fp, "P5\n# a comment\n%d %d\n255\n", W, H);
      fwrite(frames[f], 1, W * H, fp);
    } else {
      fprintf(fp, "P5\n%d %d\n65535\n", W, H);
      for (int i = 0; i < W * H; i++) {
        unsigned v = frames[f][i] * 257u;
        fputc((int)(v >> 8), fp);
        fputc((int)(v & 0xff), fp);
      }
    }
    fclose(fp);
  }
}

static int run(const char *args) {
  char cmd[8192];
  snprintf(cmd, sizeof(cmd), "%s %s", edge_bin, args);
  int st = system(cmd);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

typedef struct {
  int n_lists, n_status;
  vsn_blob_list_t lists[64];
  int last_state;
  int64_t last_frames;
} log_t;

static void read_log(const char *path, log_t *lg) {
  memset(lg, 0, sizeof(*lg));
  lg->last_state = -1;
  lcm_eventlog_t *el = lcm_eventlog_create(path, "r");
  assert_non_null(el);
  lcm_eventlog_event_t *ev;
  while ((ev = lcm_eventlog_read_next_event(el)) != NULL) {
    char why[128];
    if (!strcmp(ev->channel, "VSN_BLOBS_7")) {
      assert_int_equal(vsn_blob_list_check(ev->data, (int)ev->datalen, why, sizeof(why)), 0);
      assert_true(lg->n_lists < 64);
      assert_int_equal(
          vsn_blob_list_t_decode(ev->data, 0, (int)ev->datalen, &lg->lists[lg->n_lists]),
          (int)ev->datalen);
      lg->n_lists++;
    } else if (!strcmp(ev->channel, "VSN_STATUS_7")) {
      vsn_edge_status_t s;
      assert_int_equal(
          vsn_edge_status_decode_checked(ev->data, (int)ev->datalen, &s, why, sizeof(why)), 0);
      assert_int_equal(s.camera_id, 7);
      assert_string_equal(s.version, "vsn-edge 0.1");
      assert_int_equal(s.threshold, THR);
      lg->last_state = s.state;
      lg->last_frames = s.frames;
      lg->n_status++;
      vsn_edge_status_t_decode_cleanup(&s);
    } else {
      fail_msg("unexpected channel %s", ev->channel);
    }
    lcm_eventlog_free_event(ev);
  }
  lcm_eventlog_destroy(el);
}

static void free_log(log_t *lg) {
  for (int i = 0; i < lg->n_lists; i++) vsn_blob_list_t_decode_cleanup(&lg->lists[i]);
}

/* The log holds exactly what the detector finds in the frames. */
static void check_log_against_detector(const log_t *lg, const blobs_config_t *c, int max_frames) {
  blobs_t b;
  assert_int_equal(blobs_init(&b, W, H), 0);
  assert_int_equal(lg->n_lists, max_frames);
  for (int f = 0; f < max_frames; f++) {
    const vsn_blob_list_t *m = &lg->lists[f];
    blobs_frame_t fr = {W, H, W, frames[f]};
    blobs_result_t r;
    assert_int_equal(blobs_detect(&b, &fr, c, &r), 0);
    assert_int_equal(m->camera_id, 7);
    assert_int_equal(m->sequence, f);
    assert_int_equal(m->width, W);
    assert_int_equal(m->height, H);
    assert_int_equal(m->threshold, c->threshold);
    assert_true(m->flags & VSN_BLOB_LIST_T_FLAG_TIMESTAMP_NOT_MONOTONIC);
    assert_int_equal(!!(m->flags & VSN_BLOB_LIST_T_FLAG_BLOB_OVERFLOW), r.overflow);
    assert_int_equal(!!(m->flags & VSN_BLOB_LIST_T_FLAG_MASKED), c->mask != NULL);
    assert_int_equal(m->frames_dropped, 0);
    assert_int_equal(m->num_blobs, r.num_blobs);
    for (int i = 0; i < r.num_blobs; i++) {
      /* Bit-exact: the same floats went through the encoder. */
      assert_true(m->blobs[i].u == r.blobs[i].u);
      assert_true(m->blobs[i].v == r.blobs[i].v);
      assert_int_equal(m->blobs[i].area, r.blobs[i].area);
      assert_true(m->blobs[i].intensity == r.blobs[i].intensity);
      assert_int_equal(m->blobs[i].peak, r.blobs[i].peak);
      assert_true(m->blobs[i].mxx == r.blobs[i].mxx);
      assert_true(m->blobs[i].mxy == r.blobs[i].mxy);
      assert_true(m->blobs[i].myy == r.blobs[i].myy);
    }
  }
  blobs_release(&b);
}

/* The CSV rows are the log's blobs, in order. */
static void check_csv_against_log(const char *path, const log_t *lg) {
  FILE *fp = fopen(path, "r");
  assert_non_null(fp);
  char line[256];
  assert_non_null(fgets(line, sizeof(line), fp));
  assert_string_equal(line, "frame,camera,u,v,area,intensity\n");
  int rows = 0;
  for (int f = 0; f < lg->n_lists; f++) {
    for (int i = 0; i < lg->lists[f].num_blobs; i++) {
      assert_non_null(fgets(line, sizeof(line), fp));
      long long frame;
      int cam, area;
      double u, v, inten;
      assert_int_equal(sscanf(line, "%lld,%d,%lf,%lf,%d,%lf", &frame, &cam, &u, &v, &area, &inten),
                       6);
      const vsn_blob_t *b = &lg->lists[f].blobs[i];
      assert_int_equal(frame, f);
      assert_int_equal(cam, 7);
      assert_float_equal(u, b->u, 1e-4);
      assert_float_equal(v, b->v, 1e-4);
      assert_int_equal(area, b->area);
      assert_float_equal(inten, b->intensity, 0.06);
      rows++;
    }
  }
  assert_null(fgets(line, sizeof(line), fp));
  assert_true(rows > 0);
  fclose(fp);
}

static void test_images_to_log_and_csv(void **state) {
  (void)state;
  char dir[600], args[2048], logp[600], csv[600];
  snprintf(dir, sizeof(dir), "%s/frames", tmpdir);
  snprintf(logp, sizeof(logp), "%s/edge.log", tmpdir);
  snprintf(csv, sizeof(csv), "%s/edge.csv", tmpdir);
  write_pgms(dir);
  snprintf(args, sizeof(args),
           "--images %s --lcm-url 'file://%s?mode=w' --csv %s --camera-id 7 --threshold %d "
           "--quiet",
           dir, logp, csv, THR);
  assert_int_equal(run(args), 0);
  log_t *lg = calloc(1, sizeof(log_t));
  assert_non_null(lg);
  read_log(logp, lg);
  blobs_config_t c = blobs_config_default();
  c.threshold = THR;
  check_log_against_detector(lg, &c, NFRAMES);
  assert_int_equal(lg->lists[3].num_blobs, 0); /* the empty frame is published too */
  assert_int_equal(lg->lists[0].num_blobs, 3);
  assert_true(lg->n_status >= 2);
  assert_int_equal(lg->last_state, VSN_EDGE_STATUS_T_STATE_STOPPED);
  assert_int_equal(lg->last_frames, NFRAMES);
  check_csv_against_log(csv, lg);
  assert_int_equal(count_partial(tmpdir), 0); /* the temporary was renamed */
  free_log(lg);
  free(lg);
}

static void test_raw_stream_and_frame_limit(void **state) {
  (void)state;
  char raw[600], args[2048], logp[600];
  snprintf(raw, sizeof(raw), "%s/frames.y8", tmpdir);
  snprintf(logp, sizeof(logp), "%s/raw.log", tmpdir);
  FILE *fp = fopen(raw, "wb");
  assert_non_null(fp);
  fwrite(frames, 1, sizeof(frames), fp);
  fclose(fp);
  snprintf(args, sizeof(args),
           "--raw %s --size %dx%d --fps 200 --lcm-url 'file://%s?mode=w' --camera-id 7 "
           "--threshold %d --quiet",
           raw, W, H, logp, THR);
  assert_int_equal(run(args), 0);
  log_t *lg = calloc(1, sizeof(log_t));
  assert_non_null(lg);
  read_log(logp, lg);
  blobs_config_t c = blobs_config_default();
  c.threshold = THR;
  check_log_against_detector(lg, &c, NFRAMES);
  free_log(lg);
  /* --frames stops early; stdin works as a source. */
  snprintf(args, sizeof(args),
           "--raw - --size %dx%d --frames 2 --lcm-url 'file://%s?mode=w' --camera-id 7 "
           "--threshold %d --quiet < %s",
           W, H, logp, THR, raw);
  assert_int_equal(run(args), 0);
  read_log(logp, lg);
  check_log_against_detector(lg, &c, 2);
  free_log(lg);
  free(lg);
}

static void test_overflow_mask_and_filters(void **state) {
  (void)state;
  char dir[600], args[2048], logp[600], maskp[600];
  snprintf(dir, sizeof(dir), "%s/frames", tmpdir);
  snprintf(logp, sizeof(logp), "%s/cap.log", tmpdir);
  snprintf(maskp, sizeof(maskp), "%s/mask.pgm", tmpdir);
  write_pgms(dir);
  log_t *lg = calloc(1, sizeof(log_t));
  assert_non_null(lg);
  blobs_config_t c = blobs_config_default();
  c.threshold = THR;
  c.max_blobs = 2;
  c.min_area = 3;
  c.max_area = 400;
  c.max_elongation = 4.0f;
  snprintf(args, sizeof(args),
           "--images %s --lcm-url 'file://%s?mode=w' --camera-id 7 --threshold %d --max-blobs 2 "
           "--min-area 3 --max-area 400 --max-elongation 4 --quiet",
           dir, logp, THR);
  assert_int_equal(run(args), 0);
  read_log(logp, lg);
  check_log_against_detector(lg, &c, NFRAMES);
  assert_true(lg->lists[0].flags & VSN_BLOB_LIST_T_FLAG_BLOB_OVERFLOW);
  assert_int_equal(lg->lists[0].num_blobs, 2);
  free_log(lg);

  /* A mask over the left third of the frame. */
  static uint8_t mask[W * H];
  memset(mask, 0, sizeof(mask));
  for (int y = 0; y < H; y++)
    for (int x = 0; x < W / 3; x++) mask[y * W + x] = 255;
  assert_int_equal(pgm_write_8bit(maskp, mask, W, H, W), 0);
  c = blobs_config_default();
  c.threshold = THR;
  c.mask = mask;
  c.mask_stride = W;
  snprintf(args, sizeof(args),
           "--images %s --lcm-url 'file://%s?mode=w' --camera-id 7 --threshold %d --mask %s "
           "--quiet",
           dir, logp, THR, maskp);
  assert_int_equal(run(args), 0);
  read_log(logp, lg);
  check_log_against_detector(lg, &c, NFRAMES);
  assert_int_equal(lg->lists[0].num_blobs, 2);
  free_log(lg);
  free(lg);
}

static void test_learn_mask_and_save_frames(void **state) {
  (void)state;
  char dir[600], args[4096], logp[600], maskp[600], saved[600];
  snprintf(dir, sizeof(dir), "%s/frames", tmpdir);
  snprintf(logp, sizeof(logp), "%s/learn.log", tmpdir);
  snprintf(maskp, sizeof(maskp), "%s/learned.pgm", tmpdir);
  snprintf(saved, sizeof(saved), "%s/saved", tmpdir);
  write_pgms(dir);
  mkdir(saved, 0755);
  snprintf(args, sizeof(args),
           "--images %s --lcm-url 'file://%s?mode=w' --camera-id 7 --threshold %d "
           "--learn-mask %s --learn-frames 1 --save-frames %s --every 2 --quiet",
           dir, logp, THR, maskp, saved);
  assert_int_equal(run(args), 0);
  log_t *lg = calloc(1, sizeof(log_t));
  assert_non_null(lg);
  read_log(logp, lg);
  assert_int_equal(lg->n_lists, NFRAMES);
  assert_int_equal(lg->lists[0].num_blobs, 3);
  assert_false(lg->lists[0].flags & VSN_BLOB_LIST_T_FLAG_MASKED);
  /* The learned mask covers frame 0's markers (grown by 2 px) and nothing
   * far from them; from frame 1 on it is in force. */
  static uint8_t buf[W * H + 64], mask[W * H];
  long n = pgm_read_file(maskp, buf, sizeof(buf));
  assert_true(n > 0);
  pgm_header_t h;
  assert_int_equal(pgm_parse(buf, (size_t)n, &h, NULL, 0), 0);
  assert_int_equal(h.width, W);
  memcpy(mask, buf + h.data_off, W * H);
  for (int i = 0; i < 3; i++) {
    int x = (int)lround(lg->lists[0].blobs[i].u), y = (int)lround(lg->lists[0].blobs[i].v);
    assert_int_equal(mask[y * W + x], 255);
    assert_int_equal(mask[y * W + x + 7], 0);
  }
  blobs_t b;
  assert_int_equal(blobs_init(&b, W, H), 0);
  blobs_config_t c = blobs_config_default();
  c.threshold = THR;
  c.mask = mask;
  c.mask_stride = W;
  for (int f = 1; f < NFRAMES; f++) {
    assert_true(lg->lists[f].flags & VSN_BLOB_LIST_T_FLAG_MASKED);
    blobs_frame_t fr = {W, H, W, frames[f]};
    blobs_result_t r;
    assert_int_equal(blobs_detect(&b, &fr, &c, &r), 0);
    assert_int_equal(lg->lists[f].num_blobs, r.num_blobs);
    for (int i = 0; i < r.num_blobs; i++) assert_true(lg->lists[f].blobs[i].u == r.blobs[i].u);
  }
  blobs_release(&b);
  free_log(lg);
  free(lg);
  /* Saved frames 0, 2, 4 are the input frames. */
  for (int f = 0; f < NFRAMES; f++) {
    char p[700];
    snprintf(p, sizeof(p), "%s/frame_%06d.pgm", saved, f);
    n = pgm_read_file(p, buf, sizeof(buf));
    if (f % 2) {
      assert_true(n < 0);
      continue;
    }
    assert_int_equal(pgm_parse(buf, (size_t)n, &h, NULL, 0), 0);
    assert_int_equal(h.width, W);
    assert_memory_equal(buf + h.data_off, frames[f], W * H);
  }
}

static int run_err(const char *args, char *out, size_t cap) {
  char cmd[8192], errf[600];
  snprintf(errf, sizeof(errf), "%s/stderr.txt", tmpdir);
  snprintf(cmd, sizeof(cmd), "%s %s 2>%s", edge_bin, args, errf);
  int st = system(cmd);
  FILE *fp = fopen(errf, "r");
  assert_non_null(fp);
  size_t n = fread(out, 1, cap - 1, fp);
  out[n] = 0;
  fclose(fp);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static void test_clear_errors(void **state) {
  (void)state;
  char out[2048], args[2048], dir[600], csv[600];
  assert_int_equal(run_err("--threshold abc --images x", out, sizeof(out)), 2);
  assert_string_equal(out, "vsn-edge: --threshold: 'abc' is not an integer in 0..255\n");
  assert_int_equal(run_err("--images x --max-blobs 41", out, sizeof(out)), 2);
  assert_non_null(strstr(out, "--max-blobs"));
  assert_int_equal(run_err("--frobnicate 3", out, sizeof(out)), 2);
  assert_string_equal(out, "vsn-edge: unknown option '--frobnicate' (see --help)\n");
  assert_int_equal(run_err("--raw x", out, sizeof(out)), 2);
  assert_string_equal(out, "vsn-edge: --raw needs --size WxH\n");
  assert_int_equal(run_err("--device /nonexistent/video0 --no-lcm", out, sizeof(out)), 1);
  assert_string_equal(out,
                      "vsn-edge: /nonexistent/video0: cannot open: No such file or directory\n");
  assert_int_equal(run_err("--device /dev/null --no-lcm", out, sizeof(out)), 1);
  assert_non_null(strstr(out, "/dev/null: not a V4L2 device"));
  assert_int_equal(run_err("--help >/dev/null", out, sizeof(out)), 0);
  /* A corrupt frame in the middle: one line naming the file, non-zero exit,
   * no CSV left behind. */
  snprintf(dir, sizeof(dir), "%s/bad", tmpdir);
  snprintf(csv, sizeof(csv), "%s/bad.csv", tmpdir);
  write_pgms(dir);
  char p[700];
  snprintf(p, sizeof(p), "%s/img_002.pgm", dir);
  FILE *fp = fopen(p, "wb");
  assert_non_null(fp);
  fputs("P5\n160 120\n255\nshort", fp);
  fclose(fp);
  snprintf(args, sizeof(args), "--images %s --no-lcm --csv %s --quiet", dir, csv);
  assert_int_equal(run_err(args, out, sizeof(out)), 1);
  char want[800];
  snprintf(want, sizeof(want), "vsn-edge: %s: PGM is truncated\n", p);
  assert_string_equal(out, want);
  assert_int_not_equal(access(csv, F_OK), 0);
  assert_int_equal(count_partial(tmpdir), 0); /* nor its temporary */
}

static int setup(void **state) {
  (void)state;
  const char *bin = getenv("VSN_BIN");
  snprintf(edge_bin, sizeof(edge_bin), "%s/vsn-edge", bin ? bin : "build/asan/bin");
  if (access(edge_bin, X_OK) != 0) {
    fprintf(stderr, "test_publish: %s not built\n", edge_bin);
    return -1;
  }
  snprintf(tmpdir, sizeof(tmpdir), "/tmp/vsn_test_publish_XXXXXX");
  if (!mkdtemp(tmpdir)) return -1;
  make_frames();
  return 0;
}

static int teardown(void **state) {
  (void)state;
  char cmd[700];
  snprintf(cmd, sizeof(cmd), "rm -rf '%s'", tmpdir);
  return system(cmd) == 0 ? 0 : -1;
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_images_to_log_and_csv),
      cmocka_unit_test(test_raw_stream_and_frame_limit),
      cmocka_unit_test(test_overflow_mask_and_filters),
      cmocka_unit_test(test_learn_mask_and_save_frames),
      cmocka_unit_test(test_clear_errors),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
