/* options: vsn-edge's command line (options.h). */
#include "edge/options.h"

#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "edge/v4l2src.h"
#include "edge/version.h"

const char options_usage[] =
    "usage: vsn-edge (--device PATH | --images DIR | --raw FILE --size WxH) [options]\n"
    "Finds IR marker blobs in every frame and publishes one vsn.blob_list_t per frame\n"
    "on LCM channel VSN_BLOBS_<camera-id> and a vsn.edge_status_t about once a second\n"
    "on VSN_STATUS_<camera-id>. Takes new settings (vsn.edge_config_t, `vsncal cameras set`)\n"
    "from VSN_CONFIG_<camera-id> and VSN_CONFIG_all.\n"
    "\n"
    "Sources (exactly one):\n"
    "  --device PATH         V4L2 capture device, e.g. /dev/video0\n"
    "  --images DIR          directory of 8- or 16-bit binary PGM frames, in name order\n"
    "  --raw FILE            stream of raw Y8 frames ('-' = stdin); needs --size\n"
    "Source options:\n"
    "  --size WxH            frame size (raw: required; V4L2: requested)\n"
    "  --fps N               V4L2: frame rate to request; files: replay pace (default: as fast\n"
    "                        as possible)\n"
    "  --pixel-format F      V4L2: GREY (= Y8), Y10, Y12, Y16, NV12, YU12 or YUYV (default:\n"
    "                        the first of GREY, Y16, Y12, Y10, NV12, YU12, YUYV offered)\n"
    "  --exposure-us N       V4L2: manual exposure, microseconds (default: driver's)\n"
    "  --gain G              V4L2: gain in driver units (default: driver's)\n"
    "  --buffers N           V4L2: mmap buffers, 3..8 (default 4)\n"
    "  --frames N            stop after N frames (default: until the source ends / a signal)\n"
    "Detector:\n"
    "  --threshold T         a pixel is bright when its 8-bit value > T (default 64)\n"
    "  --min-area N          smallest blob, pixels (default 2)\n"
    "  --max-area N          largest blob, pixels (default 0 = no limit)\n"
    "  --max-elongation E    largest ratio of the principal axes (default 0 = no limit)\n"
    "  --max-blobs N         blob cap per frame, 1..40 (default 40; more sets FLAG_BLOB_OVERFLOW)\n"
    "  --mask FILE           static mask PGM of the frame size: nonzero pixels are ignored\n"
    "  --learn-mask FILE     learn the mask from the first --learn-frames frames (wand out of\n"
    "                        view): pixels above threshold, grown by 2 px; write FILE, use it\n"
    "  --learn-frames N      frames to learn the mask from (default 10)\n"
    "Output:\n"
    "  --camera-id N         0..32767 (default 0)\n"
    "  --lcm-url URL         LCM provider (default: LCM's; file:///path?mode=w writes a log)\n"
    "  --no-lcm              do not publish on LCM\n"
    "  --csv FILE            also write the blobs as CSV: frame,camera,u,v,area,intensity\n"
    "  --save-frames DIR     write frames as PGM (DIR/frame_NNNNNN.pgm); a config from the\n"
    "                        host can stop and restart the saving\n"
    "  --every N             with --save-frames: every Nth frame (default 1)\n"
    "  --status-interval S   seconds between status messages (default 1)\n"
    "  --quiet               no summary on stderr\n"
    "  --help, --version\n";

static int bad(char *err, int errlen, const char *opt, const char *val, const char *want) {
  snprintf(err, (size_t)errlen, "%s: '%s' is not %s", opt, val, want);
  return -EINVAL;
}

static int parse_long(const char *opt, const char *s, long lo, long hi, long *out, char *err,
                      int errlen) {
  char *end;
  errno = 0;
  long v = strtol(s, &end, 10);
  if (errno || end == s || *end || v < lo || v > hi) {
    char want[64];
    snprintf(want, sizeof(want), "an integer in %ld..%ld", lo, hi);
    return bad(err, errlen, opt, s, want);
  }
  *out = v;
  return 0;
}

