/* vsn-edge: the camera-board program. Frames from V4L2 or files -> blob
 * detector -> one vsn.blob_list_t per frame over LCM (+ status ~1/s, CSV,
 * saved frames). Everything is allocated before the first frame. */
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <linux/videodev2.h>

#include "edge/blobs.h"
#include "edge/filesrc.h"
#include "edge/pgm.h"
#include "edge/publish.h"
#include "edge/source.h"
#include "edge/v4l2src.h"

#define VSN_EDGE_VERSION "vsn-edge 0.1"

static const char usage[] =
    "usage: vsn-edge (--device PATH | --images DIR | --raw FILE --size WxH) [options]\n"
    "Finds IR marker blobs in every frame and publishes one vsn.blob_list_t per frame\n"
    "on LCM channel VSN_BLOBS_<camera-id> and a vsn.edge_status_t about once a second\n"
    "on VSN_STATUS_<camera-id>.\n"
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
    "  --save-frames DIR     write frames as PGM (DIR/frame_NNNNNN.pgm)\n"
    "  --every N             with --save-frames: every Nth frame (default 1)\n"
    "  --status-interval S   seconds between status messages (default 1)\n"
    "  --quiet               no summary on stderr\n"
    "  --help, --version\n";

typedef struct options {
  const char *device, *images, *raw;
  int width, height;
  double fps;
  uint32_t fourcc;
  const char *fourcc_name;
  int exposure_us;
  float gain;
  int buffers;
  long long frames;
  blobs_config_t det;
  const char *mask, *learn_mask;
  int learn_frames;
  int camera_id;
  const char *lcm_url;
  int use_lcm;
  const char *csv;
  const char *save_dir;
  int every;
  double status_interval;
  int quiet;
} options_t;

static volatile sig_atomic_t stop_requested = 0;
static void on_signal(int sig) {
  (void)sig;
  stop_requested = 1;
}

/* ---- option parsing ---------------------------------------------------------------- */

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

/* Options that take a value, each followed by a space. */
static const char value_options[] =
    "--device --images --raw --size --fps --pixel-format --exposure-us --gain --buffers "
    "--frames --threshold --min-area --max-area --max-elongation --max-blobs --mask "
    "--learn-mask --learn-frames --camera-id --lcm-url --csv --save-frames --every "
    "--status-interval ";

/* Returns 0, 1 (--help / --version printed), or -EINVAL with err set. */
static int parse_args(int argc, char **argv, options_t *o, char *err, int errlen) {
  memset(o, 0, sizeof(*o));
  o->det = blobs_config_default();
  o->learn_frames = 10;
  o->use_lcm = 1;
  o->every = 1;
  o->status_interval = 1.0;
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
      fputs(usage, stdout);
      return 1;
    }
    if (!strcmp(a, "--version")) {
      puts(VSN_EDGE_VERSION);
      return 1;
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
    if (!strstr(value_options, a) || a[2] == 0 || strchr(a, ' ')) {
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
  return 0;
}

/* ---- the mask ----------------------------------------------------------------------- */

static int load_mask(const char *path, int w, int h, uint8_t *mask, char *err, int errlen) {
  struct stat st;
  if (stat(path, &st) != 0) {
    snprintf(err, (size_t)errlen, "%s: %s", path, strerror(errno));
    return -errno;
  }
  size_t cap = (size_t)st.st_size;
  uint8_t *buf = malloc(cap ? cap : 1);
  if (!buf) return -ENOMEM;
  long n = pgm_read_file(path, buf, cap);
  pgm_header_t hd;
  char why[128];
  int rc = 0;
  if (n < 0) {
    snprintf(err, (size_t)errlen, "%s: %s", path, strerror((int)-n));
    rc = (int)n;
  } else if (pgm_parse(buf, (size_t)n, &hd, why, sizeof(why)) != 0) {
    snprintf(err, (size_t)errlen, "%s: %s", path, why);
    rc = -EINVAL;
  } else if (hd.width != w || hd.height != h) {
    snprintf(err, (size_t)errlen, "%s: mask is %dx%d, frames are %dx%d", path, hd.width, hd.height,
             w, h);
    rc = -EINVAL;
  } else {
    pgm_to_8bit(buf, &hd, mask, w);
  }
  free(buf);
  return rc;
}

/* Marks the bright pixels of a learning frame. */
static void learn_frame(const blobs_frame_t *f, int thr, uint8_t *seen) {
  for (int y = 0; y < f->height; y++) {
    const uint8_t *r = f->buf + (size_t)y * (size_t)f->stride;
    for (int x = 0; x < f->width; x++)
      if (r[x] > thr) seen[(size_t)y * f->width + x] = 1;
  }
}

/* mask = seen grown by `grow` pixels (square), 255 where masked. */
static void grow_mask(const uint8_t *seen, int w, int h, int grow, uint8_t *mask) {
  memset(mask, 0, (size_t)w * h);
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++) {
      if (!seen[(size_t)y * w + x]) continue;
      for (int yy = y - grow; yy <= y + grow; yy++)
        for (int xx = x - grow; xx <= x + grow; xx++)
          if (xx >= 0 && yy >= 0 && xx < w && yy < h) mask[(size_t)yy * w + xx] = 255;
    }
}

