/* status: the status message (status.h). */
#include "edge/status.h"

#include <string.h>

#include "edge/source.h"
#include "edge/version.h"

void status_send(publish_t *pub, int camera_id, const blobs_config_t *det, const status_live_t *lv,
                 const config_t *cf, status_stats_t *s, int64_t now) {
  vsn_edge_status_t m;
  memset(&m, 0, sizeof(m));
  double dt = (now - s->last_status_us) * 1e-6;
  m.camera_id = (int16_t)camera_id;
  m.t_realtime_us = source_now_realtime_us();
  m.state = (int8_t)s->state;
  m.fps = s->last_status_us > 0 && dt > 0 ? (float)((s->frames - s->frames_at_last) / dt) : 0.f;
  m.frames = s->frames;
  m.frames_dropped = s->dropped;
  m.errors = s->errors + s->output_errors;
  m.reconnects = s->reconnects;
  m.source = s->source;
  m.pixel_format = s->pixfmt;
  m.width = (int16_t)s->width;
  m.height = (int16_t)s->height;
  m.threshold = (int16_t)det->threshold;
  m.min_area = det->min_area;
  m.max_area = det->max_area;
  m.max_elongation = det->max_elongation;
  m.max_blobs = (int16_t)det->max_blobs;
  m.exposure_us = lv->exposure_us;
  m.gain = lv->gain;
  m.frame_rate = lv->frame_rate;
  m.version = (char *)edge_version;
  m.message = s->message;
  m.mask_state = (int8_t)lv->mask_state;
  m.saving_frames = (int8_t)lv->saving;
  m.config_sequence = cf->last_sequence;
  m.configs_applied = cf->applied;
  m.configs_refused = cf->refused;
  m.configs_malformed = cf->malformed;
  m.refused_fields = cf->refused_fields;
  m.refused = (char *)cf->refused_text;
  publish_status(pub, &m);
  s->last_status_us = now;
  s->frames_at_last = s->frames;
}