static int parse_double(const char *opt, const char *s, double lo, double hi, double *out,
                        char *err, int errlen) {
  char *end;
  errno = 0;
  double v = strtod(s, &end);
  if (errno || end == s || *end || !(v >= lo && v <= hi)) {
    char want[64];
    snprintf(want, sizeof(want), "a number in %g..%g", lo, hi);
    return bad(err, errlen, opt, s, want);
  }
  *out = v;
  return 0;
}

static int parse_size(const char *opt, const char *s, int *w, int *h, char *err, int errlen) {
  char *end;
  long a = strtol(s, &end, 10);
  if (end == s || (*end != 'x' && *end != 'X')) return bad(err, errlen, opt, s, "WxH");
  const char *p = end + 1;
  long b = strtol(p, &end, 10);
  if (end == p || *end || a < 1 || b < 1 || a > 32767 || b > 32767)
    return bad(err, errlen, opt, s, "WxH with 1..32767 pixels each");
  *w = (int)a;
  *h = (int)b;
  return 0;
}

/* The options that take a value (the others: --help, -h, --version, --no-lcm, --quiet). */
static const char *const value_options[] = {
    "--device",     "--images",         "--raw",         "--size",
    "--fps",        "--pixel-format",   "--exposure-us", "--gain",
    "--buffers",    "--frames",         "--threshold",   "--min-area",
    "--max-area",   "--max-elongation", "--max-blobs",   "--mask",
    "--learn-mask", "--learn-frames",   "--camera-id",   "--lcm-url",
    "--csv",        "--save-frames",    "--every",       "--status-interval",
};

static int takes_value(const char *a) {
  for (size_t i = 0; i < sizeof(value_options) / sizeof(value_options[0]); i++)
    if (!strcmp(a, value_options[i])) return 1;
  return 0;
}

