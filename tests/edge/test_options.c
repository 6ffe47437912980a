/* options_parse() (edge/options.h): the defaults, every option with a good
 * value, every bad value and combination with its exact one-line message
 * (what vsn-edge prints after "vsn-edge: ", exit 2), and --help / --version
 * written to the given stream. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>
#include <errno.h>
#include <linux/videodev2.h>

#include "edge/options.h"
#include "edge/version.h"

enum { MAX_ARGS = 64 };

/* Parses "vsn-edge" + the space-separated words of line. */
static int parse_line(const char *line, options_t *o, FILE *out, char *err, int errlen) {
  static char buf[1024];
  char *argv[MAX_ARGS];
  int argc = 0;
  snprintf(buf, sizeof(buf), "%s", line);
  argv[argc++] = "vsn-edge";
  for (char *t = strtok(buf, " "); t && argc < MAX_ARGS - 1; t = strtok(NULL, " "))
    argv[argc++] = t;
  argv[argc] = NULL;
  err[0] = 0;
  return options_parse(argc, argv, o, out, err, errlen);
}

static void test_defaults(void **state) {
  (void)state;
  options_t o;
  char err[256];
  assert_int_equal(parse_line("--images frames", &o, stdout, err, sizeof(err)), OPTIONS_RUN);
  assert_string_equal(o.images, "frames");
  assert_null(o.device);
  assert_null(o.raw);
  assert_int_equal(o.width, 0);
  assert_int_equal(o.fourcc, 0);
  assert_int_equal(o.frames, 0);
  assert_int_equal(o.learn_frames, 10);
  assert_int_equal(o.use_lcm, 1);
  assert_int_equal(o.every, 1);
  assert_true(o.status_interval == 1.0);
  assert_int_equal(o.quiet, 0);
  assert_int_equal(o.camera_id, 0);
  assert_null(o.lcm_url);
  assert_null(o.csv);
  assert_null(o.mask);
  blobs_config_t d = blobs_config_default();
  assert_int_equal(o.det.threshold, d.threshold);
  assert_int_equal(o.det.min_area, d.min_area);
  assert_int_equal(o.det.max_area, d.max_area);
  assert_int_equal(o.det.max_blobs, d.max_blobs);
  assert_null(o.det.mask);
}

static void test_good_values(void **state) {
  (void)state;
  options_t o;
  char err[256];
  assert_int_equal(
      parse_line("--device /dev/video3 --size 640x480 --fps 90 --pixel-format Y16 "
                 "--exposure-us 800 --gain 2.5 --buffers 5 --frames 7 --threshold 40 "
                 "--min-area 3 --max-area 100 --max-elongation 3 --max-blobs 12 "
                 "--learn-mask m.pgm --learn-frames 4 --camera-id 9 --lcm-url memq:// "
                 "--csv b.csv --save-frames sv --every 3 --status-interval 0.5 --quiet --no-lcm",
                 &o, stdout, err, sizeof(err)),
      OPTIONS_RUN);
  assert_string_equal(err, "");
  assert_string_equal(o.device, "/dev/video3");
  assert_int_equal(o.width, 640);
  assert_int_equal(o.height, 480);
  assert_true(o.fps == 90);
  assert_int_equal(o.fourcc, V4L2_PIX_FMT_Y16);
  assert_string_equal(o.fourcc_name, "Y16");
  assert_int_equal(o.exposure_us, 800);
  assert_true(o.gain == 2.5f);
  assert_int_equal(o.buffers, 5);
  assert_int_equal(o.frames, 7);
  assert_int_equal(o.det.threshold, 40);
  assert_int_equal(o.det.min_area, 3);
  assert_int_equal(o.det.max_area, 100);
  assert_true(o.det.max_elongation == 3.0f);
  assert_int_equal(o.det.max_blobs, 12);
  assert_string_equal(o.learn_mask, "m.pgm");
  assert_int_equal(o.learn_frames, 4);
  assert_int_equal(o.camera_id, 9);
  assert_string_equal(o.lcm_url, "memq://");
  assert_string_equal(o.csv, "b.csv");
  assert_string_equal(o.save_dir, "sv");
  assert_int_equal(o.every, 3);
  assert_true(o.status_interval == 0.5);
  assert_int_equal(o.quiet, 1);
  assert_int_equal(o.use_lcm, 0);

  /* The edges of the ranges, and the other sources. */
  assert_int_equal(parse_line("--raw - --size 1X32767 --threshold 255 --camera-id 32767 "
                              "--max-blobs 40 --max-elongation 1 --fps 0 --frames 0",
                              &o, stdout, err, sizeof(err)),
                   OPTIONS_RUN);
  assert_string_equal(o.raw, "-");
  assert_int_equal(o.width, 1);
  assert_int_equal(o.height, 32767);
  assert_int_equal(o.det.threshold, 255);
  assert_int_equal(o.camera_id, 32767);
  assert_int_equal(o.det.max_blobs, 40);
  assert_int_equal(
      parse_line("--images d --mask m.pgm --pixel-format Y8", &o, stdout, err, sizeof(err)),
      OPTIONS_RUN);
  assert_string_equal(o.mask, "m.pgm");
  assert_int_equal(o.fourcc, V4L2_PIX_FMT_GREY);
}

/* One bad command line and the message it must give. */
typedef struct bad_case {
  const char *args, *message;
} bad_case_t;

