/* filesrc: see filesrc.h. */
#include "edge/filesrc.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "edge/pgm.h"

int64_t source_now_mono_us(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (int64_t)t.tv_sec * 1000000 + t.tv_nsec / 1000;
}

int64_t source_now_realtime_us(void) {
  struct timespec t;
  clock_gettime(CLOCK_REALTIME, &t);
  return (int64_t)t.tv_sec * 1000000 + t.tv_nsec / 1000;
}

static int fail(char *err, int errlen, int code, const char *fmt, const char *a, const char *b) {
  if (err && errlen > 0) snprintf(err, (size_t)errlen, fmt, a, b);
  return code;
}

static void init_common(filesrc_t *s, int kind, double fps) {
  memset(s, 0, sizeof(*s));
  s->kind = kind;
  s->fd = -1;
  s->fps = fps;
}

static int cmp_names(const void *a, const void *b) {
  return strcmp(*(char *const *)a, *(char *const *)b);
}

static int is_pgm_name(const char *n) {
  size_t l = strlen(n);
  return l > 4 && strcasecmp(n + l - 4, ".pgm") == 0 && n[0] != '.';
}

int filesrc_open_images(filesrc_t *s, const char *dir, double fps, char *err, int errlen) {
  init_common(s, FILESRC_IMAGES, fps);
  if (strlen(dir) >= sizeof(s->dir))
    return fail(err, errlen, -ENAMETOOLONG, "%s: path too long%s", dir, "");
  snprintf(s->dir, sizeof(s->dir), "%s", dir);
  DIR *d = opendir(dir);
  if (!d) return fail(err, errlen, -errno, "%s: %s", dir, strerror(errno));
  int cap = 0, rc = 0;
  size_t biggest = 0;
  struct dirent *e;
  while ((e = readdir(d)) != NULL) {
    if (!is_pgm_name(e->d_name)) continue;
    char path[1280];
    snprintf(path, sizeof(path), "%s/%s", dir, e->d_name);
    struct stat st;
    if (stat(path, &st) != 0 || !S_ISREG(st.st_mode)) continue;
    if ((size_t)st.st_size > biggest) biggest = (size_t)st.st_size;
    if (s->n_names == cap) {
      cap = cap ? 2 * cap : 64;
      char **n = realloc(s->names, sizeof(char *) * (size_t)cap);
      if (!n) {
        rc = -ENOMEM;
        break;
      }
      s->names = n;
    }
    s->names[s->n_names] = strdup(e->d_name);
    if (!s->names[s->n_names]) {
      rc = -ENOMEM;
      break;
    }
    s->n_names++;
  }
  closedir(d);
  if (rc != 0) goto fail;
  if (s->n_names == 0) {
    rc = fail(err, errlen, -ENOENT, "%s: no .pgm files%s", dir, "");
    goto fail;
  }
  qsort(s->names, (size_t)s->n_names, sizeof(char *), cmp_names);
  /* The first frame fixes the size; every file fits the file buffer. */
  s->file_cap = biggest;
  s->file_buf = malloc(biggest ? biggest : 1);
  if (!s->file_buf) {
    rc = -ENOMEM;
    goto fail;
  }
  snprintf(s->path, sizeof(s->path), "%s/%s", dir, s->names[0]);
  long n = pgm_read_file(s->path, s->file_buf, s->file_cap);
  if (n < 0) {
    rc = fail(err, errlen, (int)n, "%s: %s", s->path, strerror((int)-n));
    goto fail;
  }
  pgm_header_t h;
  char why[128];
  if (pgm_parse(s->file_buf, (size_t)n, &h, why, sizeof(why)) != 0) {
    rc = fail(err, errlen, -EINVAL, "%s: %s", s->path, why);
    goto fail;
  }
  s->width = h.width;
  s->height = h.height;
  s->pix = malloc((size_t)h.width * (size_t)h.height);
  if (!s->pix) {
    rc = -ENOMEM;
    goto fail;
  }
  return 0;
fail:
  if (rc == -ENOMEM) fail(err, errlen, rc, "%s: out of memory%s", dir, "");
  filesrc_close(s);
  return rc;
}