int options_parse(int argc, char **argv, options_t *o, FILE *out, char *err, int errlen) {
  memset(o, 0, sizeof(*o));
  o->det = blobs_config_default();
  o->learn_frames = 10;
  o->use_lcm = 1;
  o->every = 1;
  o->status_interval = 1.0;
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
      fputs(options_usage, out);
      return OPTIONS_DONE;
    }
    if (!strcmp(a, "--version")) {
      fprintf(out, "%s\n", edge_version);
      return OPTIONS_DONE;
    }
    if (!strcmp(a, "--no-lcm")) {
      o->use_lcm = 0;
      continue;
    }
    if (!strcmp(a, "--quiet")) {
      o->quiet = 1;
      continue;
    }
    if (strncmp(a, "--", 2) != 0) {
      snprintf(err, (size_t)errlen, "unexpected argument '%s' (see --help)", a);
      return -EINVAL;
    }
    if (!takes_value(a)) {
      snprintf(err, (size_t)errlen, "unknown option '%s' (see --help)", a);
      return -EINVAL;
    }
    if (i + 1 >= argc) {
      snprintf(err, (size_t)errlen, "%s needs a value (see --help)", a);
      return -EINVAL;
    }
    const char *v = argv[++i];
    long l;
    double d;
    int rc = 0;
    if (!strcmp(a, "--device")) {
      o->device = v;
    } else if (!strcmp(a, "--images")) {
      o->images = v;
    } else if (!strcmp(a, "--raw")) {
      o->raw = v;
    } else if (!strcmp(a, "--size")) {
      rc = parse_size(a, v, &o->width, &o->height, err, errlen);
    } else if (!strcmp(a, "--fps")) {
      rc = parse_double(a, v, 0, 10000, &o->fps, err, errlen);
    } else if (!strcmp(a, "--pixel-format")) {
      o->fourcc = v4l2src_fourcc_parse(v);
      o->fourcc_name = v;
      if (!o->fourcc)
        rc = bad(err, errlen, a, v, "one of GREY, Y8, Y10, Y12, Y16, NV12, YU12, YUYV");
    } else if (!strcmp(a, "--exposure-us")) {
      if (!(rc = parse_long(a, v, 1, 10000000, &l, err, errlen))) o->exposure_us = (int)l;
    } else if (!strcmp(a, "--gain")) {
      if (!(rc = parse_double(a, v, 0, 1e6, &d, err, errlen))) o->gain = (float)d;
    } else if (!strcmp(a, "--buffers")) {
      if (!(rc = parse_long(a, v, V4L2SRC_MIN_BUFFERS, V4L2SRC_MAX_BUFFERS, &l, err, errlen)))
        o->buffers = (int)l;
    } else if (!strcmp(a, "--frames")) {
      if (!(rc = parse_long(a, v, 0, LONG_MAX, &l, err, errlen))) o->frames = l;
    } else if (!strcmp(a, "--threshold")) {
      if (!(rc = parse_long(a, v, 0, 255, &l, err, errlen))) o->det.threshold = (int)l;
    } else if (!strcmp(a, "--min-area")) {
      if (!(rc = parse_long(a, v, 1, INT_MAX, &l, err, errlen))) o->det.min_area = (int)l;
    } else if (!strcmp(a, "--max-area")) {
      if (!(rc = parse_long(a, v, 0, INT_MAX, &l, err, errlen))) o->det.max_area = (int)l;
    } else if (!strcmp(a, "--max-elongation")) {
      if (!(rc = parse_double(a, v, 0, 1e6, &d, err, errlen))) o->det.max_elongation = (float)d;
      if (!rc && d != 0 && d < 1) rc = bad(err, errlen, a, v, "0 (no limit) or >= 1");
    } else if (!strcmp(a, "--max-blobs")) {
      if (!(rc = parse_long(a, v, 1, BLOBS_MAX_BLOBS, &l, err, errlen))) o->det.max_blobs = (int)l;
    } else if (!strcmp(a, "--mask")) {
      o->mask = v;
    } else if (!strcmp(a, "--learn-mask")) {
      o->learn_mask = v;
    } else if (!strcmp(a, "--learn-frames")) {
      if (!(rc = parse_long(a, v, 1, 100000, &l, err, errlen))) o->learn_frames = (int)l;
    } else if (!strcmp(a, "--camera-id")) {
      if (!(rc = parse_long(a, v, 0, 32767, &l, err, errlen))) o->camera_id = (int)l;
    } else if (!strcmp(a, "--lcm-url")) {
      o->lcm_url = v;
    } else if (!strcmp(a, "--csv")) {
      o->csv = v;
    } else if (!strcmp(a, "--save-frames")) {
      o->save_dir = v;
    } else if (!strcmp(a, "--every")) {
      if (!(rc = parse_long(a, v, 1, INT_MAX, &l, err, errlen))) o->every = (int)l;
    } else if (!strcmp(a, "--status-interval")) {
      rc = parse_double(a, v, 0.01, 3600, &o->status_interval, err, errlen);
    } else {
      snprintf(err, (size_t)errlen, "unknown option '%s' (see --help)", a);
      return -EINVAL;
    }
    if (rc) return rc;
  }
  int n_src = !!o->device + !!o->images + !!o->raw;
  if (n_src != 1) {
    snprintf(err, (size_t)errlen, "give exactly one of --device, --images, --raw (see --help)");
    return -EINVAL;
  }
  if (o->raw && !o->width) {
    snprintf(err, (size_t)errlen, "--raw needs --size WxH");
    return -EINVAL;
  }
  if (o->mask && o->learn_mask) {
    snprintf(err, (size_t)errlen, "--mask and --learn-mask exclude each other");
    return -EINVAL;
  }
  if (blobs_config_check(&o->det, err, errlen) != 0) return -EINVAL;
  return OPTIONS_RUN;
}
