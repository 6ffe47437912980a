/* v4l2src: see v4l2src.h. Follows the V4L2 spec's capture example (mmap
 * streaming, xioctl, poll). */
#include "edge/v4l2src.h"

#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

#include <linux/videodev2.h>

/* ioctl that retries when a signal interrupts it. */
static int xioctl(int fd, unsigned long req, void *arg) {
  int r;
  do {
    r = ioctl(fd, req, arg);
  } while (r == -1 && errno == EINTR);
  return r;
}

static void set_msg(v4l2src_t *v, const char *what, int e) {
  snprintf(v->message, sizeof(v->message), "%s: %s: %s", v->device, what, strerror(e));
}

const char *v4l2src_fourcc_name(uint32_t f, char out[8]) {
  if (f == V4L2_PIX_FMT_GREY) return strcpy(out, "GREY");
  if (f == V4L2_PIX_FMT_Y10) return strcpy(out, "Y10");
  if (f == V4L2_PIX_FMT_Y12) return strcpy(out, "Y12");
  if (f == V4L2_PIX_FMT_Y16) return strcpy(out, "Y16");
  if (f == V4L2_PIX_FMT_YUYV) return strcpy(out, "YUYV");
  if (f == V4L2_PIX_FMT_NV12) return strcpy(out, "NV12");
  if (f == V4L2_PIX_FMT_YUV420) return strcpy(out, "YU12");
  for (int i = 0; i < 4; i++) {
    char c = (char)((f >> (8 * i)) & 0xff);
    out[i] = (c >= 32 && c < 127) ? c : '?';
  }
  out[4] = 0;
  return out;
}

uint32_t v4l2src_fourcc_parse(const char *n) {
  if (!strcmp(n, "GREY") || !strcmp(n, "Y8") || !strcmp(n, "Y800")) return V4L2_PIX_FMT_GREY;
  if (!strcmp(n, "Y10")) return V4L2_PIX_FMT_Y10;
  if (!strcmp(n, "Y12")) return V4L2_PIX_FMT_Y12;
  if (!strcmp(n, "Y16")) return V4L2_PIX_FMT_Y16;
  if (!strcmp(n, "YUYV")) return V4L2_PIX_FMT_YUYV;
  if (!strcmp(n, "NV12")) return V4L2_PIX_FMT_NV12;
  if (!strcmp(n, "YU12") || !strcmp(n, "YUV420")) return V4L2_PIX_FMT_YUV420;
  return 0;
}

/* Preference when the caller asks for no particular format: native 8-bit
 * first (no conversion, zero copy), then the deeper grey formats, then the
 * luma plane of NV12 / YUV420 (zero copy too: the Y plane comes first; what
 * libcamera's V4L2 compatibility layer offers for colour sensors), then the
 * luma of YUYV (a copy). */
static const uint32_t preferred[] = {V4L2_PIX_FMT_GREY, V4L2_PIX_FMT_Y16,  V4L2_PIX_FMT_Y12,
                                     V4L2_PIX_FMT_Y10,  V4L2_PIX_FMT_NV12, V4L2_PIX_FMT_YUV420,
                                     V4L2_PIX_FMT_YUYV};
enum { N_PREFERRED = sizeof(preferred) / sizeof(preferred[0]) };

/* Bytes per pixel of the (first) plane; 1 = the plane is an 8-bit grey
 * image the detector reads in place. */
static int bytes_per_pixel(uint32_t f) {
  return f == V4L2_PIX_FMT_GREY || f == V4L2_PIX_FMT_NV12 || f == V4L2_PIX_FMT_YUV420 ? 1 : 2;
}

/* Unmaps, closes; keeps the counters and the configuration. */
static void close_device(v4l2src_t *v) {
  if (v->fd >= 0) {
    enum v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    xioctl(v->fd, VIDIOC_STREAMOFF, &type); /* may fail on a vanished device */
  }
  for (int i = 0; i < v->n_buf; i++)
    if (v->buf[i].start) munmap(v->buf[i].start, v->buf[i].length);
  memset(v->buf, 0, sizeof(v->buf));
  v->n_buf = 0;
  v->held = -1;
  if (v->fd >= 0) close(v->fd);
  v->fd = -1;
}

