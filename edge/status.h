/* status: the edge's vsn.edge_status_t, sent about once a second and after
 * every config: the source, its counters and rate, the detector's settings
 * and the camera settings in force, the mask and saving state, the last
 * config's outcome, and the last message worth telling the host. */
#ifndef VSN_EDGE_STATUS_H
#define VSN_EDGE_STATUS_H

#include <stdint.h>

#include "edge/blobs.h"
#include "edge/config.h"
#include "edge/publish.h"

/* What the frame loop counts, and what it reports about the source. */
typedef struct status_stats {
  int64_t frames, dropped, errors, reconnects; /* errors: the source's */
  int64_t output_errors;                       /* failed publishes and frame/mask writes */
  int64_t saves_failed;                        /* --save-frames files not written */
  int64_t last_status_us, frames_at_last;      /* at the last status message (monotonic) */
  char source[1100], pixfmt[8], message[400];
  int state;         /* VSN_EDGE_STATUS_T_STATE_* */
  int width, height; /* the source's frame size, pixels */
} status_stats_t;

/* The settings in force that the host's configs change. */
typedef struct status_live {
  int32_t exposure_us; /* 0 = driver default */
  float gain;          /* 0 = driver default */
  float frame_rate;    /* 0 = driver default / as fast as possible */
  int mask_state;      /* VSN_EDGE_STATUS_T_MASK_* */
  int saving;          /* 1 while --save-frames writes frames */
} status_live_t;

/* Fills one status message and publishes it (publish_status(): nothing
 * allocated); the rate is the frames since the last message over the time
 * since it. now: source_now_mono_us(). Updates s's last_status_us and
 * frames_at_last. */
void status_send(publish_t *pub, int camera_id, const blobs_config_t *det, const status_live_t *lv,
                 const config_t *cf, status_stats_t *s, int64_t now);

#endif
