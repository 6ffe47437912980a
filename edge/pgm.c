/* pgm: see pgm.h. */
#include "edge/pgm.h"

#include "edge/atomic_file.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <sys/uio.h>
#include <unistd.h>

static int fail(char *err, int errlen, const char *msg) {
  if (err && errlen > 0) snprintf(err, (size_t)errlen, "%s", msg);
  return -EINVAL;
}

/* Skips whitespace and # comments, then reads one decimal number. */
static int read_number(const uint8_t *buf, size_t len, size_t *pos, long *out) {
  size_t p = *pos;
  for (;;) {
    while (p < len && (buf[p] == ' ' || buf[p] == '\t' || buf[p] == '\n' || buf[p] == '\r')) p++;
    if (p < len && buf[p] == '#') {
      while (p < len && buf[p] != '\n') p++;
      continue;
    }
    break;
  }
  if (p >= len || buf[p] < '0' || buf[p] > '9') return -1;
  long v = 0;
  while (p < len && buf[p] >= '0' && buf[p] <= '9') {
    v = v * 10 + (buf[p] - '0');
    if (v > 1000000) return -1;
    p++;
  }
  *pos = p;
  *out = v;
  return 0;
}

int pgm_parse(const uint8_t *buf, size_t len, pgm_header_t *h, char *err, int errlen) {
  if (len < 2 || buf[0] != 'P' || buf[1] != '5')
    return fail(err, errlen, "not a binary PGM (P5) file");
  size_t p = 2;
  long w, ht, maxval;
  if (read_number(buf, len, &p, &w) || read_number(buf, len, &p, &ht) ||
      read_number(buf, len, &p, &maxval))
    return fail(err, errlen, "malformed PGM header");
  if (w < 1 || ht < 1 || w > 32767 || ht > 32767)
    return fail(err, errlen, "PGM size out of range (1..32767)");
  if (maxval < 1 || maxval > 65535) return fail(err, errlen, "PGM maxval out of range");
  if (p >= len) return fail(err, errlen, "PGM has no samples");
  p++; /* exactly one whitespace byte before the samples */
  size_t bps = maxval > 255 ? 2 : 1;
  if (len - p < (size_t)w * (size_t)ht * bps) return fail(err, errlen, "PGM is truncated");
  h->width = (int)w;
  h->height = (int)ht;
  h->maxval = (int)maxval;
  h->data_off = p;
  return 0;
}

void pgm_to_8bit(const uint8_t *buf, const pgm_header_t *h, uint8_t *dst, int dst_stride) {
  const uint8_t *s = buf + h->data_off;
  const uint32_t mv = (uint32_t)h->maxval;
  for (int y = 0; y < h->height; y++) {
    uint8_t *d = dst + (size_t)y * (size_t)dst_stride;
    if (mv == 255) {
      memcpy(d, s, (size_t)h->width);
      s += h->width;
    } else if (mv < 255) {
      for (int x = 0; x < h->width; x++, s++) {
        uint32_t v = *s > mv ? mv : *s;
        d[x] = (uint8_t)((v * 255u + mv / 2) / mv);
      }
    } else {
      for (int x = 0; x < h->width; x++, s += 2) {
        uint32_t v = ((uint32_t)s[0] << 8) | s[1];
        if (v > mv) v = mv;
        d[x] = (uint8_t)((v * 255u + mv / 2) / mv);
      }
    }
  }
}

long pgm_read_file(const char *path, uint8_t *buf, size_t cap) {
  int fd = open(path, O_RDONLY | O_CLOEXEC);
  if (fd < 0) return -errno;
  size_t n = 0;
  for (;;) {
    if (n == cap) {
      uint8_t extra;
      ssize_t r = read(fd, &extra, 1);
      close(fd);
      return r == 0 ? (long)n : -EFBIG;
    }
    ssize_t r = read(fd, buf + n, cap - n);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) {
      int e = errno;
      close(fd);
      return -e;
    }
    if (r == 0) break;
    n += (size_t)r;
  }
  close(fd);
  return (long)n;
}

static int write_all(int fd, const uint8_t *p, size_t n) {
  while (n > 0) {
    ssize_t r = write(fd, p, n);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) return -errno;
    p += r;
    n -= (size_t)r;
  }
  return 0;
}

int pgm_write_8bit(const char *path, const uint8_t *pix, int width, int height, int stride) {
  atomic_file_t out;
  int rc = atomic_file_open(&out, path, NULL, 0);
  if (rc != 0) return rc;
  char hdr[64];
  int hl = snprintf(hdr, sizeof(hdr), "P5\n%d %d\n255\n", width, height);
  rc = write_all(out.fd, (const uint8_t *)hdr, (size_t)hl);
  for (int y = 0; rc == 0 && y < height; y++)
    rc = write_all(out.fd, pix + (size_t)y * (size_t)stride, (size_t)width);
  if (rc != 0) {
    atomic_file_discard(&out);
    return rc;
  }
  return atomic_file_commit(&out);
}
