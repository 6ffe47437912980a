/* publish: the edge's outputs. One vsn.blob_list_t per frame on
 * VSN_BLOBS_<id> and a vsn.edge_status_t on VSN_STATUS_<id>, each encoded
 * into a buffer inside publish_t and sent with lcm_publish() (the generated
 * *_publish() allocates on every call); and the optional CSV file
 * (frame,camera,u,v,area,intensity), written through atomic_file.h and
 * renamed on close so a reader never sees half a file. */
#ifndef VSN_EDGE_PUBLISH_H
#define VSN_EDGE_PUBLISH_H

#include <stdint.h>
#include <stdio.h>

#include <lcm/lcm.h>

#include "edge/atomic_file.h"
#include "edge/blobs.h"
#include "edge/source.h"
#include "vsn_blob_list_t.h"
#include "vsn_edge_status_t.h"

enum {
  PUBLISH_BLOB_BUF = 8 + 50 + 32 * BLOBS_MAX_BLOBS + 64, /* fingerprint + fixed + blobs */
  PUBLISH_STATUS_BUF = 8192,
};

typedef struct publish {
  lcm_t *lcm; /* NULL when LCM is off; owned */
  int camera_id;
  char blobs_channel[32];  /* VSN_BLOBS_<id> */
  char status_channel[32]; /* VSN_STATUS_<id> */
  uint8_t blob_buf[PUBLISH_BLOB_BUF];
  uint8_t status_buf[PUBLISH_STATUS_BUF];
  int64_t sent;           /* blob lists published */
  int64_t publish_errors; /* failed publishes (blob lists and statuses) */
  /* A file:///PATH?mode=w URL is written here, not by LCM's file provider
   * (which follows symlinks, writes in place and ignores write errors). */
  int log_on;
  atomic_file_t log_file;
  int64_t log_events;
  FILE *csv;              /* NULL when off; the stream of csv_file */
  atomic_file_t csv_file; /* the CSV's temporary */
} publish_t;

/* Per-frame values of the message besides the blobs. */
typedef struct publish_meta {
  int64_t sequence, t_mono_us, t_realtime_us;
  int32_t exposure_us;
  float gain;
  int threshold;
  int32_t flags; /* VSN_BLOB_LIST_T_FLAG_* */
  int32_t frames_dropped;
} publish_meta_t;

/* url NULL = LCM's default provider; use_lcm 0 = no LCM at all. A
 * "file:///PATH?mode=w" URL is written by publish itself (lcm-logger format,
 * through atomic_file.h; renamed at publish_close). Returns 0 or -errno with
 * a reason in err. */
int publish_init(publish_t *p, int use_lcm, const char *url, int camera_id, char *err, int errlen);
int publish_open_csv(publish_t *p, const char *path, char *err, int errlen);

/* Encodes and sends one frame's blobs (and writes its CSV rows). Returns 0
 * or a negative code. No allocation. */
int publish_blobs(publish_t *p, const blobs_frame_t *img, const publish_meta_t *m,
                  const blobs_result_t *r, int64_t frame_index);
int publish_status(publish_t *p, const vsn_edge_status_t *s);

/* Flushes and renames the CSV (0, or -errno when writing failed: the
 * temporary file is then removed), destroys the LCM instance. */
int publish_close(publish_t *p);
/* Drops the CSV of a failed run (nothing renamed). */
void publish_discard_csv(publish_t *p);

/* Fills a vsn_blob_list_t (blobs pointing at out[]) from a result. */
void publish_fill_list(vsn_blob_list_t *msg, vsn_blob_t *out, int camera_id,
                       const blobs_frame_t *img, const publish_meta_t *m, const blobs_result_t *r);

#endif