/* ---- status --------------------------------------------------------------------------- */

typedef struct stats {
  int64_t frames, dropped, errors, reconnects;
  int64_t output_errors; /* failed publishes and frame/mask writes (errors is the source's) */
  int64_t saves_failed;  /* --save-frames files not written */
  int64_t last_status_us, frames_at_last;
  char source[1100], pixfmt[8], message[400];
  int state, width, height;
} stats_t;

static void send_status(publish_t *pub, const options_t *o, const blobs_config_t *det, stats_t *s,
                        int64_t now) {
  vsn_edge_status_t m;
  memset(&m, 0, sizeof(m));
  double dt = (now - s->last_status_us) * 1e-6;
  m.camera_id = (int16_t)o->camera_id;
  m.t_realtime_us = source_now_realtime_us();
  m.state = (int8_t)s->state;
  m.fps = s->last_status_us > 0 && dt > 0 ? (float)((s->frames - s->frames_at_last) / dt) : 0.f;
  m.frames = s->frames;
  m.frames_dropped = s->dropped;
  m.errors = s->errors + s->output_errors;
  m.reconnects = s->reconnects;
  m.source = s->source;
  m.pixel_format = s->pixfmt;
  m.width = (int16_t)s->width;
  m.height = (int16_t)s->height;
  m.threshold = (int16_t)det->threshold;
  m.min_area = det->min_area;
  m.max_area = det->max_area;
  m.max_elongation = det->max_elongation;
  m.max_blobs = (int16_t)det->max_blobs;
  m.exposure_us = o->exposure_us;
  m.gain = o->gain;
  m.frame_rate = (float)o->fps;
  m.version = VSN_EDGE_VERSION;
  m.message = s->message;
  publish_status(pub, &m);
  s->last_status_us = now;
  s->frames_at_last = s->frames;
}

/* ---- main -------------------------------------------------------------------------------- */

