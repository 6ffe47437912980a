/* config: the host's settings for this edge. vsn.edge_config_t arrives on
 * VSN_CONFIG_<camera id> (camera_id = that id) or VSN_CONFIG_all (camera_id =
 * ALL_CAMERAS); every message is checked (proto/vsn_check_edge_config.h)
 * and a malformed one is counted and never applied. A valid one whose
 * sequence is above the last one handled is applied field by field: the
 * detector's threshold and areas at once, exposure, gain and frame rate
 * through the source's setters (a source without one refuses the field),
 * the mask and frame-saving commands handed to the caller as requests.
 * Refused fields are counted and explained for the status message; a
 * sequence at or below the last one handled is ignored (a harmless repeat).
 *
 * config_poll() never blocks: it polls LCM's file descriptor with a zero
 * timeout, and handles at most CONFIG_MAX_PER_POLL messages. Nothing is
 * allocated here (the LCM library allocates for a message that arrives). */
#ifndef VSN_EDGE_CONFIG_H
#define VSN_EDGE_CONFIG_H

#include <stdint.h>

#include <lcm/lcm.h>

#include "edge/blobs.h"
#include "vsn_edge_config_t.h" /* FIELD_*, MASK_*, SAVE_* */

enum { CONFIG_MAX_PER_POLL = 16 };

/* config_handle()'s outcomes. */
enum {
  CONFIG_MALFORMED = -1, /* failed the check, or the wrong camera for the channel */
  CONFIG_APPLIED = 0,    /* handled (refused_fields tells what was not applied) */
  CONFIG_IGNORED = 1,    /* a sequence at or below the last one handled */
};

/* What a config changes: the caller's settings in force, and the source's
 * setters. A setter returns 0, or a negative code with a short reason in
 * err; a NULL setter means the source has no such control. */
typedef struct config_target {
  blobs_config_t *det;  /* threshold, min_area, max_area: changed in place */
  int32_t *exposure_us; /* in force, microseconds; updated when the source takes it */
  float *gain;          /* in force, driver units */
  float *frame_rate;    /* in force, frames/s */
  int (*set_exposure)(void *src, int32_t us, char *err, int errlen);
  int (*set_gain)(void *src, float gain, char *err, int errlen);
  int (*set_frame_rate)(void *src, float fps, char *err, int errlen);
  void *src;            /* the setters' first argument */
  const char *src_name; /* "the file source", for reasons */
  int can_save;         /* frames can be saved (--save-frames DIR was given) */
} config_target_t;

typedef struct config {
  int camera_id;
  char channel[32]; /* VSN_CONFIG_<id> */
  lcm_t *lcm;       /* not owned; NULL = no configs (no LCM, or a log) */
  lcm_subscription_t *sub_one, *sub_all;
  config_target_t *target;  /* during config_poll() only */
  int handled_in_poll;      /* configs applied by the current config_poll() */
  int64_t last_sequence;    /* of the last config handled, 0 = none */
  int32_t applied;          /* configs handled */
  int32_t refused;          /* ... with at least one field refused */
  int32_t malformed;        /* configs that failed the check */
  int32_t refused_fields;   /* FIELD_* bits refused in the last config handled */
  char refused_text[200];   /* why ("" when nothing refused) */
  char malformed_text[160]; /* the last malformed config's reason */
  int mask_request;         /* MASK_LEARN / MASK_CLEAR asked by the last config, 0 = none;
                               the caller acts on it and clears it */
  int save_request;         /* SAVE_START / SAVE_STOP, likewise */
} config_t;

/* Subscribes to VSN_CONFIG_<camera_id> and VSN_CONFIG_all on lcm (NULL: no
 * configs, config_poll() does nothing). Returns 0 or -EIO. */
int config_init(config_t *c, lcm_t *lcm, int camera_id);
void config_close(config_t *c);

/* Handles the configs that have arrived, without blocking. Returns how many
 * were handled (applied or refused, not ignored or malformed). */
int config_poll(config_t *c, config_target_t *t);

/* Checks and applies one encoded message that came on `channel`; the core
 * of config_poll(), without LCM. Returns CONFIG_*. */
int config_handle(config_t *c, const char *channel, const void *buf, int len, config_target_t *t);

#endif
