/* mask: the static mask (mask.h). */
#include "edge/mask.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "edge/pgm.h"

int mask_load(const char *path, int w, int h, uint8_t *mask, char *err, int errlen) {
  struct stat st;
  if (stat(path, &st) != 0) {
    const int e = errno;
    snprintf(err, (size_t)errlen, "%s: %s", path, strerror(e));
    return -e;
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

void mask_learn_frame(const blobs_frame_t *f, int thr, uint8_t *seen) {
  for (int y = 0; y < f->height; y++) {
    const uint8_t *r = f->buf + (size_t)y * (size_t)f->stride;
    for (int x = 0; x < f->width; x++)
      if (r[x] > thr) seen[(size_t)y * f->width + x] = 1;
  }
}

void mask_grow(const uint8_t *seen, int w, int h, int grow, uint8_t *mask) {
  memset(mask, 0, (size_t)w * h);
  for (int y = 0; y < h; y++)
    for (int x = 0; x < w; x++) {
      if (!seen[(size_t)y * w + x]) continue;
      for (int yy = y - grow; yy <= y + grow; yy++)
        for (int xx = x - grow; xx <= x + grow; xx++)
          if (xx >= 0 && yy >= 0 && xx < w && yy < h) mask[(size_t)yy * w + xx] = 255;
    }
}