int main(int argc, char **argv) {
  options_t o;
  char err[512] = "";
  int prc = parse_args(argc, argv, &o, err, sizeof(err));
  if (prc == 1) return 0;
  if (prc < 0) {
    fprintf(stderr, "vsn-edge: %s\n", err);
    return 2;
  }

  /* Step: open the source; its size sizes everything else. */
  filesrc_t fs;
  v4l2src_t vs;
  int is_v4l2 = o.device != NULL;
  stats_t st;
  memset(&st, 0, sizeof(st));
  int rc;
  if (is_v4l2) {
    v4l2src_config_t vc;
    memset(&vc, 0, sizeof(vc));
    vc.device = o.device;
    vc.width = o.width;
    vc.height = o.height;
    vc.fourcc = o.fourcc;
    vc.fps = o.fps;
    vc.exposure_us = o.exposure_us;
    vc.gain = o.gain;
    vc.n_buffers = o.buffers;
    rc = v4l2src_open(&vs, &vc, err, sizeof(err));
    if (rc == 0) {
      st.width = vs.width;
      st.height = vs.height;
      v4l2src_fourcc_name(vs.fourcc, st.pixfmt);
      snprintf(st.source, sizeof(st.source), "%s", o.device);
      snprintf(st.message, sizeof(st.message), "%s", vs.message);
      if (vs.message[0] && !o.quiet) fprintf(stderr, "vsn-edge: %s\n", vs.message);
    }
  } else if (o.images) {
    rc = filesrc_open_images(&fs, o.images, o.fps, err, sizeof(err));
    snprintf(st.source, sizeof(st.source), "images:%s", o.images);
    snprintf(st.pixfmt, sizeof(st.pixfmt), "PGM");
  } else {
    rc = filesrc_open_raw(&fs, o.raw, o.width, o.height, o.fps, err, sizeof(err));
    snprintf(st.source, sizeof(st.source), "raw:%s", o.raw);
    snprintf(st.pixfmt, sizeof(st.pixfmt), "GREY");
  }
  if (rc != 0) {
    fprintf(stderr, "vsn-edge: %s\n", err);
    return 1;
  }
  if (!is_v4l2) {
    st.width = fs.width;
    st.height = fs.height;
  }

  /* Step: everything the frame loop needs, allocated once. */
  int exit_code = 0;
  blobs_t det;
  publish_t pub;
  memset(&pub, 0, sizeof(pub));
  uint8_t *mask = NULL, *seen = NULL;
  int det_ok = 0, pub_ok = 0;
  if (blobs_init(&det, st.width, st.height) != 0) {
    fprintf(stderr, "vsn-edge: cannot size the detector for %dx%d\n", st.width, st.height);
    exit_code = 1;
    goto done;
  }
  det_ok = 1;
  blobs_config_t cfg = o.det;
  size_t npix = (size_t)st.width * (size_t)st.height;
  if (o.mask || o.learn_mask) {
    mask = calloc(npix, 1);
    seen = o.learn_mask ? calloc(npix, 1) : NULL;
    if (!mask || (o.learn_mask && !seen)) {
      fprintf(stderr, "vsn-edge: out of memory\n");
      exit_code = 1;
      goto done;
    }
  }
  if (o.mask) {
    if (load_mask(o.mask, st.width, st.height, mask, err, sizeof(err)) != 0) {
      fprintf(stderr, "vsn-edge: %s\n", err);
      exit_code = 1;
      goto done;
    }
    cfg.mask = mask;
    cfg.mask_stride = st.width;
  }
  if (publish_init(&pub, o.use_lcm, o.lcm_url, o.camera_id, err, sizeof(err)) != 0) {
    fprintf(stderr, "vsn-edge: %s\n", err);
    exit_code = 1;
    goto done;
  }
  pub_ok = 1;
  if (o.csv && publish_open_csv(&pub, o.csv, err, sizeof(err)) != 0) {
    fprintf(stderr, "vsn-edge: %s\n", err);
    exit_code = 1;
    goto done;
  }
  if (o.save_dir) {
    struct stat sd;
    if (stat(o.save_dir, &sd) != 0 || !S_ISDIR(sd.st_mode)) {
      fprintf(stderr, "vsn-edge: %s: not a directory\n", o.save_dir);
      exit_code = 1;
      goto done;
    }
  }

  struct sigaction sa;
  memset(&sa, 0, sizeof(sa));
  sa.sa_handler = on_signal; /* no SA_RESTART: poll() returns EINTR */
  sigaction(SIGINT, &sa, NULL);
  sigaction(SIGTERM, &sa, NULL);

  st.state = VSN_EDGE_STATUS_T_STATE_STREAMING;
  int64_t interval_us = (int64_t)(o.status_interval * 1e6);
  send_status(&pub, &o, &cfg, &st, source_now_mono_us());
  int64_t pending_dropped = 0; /* reported in the next message */
  blobs_result_t res;

  /* Step: the frame loop. */
  while (!stop_requested && (o.frames == 0 || st.frames < o.frames)) {
    source_frame_t f;
    int got;
    if (is_v4l2) {
      got = v4l2src_next(&vs, &f, 200);
      st.errors = vs.errors;
      st.reconnects = vs.reconnects;
      st.state = vs.state == V4L2SRC_STREAMING ? VSN_EDGE_STATUS_T_STATE_STREAMING
                                               : VSN_EDGE_STATUS_T_STATE_RECONNECTING;
      if (vs.message[0] && strcmp(vs.message, st.message) != 0) {
        snprintf(st.message, sizeof(st.message), "%s", vs.message);
        if (!o.quiet) fprintf(stderr, "vsn-edge: %s\n", vs.message);
      }
    } else {
      got = filesrc_next(&fs, &f, err, sizeof(err));
      if (got < 0) {
        fprintf(stderr, "vsn-edge: %s\n", err);
        exit_code = 1;
        break;
      }
      if (got == 0) break;
    }
    int64_t now = source_now_mono_us();
    if (got == 1) {
      if (blobs_detect(&det, &f.img, &cfg, &res) != 0) {
        /* A frame of another size than the detector was sized for. */
        st.errors++;
        snprintf(st.message, sizeof(st.message), "frame %dx%d does not fit the detector",
                 f.img.width, f.img.height);
        continue;
      }
      st.frames++;
      st.dropped += f.dropped;
      pending_dropped += f.dropped;
      publish_meta_t m;
      memset(&m, 0, sizeof(m));
      m.sequence = f.sequence;
      m.t_mono_us = f.t_mono_us;
      m.t_realtime_us = f.t_realtime_us;
      m.exposure_us = o.exposure_us;
      m.gain = o.gain;
      m.threshold = cfg.threshold;
      m.flags = (f.monotonic ? 0 : VSN_BLOB_LIST_T_FLAG_TIMESTAMP_NOT_MONOTONIC) |
                (cfg.mask ? VSN_BLOB_LIST_T_FLAG_MASKED : 0);
      m.frames_dropped = (int32_t)pending_dropped;
      int pr = publish_blobs(&pub, &f.img, &m, &res, f.index);
      if (pr == 0) {
        pending_dropped = 0;
      } else {
        st.output_errors++;
        snprintf(st.message, sizeof(st.message), "LCM publish failed (%lld messages so far)",
                 (long long)pub.publish_errors);
      }
      if (o.save_dir && f.index % o.every == 0) {
        char path[1400];
        snprintf(path, sizeof(path), "%s/frame_%06lld.pgm", o.save_dir, (long long)f.index);
        int wr = pgm_write_8bit(path, f.img.buf, f.img.width, f.img.height, f.img.stride);
        if (wr != 0) {
          st.output_errors++;
          st.saves_failed++;
          snprintf(st.message, sizeof(st.message), "%.300s: %s", path, strerror(-wr));
          if (st.saves_failed == 1) fprintf(stderr, "vsn-edge: %s\n", st.message);
        }
      }
      if (o.learn_mask && !cfg.mask) {
        learn_frame(&f.img, cfg.threshold, seen);
        if (st.frames >= o.learn_frames) {
          grow_mask(seen, st.width, st.height, 2, mask);
          int wr = pgm_write_8bit(o.learn_mask, mask, st.width, st.height, st.width);
          if (wr != 0) {
            fprintf(stderr, "vsn-edge: %s: %s\n", o.learn_mask, strerror(-wr));
            exit_code = 1;
            break;
          }
          cfg.mask = mask;
          cfg.mask_stride = st.width;
          snprintf(st.message, sizeof(st.message), "mask learned from %d frames: %s",
                   o.learn_frames, o.learn_mask);
        }
      }
    }
    if (now - st.last_status_us >= interval_us) send_status(&pub, &o, &cfg, &st, now);
  }

  st.state = VSN_EDGE_STATUS_T_STATE_STOPPED;
  send_status(&pub, &o, &cfg, &st, source_now_mono_us());
  if (!o.quiet)
    fprintf(stderr, "vsn-edge: %lld frames, %lld dropped, %lld errors, %lld reconnects\n",
            (long long)st.frames, (long long)st.dropped, (long long)(st.errors + st.output_errors),
            (long long)st.reconnects);
  /* Outputs that are files must be complete: a failed write is an exit 1. */
  if (st.saves_failed > 0) {
    fprintf(stderr, "vsn-edge: %lld frames could not be saved to %s\n", (long long)st.saves_failed,
            o.save_dir);
    exit_code = 1;
  }

done:
  if (pub_ok) {
    /* Nothing partial: drop the CSV of a failed run. */
    if (exit_code != 0) publish_discard_csv(&pub);
    const int had_csv = pub.csv != NULL;
    const int to_file = pub.log_on;
    int cr = publish_close(&pub);
    if (cr != 0 && had_csv) {
      fprintf(stderr, "vsn-edge: %s: write failed: %s\n", o.csv, strerror(-cr));
      exit_code = 1;
    }
    /* A log (file://...?mode=w) must be complete: a failed write is exit 1. */
    if (pub.publish_errors > 0) {
      fprintf(stderr, "vsn-edge: %lld LCM messages could not be published%s\n",
              (long long)pub.publish_errors, to_file ? " (no log written)" : "");
      if (to_file) exit_code = 1;
    }
  }
  if (det_ok) blobs_release(&det);
  free(mask);
  free(seen);
  if (is_v4l2)
    v4l2src_close(&vs);
  else
    filesrc_close(&fs);
  return exit_code;
}
