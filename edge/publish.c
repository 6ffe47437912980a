/* publish: see publish.h. */
#include "edge/publish.h"
#include "proto/vsn_channels.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

/* The detector's cap and the message's must be the same number. */
_Static_assert(BLOBS_MAX_BLOBS == VSN_BLOB_LIST_T_MAX_BLOBS, "blob caps differ");
/* The encode buffer holds the largest message. */
_Static_assert(PUBLISH_BLOB_BUF >= 8 + 50 + 32 * VSN_BLOB_LIST_T_MAX_BLOBS, "buffer too small");

static int fail(char *err, int errlen, int code, const char *fmt, const char *a) {
  if (err && errlen > 0) snprintf(err, (size_t)errlen, fmt, a);
  return code;
}

static void put_be32(uint8_t *b, uint32_t v) {
  b[0] = (uint8_t)(v >> 24);
  b[1] = (uint8_t)(v >> 16);
  b[2] = (uint8_t)(v >> 8);
  b[3] = (uint8_t)v;
}

/* One event in the lcm-logger format: magic, event number, timestamp (µs,
 * the realtime clock as LCM's provider stamps it), channel and data lengths,
 * all big-endian, then the channel and the data. */
static int write_event(publish_t *p, const char *channel, const uint8_t *data, int len) {
  struct timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  int64_t t = (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
  int64_t num = p->log_events++;
  size_t cl = strlen(channel);
  uint8_t h[28];
  put_be32(h, 0xEDA1DA01u);
  put_be32(h + 4, (uint32_t)((uint64_t)num >> 32));
  put_be32(h + 8, (uint32_t)num);
  put_be32(h + 12, (uint32_t)((uint64_t)t >> 32));
  put_be32(h + 16, (uint32_t)t);
  put_be32(h + 20, (uint32_t)cl);
  put_be32(h + 24, (uint32_t)len);
  FILE *f = p->log_file.f;
  if (fwrite(h, 1, sizeof(h), f) != sizeof(h) || fwrite(channel, 1, cl, f) != cl ||
      fwrite(data, 1, (size_t)len, f) != (size_t)len)
    return -EIO;
  return 0;
}

/* The log path of a "file:///PATH?...mode=w..." URL into path; 1 when it is
 * one, 0 otherwise. */
static int file_log_path(const char *url, char *path, size_t n) {
  if (!url || strncmp(url, "file://", 7) != 0) return 0;
  const char *q = strchr(url + 7, '?');
  if (!q || !strstr(q, "mode=w")) return 0;
  size_t len = (size_t)(q - (url + 7));
  if (len == 0 || len >= n) return 0;
  memcpy(path, url + 7, len);
  path[len] = 0;
  return 1;
}

int publish_init(publish_t *p, int use_lcm, const char *url, int camera_id, char *err, int errlen) {
  memset(p, 0, sizeof(*p));
  p->camera_id = camera_id;
  snprintf(p->blobs_channel, sizeof(p->blobs_channel), VSN_CHANNEL_BLOBS_PREFIX "%d", camera_id);
  snprintf(p->status_channel, sizeof(p->status_channel), VSN_CHANNEL_STATUS_PREFIX "%d", camera_id);
  char path[1024];
  if (use_lcm && file_log_path(url, path, sizeof(path))) {
    int rc = atomic_file_open(&p->log_file, path, err, errlen);
    if (rc != 0) return rc;
    if (!atomic_file_stream(&p->log_file)) {
      atomic_file_discard(&p->log_file);
      return fail(err, errlen, -ENOMEM, "%s: cannot create", path);
    }
    p->log_on = 1;
    return 0;
  }
  if (use_lcm) {
    p->lcm = lcm_create(url);
    if (!p->lcm)
      return fail(err, errlen, -EINVAL, "cannot open LCM provider '%s'", url ? url : "(default)");
  }
  return 0;
}

int publish_open_csv(publish_t *p, const char *path, char *err, int errlen) {
  int rc = atomic_file_open(&p->csv_file, path, err, errlen);
  if (rc != 0) return rc;
  p->csv = atomic_file_stream(&p->csv_file);
  if (!p->csv) {
    atomic_file_discard(&p->csv_file);
    return fail(err, errlen, -ENOMEM, "%s: cannot create", path);
  }
  fputs("frame,camera,u,v,area,intensity\n", p->csv);
  return 0;
}

void publish_discard_csv(publish_t *p) {
  if (!p->csv) return;
  atomic_file_discard(&p->csv_file);
  p->csv = NULL;
}

void publish_fill_list(vsn_blob_list_t *msg, vsn_blob_t *out, int camera_id,
                       const blobs_frame_t *img, const publish_meta_t *m, const blobs_result_t *r) {
  memset(msg, 0, sizeof(*msg));
  msg->camera_id = (int16_t)camera_id;
  msg->sequence = m->sequence;
  msg->t_mono_us = m->t_mono_us;
  msg->t_realtime_us = m->t_realtime_us;
  msg->exposure_us = m->exposure_us;
  msg->gain = m->gain;
  msg->width = (int16_t)img->width;
  msg->height = (int16_t)img->height;
  msg->threshold = (int16_t)m->threshold;
  msg->flags = m->flags | (r->overflow ? VSN_BLOB_LIST_T_FLAG_BLOB_OVERFLOW : 0) |
               (m->frames_dropped > 0 ? VSN_BLOB_LIST_T_FLAG_FRAMES_DROPPED : 0);
  msg->frames_dropped = m->frames_dropped;
  msg->num_blobs = (int16_t)r->num_blobs;
  for (int i = 0; i < r->num_blobs; i++) {
    const blobs_blob_t *b = &r->blobs[i];
    out[i].u = b->u;
    out[i].v = b->v;
    out[i].area = b->area;
    out[i].intensity = b->intensity;
    out[i].peak = b->peak;
    out[i].mxx = b->mxx;
    out[i].mxy = b->mxy;
    out[i].myy = b->myy;
  }
  msg->blobs = out;
}

int publish_blobs(publish_t *p, const blobs_frame_t *img, const publish_meta_t *m,
                  const blobs_result_t *r, int64_t frame_index) {
  int rc = 0;
  if (p->lcm || p->log_on) {
    vsn_blob_t blobs[BLOBS_MAX_BLOBS];
    vsn_blob_list_t msg;
    publish_fill_list(&msg, blobs, p->camera_id, img, m, r);
    int n = vsn_blob_list_t_encode(p->blob_buf, 0, (int)sizeof(p->blob_buf), &msg);
    if (n < 0) return -EOVERFLOW;
    int sent = p->log_on ? write_event(p, p->blobs_channel, p->blob_buf, n)
                         : lcm_publish(p->lcm, p->blobs_channel, p->blob_buf, (unsigned)n);
    if (sent != 0) {
      rc = -EIO;
      p->publish_errors++;
    } else {
      p->sent++;
    }
  }
  if (p->csv) {
    for (int i = 0; i < r->num_blobs; i++) {
      const blobs_blob_t *b = &r->blobs[i];
      fprintf(p->csv, "%lld,%d,%.4f,%.4f,%d,%.1f\n", (long long)frame_index, p->camera_id,
              (double)b->u, (double)b->v, (int)b->area, (double)b->intensity);
    }
  }
  return rc;
}

int publish_status(publish_t *p, const vsn_edge_status_t *s) {
  if (!p->lcm && !p->log_on) return 0;
  int n = vsn_edge_status_t_encode(p->status_buf, 0, (int)sizeof(p->status_buf), s);
  if (n < 0) return -EOVERFLOW;
  int sent = p->log_on ? write_event(p, p->status_channel, p->status_buf, n)
                       : lcm_publish(p->lcm, p->status_channel, p->status_buf, (unsigned)n);
  if (sent == 0) return 0;
  p->publish_errors++;
  return -EIO;
}

int publish_close(publish_t *p) {
  int rc = 0;
  if (p->csv) {
    rc = atomic_file_commit(&p->csv_file);
    p->csv = NULL;
  }
  if (p->lcm) lcm_destroy(p->lcm);
  p->lcm = NULL;
  if (p->log_on) {
    /* A log with a failed write is not renamed into place. */
    if (p->publish_errors > 0) {
      atomic_file_discard(&p->log_file);
    } else {
      int lr = atomic_file_commit(&p->log_file);
      if (lr != 0) p->publish_errors++;
    }
    p->log_on = 0;
  }
  return rc;
}
