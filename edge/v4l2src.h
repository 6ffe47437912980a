/* v4l2src: V4L2 capture for vsn-edge.
 *
 * Opens the device, negotiates a grey format (GREY/Y8, Y16, Y12, Y10, or the
 * Y of NV12, YUV420 or YUYV), sets frame rate, exposure and gain when asked, maps at least 3
 * buffers and streams. v4l2src_next() polls with a timeout and hands out one
 * frame as an 8-bit view: GREY frames are lent straight from the driver's
 * buffer (requeued at the next call), and so is the Y plane of NV12 and
 * YUV420; other formats are converted into an owned buffer and requeued at
 * once.
 *
 * Errors while streaming never end the stream: ENODEV or EIO (camera
 * unplugged, driver reset) close the device and v4l2src_next() retries the
 * open with exponential back-off (sleeping, not spinning) until it comes
 * back; state, errors and reconnects tell the status messages. Sequence
 * gaps are reported as dropped frames; timestamps are the driver's only
 * when it says they are monotonic. */
#ifndef VSN_EDGE_V4L2SRC_H
#define VSN_EDGE_V4L2SRC_H

#include <stddef.h>
#include <stdint.h>

#include "edge/source.h"

enum {
  V4L2SRC_STREAMING = 0,    /* == vsn.edge_status_t.STATE_STREAMING */
  V4L2SRC_RECONNECTING = 1, /* == STATE_RECONNECTING */
  V4L2SRC_MAX_BUFFERS = 8,
  V4L2SRC_MIN_BUFFERS = 3,
};

typedef struct v4l2src_config {
  const char *device; /* "/dev/video0" */
  int width, height;  /* pixels; 0 = the driver's current size */
  uint32_t fourcc;    /* V4L2_PIX_FMT_*; 0 = the first of GREY, Y16, Y12, Y10, YUYV offered */
  double fps;         /* frames/s; 0 = driver default */
  int exposure_us;    /* microseconds; 0 = driver default (auto) */
  float gain;         /* driver units of V4L2_CID_GAIN; 0 = driver default */
  int n_buffers;      /* mmap buffers to ask for, 3..8 (0 = 4) */
  int backoff_min_ms; /* first retry delay after an error (0 = 100) */
  int backoff_max_ms; /* longest retry delay (0 = 5000) */
} v4l2src_config_t;

typedef struct v4l2src_buffer {
  void *start; /* mmap'ed, owned */
  size_t length;
} v4l2src_buffer_t;

typedef struct v4l2src {
  v4l2src_config_t cfg;
  char device[128];
  int fd;    /* -1 while closed */
  int state; /* V4L2SRC_* */
  v4l2src_buffer_t buf[V4L2SRC_MAX_BUFFERS];
  int n_buf;
  int held;          /* index of the buffer lent to the caller, -1 = none */
  uint32_t fourcc;   /* negotiated format */
  int width, height; /* negotiated size, pixels */
  int bytesperline;  /* of the driver's buffers */
  uint8_t *pix;      /* 8-bit frame for converted formats [pix_cap], owned */
  size_t pix_cap;
  int64_t last_seq;      /* driver sequence of the previous frame, -1 = none yet */
  int64_t index;         /* frames delivered */
  int64_t errors;        /* EIO/ENODEV/bad frames since open */
  int64_t reconnects;    /* successful re-opens */
  int64_t dropped;       /* frames lost to sequence gaps */
  int backoff_ms;        /* current retry delay */
  int64_t next_retry_us; /* CLOCK_MONOTONIC time of the next open attempt */
  char message[320];     /* last error or event ("" = none) */
} v4l2src_t;

/* Opens and starts streaming. Returns 0, or -errno with a one-line reason
 * in err (missing device, not a capture device, unsupported format, ...). */
int v4l2src_open(v4l2src_t *v, const v4l2src_config_t *cfg, char *err, int errlen);

/* Waits up to timeout_ms for a frame. 1: a frame in *f (valid until the next
 * call); 0: none (timeout, EAGAIN, EINTR, a corrupt buffer, or the device is
 * being reconnected: see v->state and v->message). Never fails. */
int v4l2src_next(v4l2src_t *v, source_frame_t *f, int timeout_ms);

void v4l2src_close(v4l2src_t *v);

/* While streaming (the host's configs): set exposure (microseconds, manual
 * mode), gain (driver units of V4L2_CID_GAIN) or frame rate. 0, or a negative
 * code with a one-line reason in err: the driver has no such control
 * (-ENOTTY), refuses the value or is busy, or the device is being
 * reconnected. A value set is kept for re-opens. */
int v4l2src_set_exposure(v4l2src_t *v, int32_t exposure_us, char *err, int errlen);
int v4l2src_set_gain(v4l2src_t *v, float gain, char *err, int errlen);
int v4l2src_set_frame_rate(v4l2src_t *v, double fps, char *err, int errlen);

/* "GREY", "Y16", ... of a fourcc into out[8]; returns out. */
const char *v4l2src_fourcc_name(uint32_t fourcc, char out[8]);
/* Parses "GREY", "Y8", "Y10", "Y12", "Y16", "NV12", "YU12", "YUYV"; 0 when
 * unknown. */
uint32_t v4l2src_fourcc_parse(const char *name);

#endif
