/* filesrc: frames from files for replay, tests and benchmarks.
 *   images: a directory of 8- or 16-bit binary PGM files (*.pgm), in name
 *           (strcmp) order; every frame must have the size of the first.
 *   raw:    a stream of Y8 frames of a given size ("-" = stdin).
 * Buffers are sized at open; filesrc_next() does not allocate. */
#ifndef VSN_EDGE_FILESRC_H
#define VSN_EDGE_FILESRC_H

#include <stddef.h>
#include <stdint.h>

#include "edge/source.h"

enum { FILESRC_IMAGES = 1, FILESRC_RAW = 2 };

typedef struct filesrc {
  int kind;     /* FILESRC_* */
  char **names; /* images: file names in order [n_names], owned */
  int n_names;
  char dir[1024];    /* images: the directory */
  int fd;            /* raw: the stream, -1 when closed */
  int width, height; /* pixels */
  uint8_t *file_buf; /* images: one whole file [file_cap], owned */
  size_t file_cap;
  uint8_t *pix;        /* the 8-bit frame [width * height], owned */
  int64_t index;       /* next frame index */
  double fps;          /* pacing, frames/s; 0 = as fast as possible */
  int64_t t0_us;       /* monotonic time of frame pace_index0, for pacing */
  int64_t pace_index0; /* the frame the current pace counts from */
  char path[1280];     /* the file of the last frame, for messages */
  size_t trailing;     /* raw: bytes after the last whole frame at the end (0 = the stream
                          size is a multiple of width * height) */
} filesrc_t;

/* Return 0, or -errno with a one-line reason in err. */
int filesrc_open_images(filesrc_t *s, const char *dir, double fps, char *err, int errlen);
int filesrc_open_raw(filesrc_t *s, const char *path, int width, int height, double fps, char *err,
                     int errlen);
/* 1: a frame in *f; 0: end of the source; < 0: error (reason in err). A raw
 * stream that ends inside a frame ends there (the whole frames before count),
 * with the partial frame's bytes in s->trailing. */
int filesrc_next(filesrc_t *s, source_frame_t *f, char *err, int errlen);
void filesrc_close(filesrc_t *s);
/* Changes the replay pace from the next frame on (frames/s, 0 = as fast as
 * possible). 0, or -EINVAL. */
int filesrc_set_fps(filesrc_t *s, double fps);

#endif