/* Picks the format: the requested one if offered, else the first preferred
 * one the driver enumerates. Returns the fourcc or 0. */
static uint32_t choose_format(v4l2src_t *v) {
  int offered[N_PREFERRED] = {0};
  for (unsigned i = 0; i < 64; i++) {
    struct v4l2_fmtdesc d;
    memset(&d, 0, sizeof(d));
    d.index = i;
    d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (xioctl(v->fd, VIDIOC_ENUM_FMT, &d) != 0) break;
    for (int k = 0; k < N_PREFERRED; k++)
      if (d.pixelformat == preferred[k]) offered[k] = 1;
  }
  for (int k = 0; k < N_PREFERRED; k++) {
    if (v->cfg.fourcc ? preferred[k] == v->cfg.fourcc && offered[k] : offered[k])
      return preferred[k];
  }
  return 0;
}

static void set_control(v4l2src_t *v, uint32_t id, int32_t value, const char *name) {
  struct v4l2_control c = {.id = id, .value = value};
  if (xioctl(v->fd, VIDIOC_S_CTRL, &c) != 0) set_msg(v, name, errno);
}

/* open .. STREAMON. Returns 0 or -errno (message set, device closed). */
static int open_device(v4l2src_t *v, char *err, int errlen) {
  int e;
  const char *what;
  v->fd = open(v->device, O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (v->fd < 0) {
    e = errno;
    what = "cannot open";
    goto fail;
  }
  struct v4l2_capability cap;
  memset(&cap, 0, sizeof(cap));
  if (xioctl(v->fd, VIDIOC_QUERYCAP, &cap) != 0) {
    e = errno == ENOTTY ? ENODEV : errno;
    what = "not a V4L2 device";
    goto fail;
  }
  uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
  if (!(caps & V4L2_CAP_VIDEO_CAPTURE) || !(caps & V4L2_CAP_STREAMING)) {
    e = ENODEV;
    what = "not a streaming video capture device";
    goto fail;
  }

  /* Format: size first from the driver when not asked for. */
  uint32_t fourcc = choose_format(v);
  if (!fourcc) {
    e = EINVAL;
    what = v->cfg.fourcc ? "pixel format not offered by the device"
                         : "no supported pixel format (GREY, Y10, Y12, Y16, NV12, YU12, YUYV)";
    goto fail;
  }
  struct v4l2_format fmt;
  memset(&fmt, 0, sizeof(fmt));
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (xioctl(v->fd, VIDIOC_G_FMT, &fmt) != 0) {
    e = errno;
    what = "VIDIOC_G_FMT";
    goto fail;
  }
  if (v->cfg.width > 0) fmt.fmt.pix.width = (uint32_t)v->cfg.width;
  if (v->cfg.height > 0) fmt.fmt.pix.height = (uint32_t)v->cfg.height;
  fmt.fmt.pix.pixelformat = fourcc;
  fmt.fmt.pix.field = V4L2_FIELD_NONE;
  if (xioctl(v->fd, VIDIOC_S_FMT, &fmt) != 0) {
    e = errno;
    what = "VIDIOC_S_FMT";
    goto fail;
  }
  if (fmt.fmt.pix.pixelformat != fourcc) {
    e = EINVAL;
    what = "driver changed the pixel format";
    goto fail;
  }
  if ((v->cfg.width > 0 && fmt.fmt.pix.width != (uint32_t)v->cfg.width) ||
      (v->cfg.height > 0 && fmt.fmt.pix.height != (uint32_t)v->cfg.height)) {
    e = EINVAL;
    what = "frame size not supported by the device";
    goto fail;
  }
  int w = (int)fmt.fmt.pix.width, h = (int)fmt.fmt.pix.height;
  int bpl = (int)fmt.fmt.pix.bytesperline;
  if (bpl < w * bytes_per_pixel(fourcc)) bpl = w * bytes_per_pixel(fourcc);
  if (w < 1 || h < 1 || w > 32767 || h > 32767) {
    e = EINVAL;
    what = "driver reports a bad frame size";
    goto fail;
  }

  /* Frame rate and controls: failures are reported, not fatal. */
  if (v->cfg.fps > 0) {
    struct v4l2_streamparm p;
    memset(&p, 0, sizeof(p));
    p.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    p.parm.capture.timeperframe.numerator = 1000;
    p.parm.capture.timeperframe.denominator = (uint32_t)(v->cfg.fps * 1000.0 + 0.5);
    if (xioctl(v->fd, VIDIOC_S_PARM, &p) != 0) set_msg(v, "cannot set the frame rate", errno);
  }
  if (v->cfg.exposure_us > 0) {
    set_control(v, V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_MANUAL, "cannot set manual exposure");
    /* V4L2_CID_EXPOSURE_ABSOLUTE is in units of 100 us. */
    int32_t units = (v->cfg.exposure_us + 50) / 100;
    set_control(v, V4L2_CID_EXPOSURE_ABSOLUTE, units < 1 ? 1 : units, "cannot set the exposure");
  }
  if (v->cfg.gain > 0)
    set_control(v, V4L2_CID_GAIN, (int32_t)(v->cfg.gain + 0.5f), "cannot set the gain");

  /* Buffers. */
  struct v4l2_requestbuffers rb;
  memset(&rb, 0, sizeof(rb));
  rb.count = (uint32_t)v->cfg.n_buffers;
  rb.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  rb.memory = V4L2_MEMORY_MMAP;
  if (xioctl(v->fd, VIDIOC_REQBUFS, &rb) != 0) {
    e = errno;
    what = "VIDIOC_REQBUFS (mmap streaming)";
    goto fail;
  }
  if (rb.count < V4L2SRC_MIN_BUFFERS || rb.count > V4L2SRC_MAX_BUFFERS) {
    e = ENOMEM;
    what = "driver granted too few (< 3) or too many buffers";
    goto fail;
  }
  for (uint32_t i = 0; i < rb.count; i++) {
    struct v4l2_buffer b;
    memset(&b, 0, sizeof(b));
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (xioctl(v->fd, VIDIOC_QUERYBUF, &b) != 0) {
      e = errno;
      what = "VIDIOC_QUERYBUF";
      goto fail;
    }
    if (b.length < (size_t)bpl * (size_t)(h - 1) + (size_t)w * (size_t)bytes_per_pixel(fourcc)) {
      e = EINVAL;
      what = "driver buffer smaller than a frame";
      goto fail;
    }
    void *p = mmap(NULL, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, v->fd, b.m.offset);
    if (p == MAP_FAILED) {
      e = errno;
      what = "mmap";
      goto fail;
    }
    v->buf[i].start = p;
    v->buf[i].length = b.length;
    v->n_buf = (int)i + 1;
  }
  for (int i = 0; i < v->n_buf; i++) {
    struct v4l2_buffer b;
    memset(&b, 0, sizeof(b));
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = (uint32_t)i;
    if (xioctl(v->fd, VIDIOC_QBUF, &b) != 0) {
      e = errno;
      what = "VIDIOC_QBUF";
      goto fail;
    }
  }
  /* The 8-bit frame for converted formats; sized here, not per frame. */
  size_t need = (size_t)w * (size_t)h;
  if (bytes_per_pixel(fourcc) != 1 && need > v->pix_cap) {
    uint8_t *np = realloc(v->pix, need);
    if (!np) {
      e = ENOMEM;
      what = "out of memory";
      goto fail;
    }
    v->pix = np;
    v->pix_cap = need;
  }
  enum v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (xioctl(v->fd, VIDIOC_STREAMON, &type) != 0) {
    e = errno;
    what = "VIDIOC_STREAMON";
    goto fail;
  }
  v->fourcc = fourcc;
  v->width = w;
  v->height = h;
  v->bytesperline = bpl;
  v->last_seq = -1;
  v->state = V4L2SRC_STREAMING;
  return 0;

fail:
  set_msg(v, what, e);
  if (err && errlen > 0) snprintf(err, (size_t)errlen, "%s", v->message);
  close_device(v);
  return -e;
}

int v4l2src_open(v4l2src_t *v, const v4l2src_config_t *cfg, char *err, int errlen) {
  memset(v, 0, sizeof(*v));
  v->fd = -1;
  v->held = -1;
  v->cfg = *cfg;
  if (v->cfg.n_buffers == 0) v->cfg.n_buffers = 4;
  if (v->cfg.n_buffers < V4L2SRC_MIN_BUFFERS) v->cfg.n_buffers = V4L2SRC_MIN_BUFFERS;
  if (v->cfg.n_buffers > V4L2SRC_MAX_BUFFERS) v->cfg.n_buffers = V4L2SRC_MAX_BUFFERS;
  if (v->cfg.backoff_min_ms <= 0) v->cfg.backoff_min_ms = 100;
  if (v->cfg.backoff_max_ms < v->cfg.backoff_min_ms)
    v->cfg.backoff_max_ms = v->cfg.backoff_min_ms > 5000 ? v->cfg.backoff_min_ms : 5000;
  snprintf(v->device, sizeof(v->device), "%s", cfg->device ? cfg->device : "/dev/video0");
  v->cfg.device = v->device;
  int rc = open_device(v, err, errlen);
  if (rc != 0) {
    free(v->pix);
    v->pix = NULL;
    return rc;
  }
  /* A re-open must give the same frames: pin size and format. */
  v->cfg.width = v->width;
  v->cfg.height = v->height;
  v->cfg.fourcc = v->fourcc;
  /* v->message keeps a refused control or frame rate ("" when none). */
  return 0;
}

void v4l2src_close(v4l2src_t *v) {
  close_device(v);
  free(v->pix);
  v->pix = NULL;
  v->pix_cap = 0;
}

/* ---- controls while streaming (the host's configs) ---------------------------------- */

static int ctrl_fail(char *err, int errlen, int e, const char *what) {
  if (err && errlen > 0) snprintf(err, (size_t)errlen, "%s: %s", what, strerror(e));
  return -e;
}

/* 1 when the driver has control id (and it is not disabled). */
static int has_control(const v4l2src_t *v, uint32_t id) {
  struct v4l2_queryctrl q;
  memset(&q, 0, sizeof(q));
  q.id = id;
  return xioctl(v->fd, VIDIOC_QUERYCTRL, &q) == 0 && !(q.flags & V4L2_CTRL_FLAG_DISABLED);
}

static int set_control_now(v4l2src_t *v, uint32_t id, int32_t value, const char *name, char *err,
                           int errlen) {
  if (v->fd < 0) return ctrl_fail(err, errlen, ENODEV, "the device is being reconnected");
  if (!has_control(v, id)) {
    if (err && errlen > 0) snprintf(err, (size_t)errlen, "the driver has no %s control", name);
    return -ENOTTY;
  }
  struct v4l2_control c = {.id = id, .value = value};
  if (xioctl(v->fd, VIDIOC_S_CTRL, &c) != 0) return ctrl_fail(err, errlen, errno, name);
  return 0;
}

int v4l2src_set_exposure(v4l2src_t *v, int32_t exposure_us, char *err, int errlen) {
  if (exposure_us < 1) return ctrl_fail(err, errlen, EINVAL, "exposure");
  if (v->fd >= 0 && has_control(v, V4L2_CID_EXPOSURE_AUTO)) {
    int rc = set_control_now(v, V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_MANUAL, "manual exposure",
                             err, errlen);
    if (rc != 0) return rc;
  }
  /* V4L2_CID_EXPOSURE_ABSOLUTE is in units of 100 us. */
  int32_t units = (exposure_us + 50) / 100;
  int rc = set_control_now(v, V4L2_CID_EXPOSURE_ABSOLUTE, units < 1 ? 1 : units, "exposure", err,
                           errlen);
  if (rc == 0) v->cfg.exposure_us = exposure_us; /* a re-open sets it again */
  return rc;
}

int v4l2src_set_gain(v4l2src_t *v, float gain, char *err, int errlen) {
  if (!(gain > 0)) return ctrl_fail(err, errlen, EINVAL, "gain");
  int rc = set_control_now(v, V4L2_CID_GAIN, (int32_t)(gain + 0.5f), "gain", err, errlen);
  if (rc == 0) v->cfg.gain = gain;
  return rc;
}

int v4l2src_set_frame_rate(v4l2src_t *v, double fps, char *err, int errlen) {
  if (!(fps > 0)) return ctrl_fail(err, errlen, EINVAL, "frame rate");
  if (v->fd < 0) return ctrl_fail(err, errlen, ENODEV, "the device is being reconnected");
  struct v4l2_streamparm p;
  memset(&p, 0, sizeof(p));
  p.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (xioctl(v->fd, VIDIOC_G_PARM, &p) != 0 ||
      !(p.parm.capture.capability & V4L2_CAP_TIMEPERFRAME)) {
    if (err && errlen > 0) snprintf(err, (size_t)errlen, "the driver has no frame rate setting");
    return -ENOTTY;
  }
  p.parm.capture.timeperframe.numerator = 1000;
  p.parm.capture.timeperframe.denominator = (uint32_t)(fps * 1000.0 + 0.5);
  /* Many drivers refuse while streaming (EBUSY): reported, stream unchanged. */
  if (xioctl(v->fd, VIDIOC_S_PARM, &p) != 0) return ctrl_fail(err, errlen, errno, "frame rate");
  v->cfg.fps = fps;
  return 0;
}

static void sleep_us(int64_t us) {
  if (us <= 0) return;
  struct timespec ts = {(time_t)(us / 1000000), (long)(us % 1000000) * 1000};
  nanosleep(&ts, NULL);
}

/* A streaming error: close and schedule the first retry. */
static void lose_device(v4l2src_t *v, const char *what, int e) {
  v->errors++;
  close_device(v);
  v->state = V4L2SRC_RECONNECTING;
  v->backoff_ms = v->cfg.backoff_min_ms;
  v->next_retry_us = source_now_mono_us() + (int64_t)v->backoff_ms * 1000;
  set_msg(v, what, e);
  size_t l = strlen(v->message);
  snprintf(v->message + l, sizeof(v->message) - l, "; reconnecting");
}

static int try_reconnect(v4l2src_t *v, int timeout_ms) {
  int64_t now = source_now_mono_us();
  if (now < v->next_retry_us) {
    int64_t wait = v->next_retry_us - now;
    if (wait > (int64_t)timeout_ms * 1000) wait = (int64_t)timeout_ms * 1000;
    sleep_us(wait);
    if (source_now_mono_us() < v->next_retry_us) return 0;
  }
  if (open_device(v, NULL, 0) == 0) {
    v->reconnects++;
    snprintf(v->message, sizeof(v->message), "%s: reconnected", v->device);
    return 1;
  }
  /* Still gone: the next try waits twice as long, up to the cap. */
  v->backoff_ms =
      v->backoff_ms * 2 > v->cfg.backoff_max_ms ? v->cfg.backoff_max_ms : v->backoff_ms * 2;
  v->next_retry_us = source_now_mono_us() + (int64_t)v->backoff_ms * 1000;
  size_t l = strlen(v->message);
  snprintf(v->message + l, sizeof(v->message) - l, "; retry in %d ms", v->backoff_ms);
  return 0;
}

static int requeue(v4l2src_t *v, int index) {
  struct v4l2_buffer b;
  memset(&b, 0, sizeof(b));
  b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  b.memory = V4L2_MEMORY_MMAP;
  b.index = (uint32_t)index;
  if (xioctl(v->fd, VIDIOC_QBUF, &b) != 0) {
    lose_device(v, "VIDIOC_QBUF", errno);
    return -1;
  }
  return 0;
}

/* Y10/Y12/Y16 (little-endian 16-bit) and YUYV into the 8-bit frame. */
static void convert(v4l2src_t *v, const uint8_t *src) {
  const int w = v->width, shift = v->fourcc == V4L2_PIX_FMT_Y10   ? 2
                                  : v->fourcc == V4L2_PIX_FMT_Y12 ? 4
                                                                  : 8;
  for (int y = 0; y < v->height; y++) {
    const uint8_t *s = src + (size_t)y * (size_t)v->bytesperline;
    uint8_t *d = v->pix + (size_t)y * (size_t)w;
    if (v->fourcc == V4L2_PIX_FMT_YUYV) {
      for (int x = 0; x < w; x++) d[x] = s[2 * x];
    } else {
      for (int x = 0; x < w; x++) {
        unsigned px = (unsigned)s[2 * x] | ((unsigned)s[2 * x + 1] << 8);
        px >>= shift;
        d[x] = (uint8_t)(px > 255 ? 255 : px);
      }
    }
  }
}

int v4l2src_next(v4l2src_t *v, source_frame_t *f, int timeout_ms) {
  /* The frame lent out last time goes back to the driver first. */
  if (v->held >= 0) {
    int idx = v->held;
    v->held = -1;
    if (requeue(v, idx) != 0) return 0;
  }
  if (v->state == V4L2SRC_RECONNECTING && !try_reconnect(v, timeout_ms)) return 0;

  struct pollfd p = {.fd = v->fd, .events = POLLIN};
  int r = poll(&p, 1, timeout_ms);
  if (r == 0) return 0; /* timeout: no frame */
  if (r < 0) {
    if (errno != EINTR) lose_device(v, "poll", errno);
    return 0;
  }
  struct v4l2_buffer b;
  memset(&b, 0, sizeof(b));
  b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  b.memory = V4L2_MEMORY_MMAP;
  if (xioctl(v->fd, VIDIOC_DQBUF, &b) != 0) {
    if (errno == EAGAIN) return 0; /* no frame after all */
    lose_device(v, "VIDIOC_DQBUF", errno);
    return 0;
  }
  if (b.index >= (uint32_t)v->n_buf) {
    lose_device(v, "driver returned a bad buffer index", EINVAL);
    return 0;
  }
  if (b.flags & V4L2_BUF_FLAG_ERROR) {
    /* Corrupt frame: count it and give the buffer back at once. */
    v->errors++;
    requeue(v, (int)b.index);
    return 0;
  }

  memset(f, 0, sizeof(*f));
  int64_t now_mono = source_now_mono_us(), now_real = source_now_realtime_us();
  if ((b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC &&
      (b.timestamp.tv_sec != 0 || b.timestamp.tv_usec != 0)) {
    f->t_mono_us = (int64_t)b.timestamp.tv_sec * 1000000 + b.timestamp.tv_usec;
    f->monotonic = 1;
  } else {
    f->t_mono_us = now_mono;
    f->monotonic = 0;
  }
  /* The realtime clock at capture: now, less the age of the frame. */
  f->t_realtime_us = now_real - (now_mono - f->t_mono_us);
  /* Sequence numbers: a gap is frames the driver dropped. */
  int64_t seq = b.sequence;
  if (v->last_seq >= 0 && seq > v->last_seq + 1) {
    f->dropped = (int32_t)(seq - v->last_seq - 1);
    v->dropped += f->dropped;
  }
  v->last_seq = seq;
  f->sequence = seq;
  f->index = v->index++;
  f->img.width = v->width;
  f->img.height = v->height;
  const uint8_t *src = v->buf[b.index].start;
  if (bytes_per_pixel(v->fourcc) == 1) {
    f->img.stride = v->bytesperline;
    f->img.buf = src;
    v->held = (int)b.index; /* requeued at the next call */
  } else {
    convert(v, src);
    f->img.stride = v->width;
    f->img.buf = v->pix;
    /* Converted: the driver's buffer goes back at once. Should that fail,
     * the device is being reconnected but this frame is still good. */
    requeue(v, (int)b.index);
  }
  return 1;
}