static const bad_case_t bad_cases[] = {
    {"", "give exactly one of --device, --images, --raw (see --help)"},
    {"--images a --device b", "give exactly one of --device, --images, --raw (see --help)"},
    {"--raw f", "--raw needs --size WxH"},
    {"--images d --mask a --learn-mask b", "--mask and --learn-mask exclude each other"},
    {"--images d --min-area 10 --max-area 5", "max-area is below min-area"},
    {"--images d --frames x", "--frames: 'x' is not an integer in 0..9223372036854775807"},
    {"--images d --frames -1", "--frames: '-1' is not an integer in 0..9223372036854775807"},
    {"--images d --frames 99999999999999999999",
     "--frames: '99999999999999999999' is not an integer in 0..9223372036854775807"},
    {"--images d --threshold 300", "--threshold: '300' is not an integer in 0..255"},
    {"--images d --threshold 12abc", "--threshold: '12abc' is not an integer in 0..255"},
    {"--images d --size 0x3", "--size: '0x3' is not WxH with 1..32767 pixels each"},
    {"--images d --size 64", "--size: '64' is not WxH"},
    {"--images d --size 64x48y", "--size: '64x48y' is not WxH with 1..32767 pixels each"},
    {"--images d --size 99999x2", "--size: '99999x2' is not WxH with 1..32767 pixels each"},
    {"--images d --max-elongation 0.5", "--max-elongation: '0.5' is not 0 (no limit) or >= 1"},
    {"--images d --max-elongation nan", "--max-elongation: 'nan' is not a number in 0..1e+06"},
    {"--images d --pixel-format FOO",
     "--pixel-format: 'FOO' is not one of GREY, Y8, Y10, Y12, Y16, NV12, YU12, YUYV"},
    {"--images d --fps -1", "--fps: '-1' is not a number in 0..10000"},
    {"--images d --fps 1e9", "--fps: '1e9' is not a number in 0..10000"},
    {"--images d --gain x", "--gain: 'x' is not a number in 0..1e+06"},
    {"--images d --buffers 2", "--buffers: '2' is not an integer in 3..8"},
    {"--images d --buffers 9", "--buffers: '9' is not an integer in 3..8"},
    {"--images d --exposure-us 0", "--exposure-us: '0' is not an integer in 1..10000000"},
    {"--images d --min-area 0", "--min-area: '0' is not an integer in 1..2147483647"},
    {"--images d --max-area -1", "--max-area: '-1' is not an integer in 0..2147483647"},
    {"--images d --max-blobs 41", "--max-blobs: '41' is not an integer in 1..40"},
    {"--images d --learn-frames 0", "--learn-frames: '0' is not an integer in 1..100000"},
    {"--images d --camera-id 32768", "--camera-id: '32768' is not an integer in 0..32767"},
    {"--images d --every 0", "--every: '0' is not an integer in 1..2147483647"},
    {"--images d --status-interval 0", "--status-interval: '0' is not a number in 0.01..3600"},
    {"--images d --foo", "unknown option '--foo' (see --help)"},
    {"--images d --no-lcm=1", "unknown option '--no-lcm=1' (see --help)"},
    {"--images d --help=1", "unknown option '--help=1' (see --help)"},
    {"--images d --", "unknown option '--' (see --help)"},
    {"--images d ---", "unknown option '---' (see --help)"},
    /* A prefix of an option is not that option (nor "needs a value"). */
    {"--images d --dev", "unknown option '--dev' (see --help)"},
    {"--images d --dev x", "unknown option '--dev' (see --help)"},
    {"--images d --device", "--device needs a value (see --help)"},
    {"--images d --csv", "--csv needs a value (see --help)"},
    {"--images d -x", "unexpected argument '-x' (see --help)"},
    {"--images d pos", "unexpected argument 'pos' (see --help)"},
};

static void test_bad_values(void **state) {
  (void)state;
  for (size_t i = 0; i < sizeof(bad_cases) / sizeof(bad_cases[0]); i++) {
    options_t o;
    char err[256];
    int rc = parse_line(bad_cases[i].args, &o, stdout, err, sizeof(err));
    if (rc != -EINVAL || strcmp(err, bad_cases[i].message) != 0)
      fail_msg("'%s': rc %d, message '%s', want -EINVAL and '%s'", bad_cases[i].args, rc, err,
               bad_cases[i].message);
    assert_null(strchr(err, '\n'));
  }
}

/* The text options_parse() wrote to its stream for line. */
static void printed(const char *line, char *text, size_t cap) {
  FILE *f = tmpfile();
  assert_non_null(f);
  options_t o;
  char err[256];
  assert_int_equal(parse_line(line, &o, f, err, sizeof(err)), OPTIONS_DONE);
  rewind(f);
  size_t n = fread(text, 1, cap - 1, f);
  text[n] = 0;
  fclose(f);
}

static void test_help_and_version(void **state) {
  (void)state;
  static char text[8192];
  printed("--help", text, sizeof(text));
  assert_string_equal(text, options_usage);
  const char head[] = "usage: vsn-edge (--device PATH | --images DIR | --raw FILE --size WxH)";
  assert_true(strncmp(text, head, strlen(head)) == 0);
  /* Every option that takes a value is in the text. */
  assert_non_null(strstr(text, "--status-interval S"));
  assert_non_null(strstr(text, "--learn-frames N"));
  printed("--images d --threshold 40 -h", text, sizeof(text));
  assert_string_equal(text, options_usage);
  /* --help wins over a later bad value, not over an earlier one. */
  printed("--help --threshold 300", text, sizeof(text));
  assert_string_equal(text, options_usage);
  options_t o;
  char err[256];
  assert_int_equal(parse_line("--threshold 300 --help", &o, stdout, err, sizeof(err)), -EINVAL);

  printed("--version", text, sizeof(text));
  char want[256];
  snprintf(want, sizeof(want), "%s\n", edge_version);
  assert_string_equal(text, want);
  assert_true(strncmp(text, "vsn-edge ", 9) == 0);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_defaults),
      cmocka_unit_test(test_good_values),
      cmocka_unit_test(test_bad_values),
      cmocka_unit_test(test_help_and_version),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