int filesrc_open_raw(filesrc_t *s, const char *path, int width, int height, double fps, char *err,
                     int errlen) {
  init_common(s, FILESRC_RAW, fps);
  if (width < 1 || height < 1 || width > 32767 || height > 32767)
    return fail(err, errlen, -EINVAL, "%s: bad frame size%s", path, "");
  snprintf(s->path, sizeof(s->path), "%s", path);
  s->fd = strcmp(path, "-") == 0 ? dup(0) : open(path, O_RDONLY | O_CLOEXEC);
  if (s->fd < 0) return fail(err, errlen, -errno, "%s: %s", path, strerror(errno));
  s->width = width;
  s->height = height;
  s->pix = malloc((size_t)width * (size_t)height);
  if (!s->pix) {
    filesrc_close(s);
    return fail(err, errlen, -ENOMEM, "%s: out of memory%s", path, "");
  }
  return 0;
}

/* Sleeps until frame `index` is due at the configured rate. */
static void pace(filesrc_t *s) {
  if (s->fps <= 0) return;
  if (s->index == s->pace_index0) s->t0_us = source_now_mono_us();
  int64_t due = s->t0_us + (int64_t)((double)(s->index - s->pace_index0) * 1e6 / s->fps);
  struct timespec ts = {(time_t)(due / 1000000), (long)(due % 1000000) * 1000};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR) {
  }
}

static int next_image(filesrc_t *s, char *err, int errlen) {
  snprintf(s->path, sizeof(s->path), "%s/%s", s->dir, s->names[s->index]);
  long n = pgm_read_file(s->path, s->file_buf, s->file_cap);
  if (n < 0) return fail(err, errlen, (int)n, "%s: %s", s->path, strerror((int)-n));
  pgm_header_t h;
  char why[128];
  if (pgm_parse(s->file_buf, (size_t)n, &h, why, sizeof(why)) != 0)
    return fail(err, errlen, -EINVAL, "%s: %s", s->path, why);
  if (h.width != s->width || h.height != s->height)
    return fail(err, errlen, -EINVAL, "%s: %s", s->path,
                "frame size differs from the first frame's");
  pgm_to_8bit(s->file_buf, &h, s->pix, s->width);
  return 0;
}

static int next_raw(filesrc_t *s, char *err, int errlen) {
  size_t need = (size_t)s->width * (size_t)s->height, got = 0;
  while (got < need) {
    ssize_t r = read(s->fd, s->pix + got, need - got);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) return fail(err, errlen, -errno, "%s: %s", s->path, strerror(errno));
    if (r == 0) break;
    got += (size_t)r;
  }
  (void)err;
  (void)errlen;
  if (got < need) {
    s->trailing = got; /* the end, inside a frame: the frames before are kept */
    return 0;
  }
  return 1;
}

int filesrc_next(filesrc_t *s, source_frame_t *f, char *err, int errlen) {
  if (s->kind == FILESRC_IMAGES) {
    if (s->index >= s->n_names) return 0;
    pace(s);
    int rc = next_image(s, err, errlen);
    if (rc < 0) return rc;
  } else {
    pace(s);
    int rc = next_raw(s, err, errlen);
    if (rc <= 0) return rc;
  }
  memset(f, 0, sizeof(*f));
  f->img.width = s->width;
  f->img.height = s->height;
  f->img.stride = s->width;
  f->img.buf = s->pix;
  f->index = s->index;
  f->sequence = s->index;
  f->t_mono_us = source_now_mono_us();
  f->t_realtime_us = source_now_realtime_us();
  f->monotonic = 0; /* our clock, not a driver's */
  f->dropped = 0;
  s->index++;
  return 1;
}

void filesrc_close(filesrc_t *s) {
  for (int i = 0; i < s->n_names; i++) free(s->names[i]);
  free(s->names);
  free(s->file_buf);
  free(s->pix);
  if (s->fd >= 0) close(s->fd);
  s->names = NULL;
  s->n_names = 0;
  s->file_buf = NULL;
  s->pix = NULL;
  s->fd = -1;
}

int filesrc_set_fps(filesrc_t *s, double fps) {
  if (!(fps >= 0)) return -EINVAL;
  s->fps = fps;
  s->pace_index0 = s->index; /* the new pace counts from the next frame */
  return 0;
}
