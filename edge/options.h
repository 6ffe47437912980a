/* options: vsn-edge's command line. options_parse() checks every value
 * (range, whole string) and the combinations, and fills options_t; it never
 * exits and prints only --help / --version (to `out`). A bad command line is
 * a one-line message in err, e.g. "--threshold: '300' is not an integer in
 * 0..255", which the caller prints after "vsn-edge: ". */
#ifndef VSN_EDGE_OPTIONS_H
#define VSN_EDGE_OPTIONS_H

#include <stdint.h>
#include <stdio.h>

#include "edge/blobs.h"

/* The --help text. */
extern const char options_usage[];

typedef struct options {
  const char *device, *images, *raw; /* the source: exactly one is set */
  int width, height;                 /* --size, pixels (0 = not given) */
  double fps;                        /* V4L2: requested; files: replay pace; 0 = default */
  uint32_t fourcc;                   /* --pixel-format, 0 = the first one offered */
  const char *fourcc_name;           /* as given */
  int exposure_us;                   /* 0 = driver's */
  float gain;                        /* 0 = driver's */
  int buffers;                       /* 0 = v4l2src's default */
  long long frames;                  /* stop after this many, 0 = never */
  blobs_config_t det;                /* the detector's settings (no mask) */
  const char *mask, *learn_mask;     /* at most one is set */
  int learn_frames;                  /* frames a mask is learned from */
  int camera_id;                     /* 0..32767 */
  const char *lcm_url;               /* NULL = LCM's default */
  int use_lcm;                       /* 0 with --no-lcm */
  const char *csv;                   /* NULL = no CSV */
  const char *save_dir;              /* NULL = no --save-frames */
  int every;                         /* save every Nth frame */
  double status_interval;            /* seconds between status messages */
  int quiet;                         /* no summary on stderr */
} options_t;

/* options_parse()'s outcomes (a bad command line is -EINVAL). */
enum {
  OPTIONS_RUN = 0,  /* o is filled: run */
  OPTIONS_DONE = 1, /* --help or --version printed: exit 0 */
};

/* Parses argv[1..argc-1] into o (the strings stay argv's). Returns
 * OPTIONS_RUN, OPTIONS_DONE, or -EINVAL with a one-line reason in err. */
int options_parse(int argc, char **argv, options_t *o, FILE *out, char *err, int errlen);

#endif
