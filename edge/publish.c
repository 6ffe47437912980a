/* publish: see publish.h. */
#include "edge/publish.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

/* The detector's cap and the message's must be the same number. */
_Static_assert(BLOBS_MAX_BLOBS == VSN_BLOB_LIST_T_MAX_BLOBS, "blob caps differ");
/* The encode buffer holds the largest message. */
_Static_assert(PUBLISH_BLOB_BUF >= 8 + 50 + 32 * VSN_BLOB_LIST_T_MAX_BLOBS, "buffer too small");

static int fail(char *err, int errlen, int code, const char *fmt, const char *a) {
  if (err && errlen > 0) snprintf(err, (size_t)errlen, fmt, a);
  return code;
}

int publish_init(publish_t *p, int use_lcm, const char *url, int camera_id, char *err, int errlen) {
  memset(p, 0, sizeof(*p));
  p->camera_id = camera_id;
  snprintf(p->blobs_channel, sizeof(p->blobs_channel), "VSN_BLOBS_%d", camera_id);
  snprintf(p->status_channel, sizeof(p->status_channel), "VSN_STATUS_%d", camera_id);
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
  if (p->lcm) {
    vsn_blob_t blobs[BLOBS_MAX_BLOBS];
    vsn_blob_list_t msg;
    publish_fill_list(&msg, blobs, p->camera_id, img, m, r);
    int n = vsn_blob_list_t_encode(p->blob_buf, 0, (int)sizeof(p->blob_buf), &msg);
    if (n < 0) return -EOVERFLOW;
    if (lcm_publish(p->lcm, p->blobs_channel, p->blob_buf, (unsigned)n) != 0) {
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
  if (!p->lcm) return 0;
  int n = vsn_edge_status_t_encode(p->status_buf, 0, (int)sizeof(p->status_buf), s);
  if (n < 0) return -EOVERFLOW;
  if (lcm_publish(p->lcm, p->status_channel, p->status_buf, (unsigned)n) == 0) return 0;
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
  return rc;
}
