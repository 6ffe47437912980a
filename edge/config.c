/* config: see config.h. */
#include "edge/config.h"

#include <errno.h>
#include <poll.h>
#include <stdio.h>
#include <string.h>

#include "proto/vsn_check_edge_config.h"
#include "vsn_edge_config_t.h"
#include "proto/vsn_channels.h"

static const char kChannelAll[] = VSN_CHANNEL_CONFIG_ALL;

/* Appends "what: why" to the refusals of the config being handled. */
static void refuse(config_t *c, int32_t field, const char *what, const char *why) {
  c->refused_fields |= field;
  size_t n = strlen(c->refused_text);
  if (n + 4 >= sizeof(c->refused_text)) return;
  snprintf(c->refused_text + n, sizeof(c->refused_text) - n, "%s%s: %s", n ? "; " : "", what, why);
}

static int malformed(config_t *c, const char *channel, const char *why) {
  c->malformed++;
  snprintf(c->malformed_text, sizeof(c->malformed_text), "%.20s: %.130s", channel, why);
  return CONFIG_MALFORMED;
}

/* A source control the source lacks, or whose setter failed (rc != 0). */
static int control_refused(config_t *c, const config_target_t *t, int32_t field, const char *what,
                           int has_setter, int rc, const char *why) {
  char text[120];
  if (!has_setter) {
    snprintf(text, sizeof(text), "%s has no %s control", t->src_name ? t->src_name : "the source",
             what);
    refuse(c, field, what, text);
    return 1;
  }
  if (rc == 0) return 0;
  refuse(c, field, what, why[0] ? why : "the driver refused it");
  return 1;
}

static void apply(config_t *c, const vsn_edge_config_t *m, config_target_t *t) {
  const int32_t f = m->fields;
  /* The detector: the fields together must give a valid detector config. */
  blobs_config_t det = *t->det;
  if (f & VSN_EDGE_CONFIG_T_FIELD_THRESHOLD) det.threshold = m->threshold;
  if (f & VSN_EDGE_CONFIG_T_FIELD_MIN_AREA) det.min_area = m->min_area;
  if (f & VSN_EDGE_CONFIG_T_FIELD_MAX_AREA) det.max_area = m->max_area;
  const int32_t det_fields =
      f & (VSN_EDGE_CONFIG_T_FIELD_THRESHOLD | VSN_EDGE_CONFIG_T_FIELD_MIN_AREA |
           VSN_EDGE_CONFIG_T_FIELD_MAX_AREA);
  char why[120];
  if (det_fields) {
    if (blobs_config_check(&det, why, sizeof(why)) == 0)
      *t->det = det;
    else
      refuse(c, det_fields, "detector", why);
  }
  if (f & VSN_EDGE_CONFIG_T_FIELD_EXPOSURE) {
    why[0] = 0;
    int rc = t->set_exposure ? t->set_exposure(t->src, m->exposure_us, why, sizeof(why)) : 0;
    if (!control_refused(c, t, VSN_EDGE_CONFIG_T_FIELD_EXPOSURE, "exposure", !!t->set_exposure, rc,
                         why))
      *t->exposure_us = m->exposure_us;
  }
  if (f & VSN_EDGE_CONFIG_T_FIELD_GAIN) {
    why[0] = 0;
    int rc = t->set_gain ? t->set_gain(t->src, m->gain, why, sizeof(why)) : 0;
    if (!control_refused(c, t, VSN_EDGE_CONFIG_T_FIELD_GAIN, "gain", !!t->set_gain, rc, why))
      *t->gain = m->gain;
  }
  if (f & VSN_EDGE_CONFIG_T_FIELD_FRAME_RATE) {
    why[0] = 0;
    int rc = t->set_frame_rate ? t->set_frame_rate(t->src, m->frame_rate, why, sizeof(why)) : 0;
    if (!control_refused(c, t, VSN_EDGE_CONFIG_T_FIELD_FRAME_RATE, "frame rate",
                         !!t->set_frame_rate, rc, why))
      *t->frame_rate = m->frame_rate;
  }
  if (f & VSN_EDGE_CONFIG_T_FIELD_MASK) c->mask_request = m->mask_command;
  if (f & VSN_EDGE_CONFIG_T_FIELD_SAVE_FRAMES) {
    if (m->save_command == VSN_EDGE_CONFIG_T_SAVE_START && !t->can_save)
      refuse(c, VSN_EDGE_CONFIG_T_FIELD_SAVE_FRAMES, "save frames",
             "vsn-edge was started without --save-frames DIR");
    else
      c->save_request = m->save_command;
  }
}

int config_handle(config_t *c, const char *channel, const void *buf, int len, config_target_t *t) {
  vsn_edge_config_t m;
  char why[128] = "";
  if (vsn_edge_config_decode_checked(buf, len, &m, why, sizeof(why)) != 0)
    return malformed(c, channel, why);
  const int to_all = strcmp(channel, kChannelAll) == 0;
  if (to_all ? m.camera_id != VSN_EDGE_CONFIG_T_ALL_CAMERAS : m.camera_id != c->camera_id) {
    snprintf(why, sizeof(why), "camera_id %d does not match the channel", m.camera_id);
    return malformed(c, channel, why);
  }
  if (m.sequence <= c->last_sequence) return CONFIG_IGNORED;
  c->last_sequence = m.sequence;
  c->refused_fields = 0;
  c->refused_text[0] = 0;
  apply(c, &m, t);
  c->applied++;
  if (c->refused_fields) c->refused++;
  return CONFIG_APPLIED;
}

static void on_config(const lcm_recv_buf_t *rb, const char *channel, void *user) {
  config_t *c = user;
  if (!c->target || rb->data_size > 0x7fffffff) return;
  if (config_handle(c, channel, rb->data, (int)rb->data_size, c->target) == CONFIG_APPLIED)
    c->handled_in_poll++;
}

int config_init(config_t *c, lcm_t *lcm, int camera_id) {
  memset(c, 0, sizeof(*c));
  c->camera_id = camera_id;
  snprintf(c->channel, sizeof(c->channel), VSN_CHANNEL_CONFIG_PREFIX "%d", camera_id);
  if (!lcm) return 0;
  /* LCM's channel argument is a regular expression: both are literal. */
  c->sub_one = lcm_subscribe(lcm, c->channel, on_config, c);
  c->sub_all = lcm_subscribe(lcm, kChannelAll, on_config, c);
  if (!c->sub_one || !c->sub_all) {
    if (c->sub_one) lcm_unsubscribe(lcm, c->sub_one);
    if (c->sub_all) lcm_unsubscribe(lcm, c->sub_all);
    c->sub_one = c->sub_all = NULL;
    return -EIO;
  }
  c->lcm = lcm;
  return 0;
}

void config_close(config_t *c) {
  if (c->lcm) {
    lcm_unsubscribe(c->lcm, c->sub_one);
    lcm_unsubscribe(c->lcm, c->sub_all);
  }
  c->lcm = NULL;
  c->sub_one = c->sub_all = NULL;
}

int config_poll(config_t *c, config_target_t *t) {
  if (!c->lcm) return 0;
  const int fd = lcm_get_fileno(c->lcm);
  if (fd < 0) return 0;
  c->target = t;
  c->handled_in_poll = 0;
  for (int i = 0; i < CONFIG_MAX_PER_POLL; i++) {
    struct pollfd p = {.fd = fd, .events = POLLIN};
    if (poll(&p, 1, 0) <= 0 || !(p.revents & POLLIN)) break;
    if (lcm_handle(c->lcm) != 0) break;
  }
  c->target = NULL;
  return c->handled_in_poll;
}
