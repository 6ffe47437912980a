/* run: vsn-edge's run (run.h). */
#include "edge/run.h"

#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "edge/blobs.h"
#include "edge/config.h"
#include "edge/filesrc.h"
#include "edge/mask.h"
#include "edge/pgm.h"
#include "edge/publish.h"
#include "edge/source.h"
#include "edge/status.h"
#include "edge/v4l2src.h"

static volatile sig_atomic_t stop_requested = 0;
static void on_signal(int sig) {
  (void)sig;
  stop_requested = 1;
}

/* ---- the sources' setters for the host's configs -------------------------------------- */

static int cam_set_exposure(void *src, int32_t us, char *err, int errlen) {
  return v4l2src_set_exposure(src, us, err, errlen);
}
static int cam_set_gain(void *src, float gain, char *err, int errlen) {
  return v4l2src_set_gain(src, gain, err, errlen);
}
static int cam_set_frame_rate(void *src, float fps, char *err, int errlen) {
  return v4l2src_set_frame_rate(src, fps, err, errlen);
}
static int files_set_frame_rate(void *src, float fps, char *err, int errlen) {
  int rc = filesrc_set_fps(src, fps);
  if (rc != 0 && err && errlen > 0) snprintf(err, (size_t)errlen, "bad frame rate");
  return rc;
}

/* ---- the run ------------------------------------------------------------------------------ */

/* Everything one run holds; set up before the first frame. */
typedef struct run {
  const options_t *o;
  int is_v4l2; /* else fs */
  filesrc_t fs;
  v4l2src_t vs;
  status_stats_t st;
  status_live_t lv;
  blobs_t det;
  blobs_config_t cfg; /* the detector's settings in force (configs change them) */
  blobs_result_t res;
  publish_t pub;
  config_t cf;
  config_target_t tgt;
  uint8_t *mask, *seen; /* st.width x st.height each, owned */
  size_t npix;
  int det_ok, pub_ok, cf_ok; /* what run_close() must release */
  int learning;              /* learning a mask from the coming frames */
  int64_t learn_first;       /* st.frames when the learning started */
  int learn_from_host;       /* the learning was asked by a config */
  int64_t pending_dropped;   /* reported in the next blob list */
  char err[512];
} run_t;

/* Outcomes of the steps below (besides 0 and 1 = a frame). */
enum {
  RUN_FAILED = -1, /* an error, printed: exit 1 */
  RUN_END = -2,    /* the files ended */
  RUN_SKIP = -3,   /* the frame did not fit: on to the next one */
};

/* Step: open the source; its size sizes everything else. */
static int run_open_source(run_t *r) {
  const options_t *o = r->o;
  status_stats_t *st = &r->st;
  int rc;
  if (r->is_v4l2) {
    v4l2src_config_t vc;
    memset(&vc, 0, sizeof(vc));
    vc.device = o->device;
    vc.width = o->width;
    vc.height = o->height;
    vc.fourcc = o->fourcc;
    vc.fps = o->fps;
    vc.exposure_us = o->exposure_us;
    vc.gain = o->gain;
    vc.n_buffers = o->buffers;
    rc = v4l2src_open(&r->vs, &vc, r->err, sizeof(r->err));
    if (rc == 0) {
      st->width = r->vs.width;
      st->height = r->vs.height;
      v4l2src_fourcc_name(r->vs.fourcc, st->pixfmt);
      snprintf(st->source, sizeof(st->source), "%s", o->device);
      snprintf(st->message, sizeof(st->message), "%s", r->vs.message);
      if (r->vs.message[0] && !o->quiet) fprintf(stderr, "vsn-edge: %s\n", r->vs.message);
    }
  } else if (o->images) {
    rc = filesrc_open_images(&r->fs, o->images, o->fps, r->err, sizeof(r->err));
    snprintf(st->source, sizeof(st->source), "images:%s", o->images);
    snprintf(st->pixfmt, sizeof(st->pixfmt), "PGM");
  } else {
    rc = filesrc_open_raw(&r->fs, o->raw, o->width, o->height, o->fps, r->err, sizeof(r->err));
    snprintf(st->source, sizeof(st->source), "raw:%s", o->raw);
    snprintf(st->pixfmt, sizeof(st->pixfmt), "GREY");
  }
  if (rc != 0) {
    fprintf(stderr, "vsn-edge: %s\n", r->err);
    return RUN_FAILED;
  }
  if (!r->is_v4l2) {
    st->width = r->fs.width;
    st->height = r->fs.height;
  }
  return 0;
}

/* Step: everything the frame loop needs, allocated once. */
static int run_setup(run_t *r) {
  const options_t *o = r->o;
  const int w = r->st.width, h = r->st.height;
  if (blobs_init(&r->det, w, h) != 0) {
    fprintf(stderr, "vsn-edge: cannot size the detector for %dx%d\n", w, h);
    return RUN_FAILED;
  }
  r->det_ok = 1;
  r->cfg = o->det;
  r->npix = (size_t)w * (size_t)h;
  /* Always: the host may ask to learn a mask at any time. */
  r->mask = calloc(r->npix, 1);
  r->seen = calloc(r->npix, 1);
  if (!r->mask || !r->seen) {
    fprintf(stderr, "vsn-edge: out of memory\n");
    return RUN_FAILED;
  }
  if (o->mask) {
    if (mask_load(o->mask, w, h, r->mask, r->err, sizeof(r->err)) != 0) {
      fprintf(stderr, "vsn-edge: %s\n", r->err);
      return RUN_FAILED;
    }
    r->cfg.mask = r->mask;
    r->cfg.mask_stride = w;
  }
  if (publish_init(&r->pub, o->use_lcm, o->lcm_url, o->camera_id, r->err, sizeof(r->err)) != 0) {
    fprintf(stderr, "vsn-edge: %s\n", r->err);
    return RUN_FAILED;
  }
  r->pub_ok = 1;
  if (config_init(&r->cf, r->pub.lcm, o->camera_id) != 0) {
    fprintf(stderr, "vsn-edge: cannot subscribe to VSN_CONFIG_%d\n", o->camera_id);
    return RUN_FAILED;
  }
  r->cf_ok = 1;
  status_live_t lv = {o->exposure_us, o->gain, (float)o->fps,
                      o->mask         ? VSN_EDGE_STATUS_T_MASK_IN_FORCE
                      : o->learn_mask ? VSN_EDGE_STATUS_T_MASK_LEARNING
                                      : VSN_EDGE_STATUS_T_MASK_NONE,
                      o->save_dir != NULL};
  r->lv = lv;
  r->learning = o->learn_mask != NULL;
  config_target_t *t = &r->tgt;
  t->det = &r->cfg;
  t->exposure_us = &r->lv.exposure_us;
  t->gain = &r->lv.gain;
  t->frame_rate = &r->lv.frame_rate;
  t->can_save = o->save_dir != NULL;
  if (r->is_v4l2) {
    t->set_exposure = cam_set_exposure;
    t->set_gain = cam_set_gain;
    t->set_frame_rate = cam_set_frame_rate;
    t->src = &r->vs;
    t->src_name = "the camera";
  } else {
    t->set_frame_rate = files_set_frame_rate;
    t->src = &r->fs;
    t->src_name = o->images ? "the image-file source" : "the raw-file source";
  }
  if (o->csv && publish_open_csv(&r->pub, o->csv, r->err, sizeof(r->err)) != 0) {
    fprintf(stderr, "vsn-edge: %s\n", r->err);
    return RUN_FAILED;
  }
  if (o->save_dir) {
    struct stat sd;
    if (stat(o->save_dir, &sd) != 0 && mkdir(o->save_dir, 0777) != 0) {
      fprintf(stderr, "vsn-edge: %s: cannot create: %s\n", o->save_dir, strerror(errno));
      return RUN_FAILED;
    }
    if (stat(o->save_dir, &sd) != 0 || !S_ISDIR(sd.st_mode)) {
      fprintf(stderr, "vsn-edge: %s: not a directory\n", o->save_dir);
      return RUN_FAILED;
    }
  }
  return 0;
}

/* The next frame into f: 1, 0 when none came (V4L2: timeout, reconnecting;
 * the source's state copied into the status), RUN_END, or RUN_FAILED. */
static int run_next(run_t *r, source_frame_t *f) {
  if (r->is_v4l2) {
    status_stats_t *st = &r->st;
    const int got = v4l2src_next(&r->vs, f, 200);
    st->errors = r->vs.errors;
    st->reconnects = r->vs.reconnects;
    st->state = r->vs.state == V4L2SRC_STREAMING ? VSN_EDGE_STATUS_T_STATE_STREAMING
                                                 : VSN_EDGE_STATUS_T_STATE_RECONNECTING;
    if (r->vs.message[0] && strcmp(r->vs.message, st->message) != 0) {
      snprintf(st->message, sizeof(st->message), "%s", r->vs.message);
      if (!r->o->quiet) fprintf(stderr, "vsn-edge: %s\n", r->vs.message);
    }
    return got == 1 ? 1 : 0;
  }
  const int got = filesrc_next(&r->fs, f, r->err, sizeof(r->err));
  if (got < 0) {
    fprintf(stderr, "vsn-edge: %s\n", r->err);
    return RUN_FAILED;
  }
  return got == 0 ? RUN_END : 1;
}

/* The mask learning's share of a frame; at the last learning frame the
 * mask is grown, written (--learn-mask) and put in force. Returns 0 or
 * RUN_FAILED (the command line's --learn-mask could not be written). */
static int run_learn(run_t *r, const source_frame_t *f) {
  const options_t *o = r->o;
  status_stats_t *st = &r->st;
  mask_learn_frame(&f->img, r->cfg.threshold, r->seen);
  if (st->frames - r->learn_first < o->learn_frames) return 0;
  mask_grow(r->seen, st->width, st->height, MASK_GROW, r->mask);
  r->learning = 0;
  if (o->learn_mask) {
    int wr = pgm_write_8bit(o->learn_mask, r->mask, st->width, st->height, st->width);
    if (wr != 0 && !r->learn_from_host) { /* the --learn-mask of the command line */
      fprintf(stderr, "vsn-edge: %s: %s\n", o->learn_mask, strerror(-wr));
      return RUN_FAILED;
    }
    if (wr != 0) st->output_errors++;
  }
  r->cfg.mask = r->mask;
  r->cfg.mask_stride = st->width;
  r->lv.mask_state = VSN_EDGE_STATUS_T_MASK_IN_FORCE;
  snprintf(st->message, sizeof(st->message), "mask learned from %d frames%s%s", o->learn_frames,
           o->learn_mask ? ": " : "", o->learn_mask ? o->learn_mask : "");
  return 0;
}

/* One frame: detect, publish, save, learn. Returns 0, RUN_SKIP (a frame of
 * another size than the detector was sized for), or RUN_FAILED. */
static int run_frame(run_t *r, const source_frame_t *f) {
  const options_t *o = r->o;
  status_stats_t *st = &r->st;
  if (blobs_detect(&r->det, &f->img, &r->cfg, &r->res) != 0) {
    st->errors++;
    snprintf(st->message, sizeof(st->message), "frame %dx%d does not fit the detector",
             f->img.width, f->img.height);
    return RUN_SKIP;
  }
  st->frames++;
  st->dropped += f->dropped;
  r->pending_dropped += f->dropped;
  publish_meta_t m;
  memset(&m, 0, sizeof(m));
  m.sequence = f->sequence;
  m.t_mono_us = f->t_mono_us;
  m.t_realtime_us = f->t_realtime_us;
  m.exposure_us = r->lv.exposure_us;
  m.gain = r->lv.gain;
  m.threshold = r->cfg.threshold;
  m.flags = (f->monotonic ? 0 : VSN_BLOB_LIST_T_FLAG_TIMESTAMP_NOT_MONOTONIC) |
            (r->cfg.mask ? VSN_BLOB_LIST_T_FLAG_MASKED : 0);
  m.frames_dropped = (int32_t)r->pending_dropped;
  if (publish_blobs(&r->pub, &f->img, &m, &r->res, f->index) == 0) {
    r->pending_dropped = 0;
  } else {
    st->output_errors++;
    snprintf(st->message, sizeof(st->message), "LCM publish failed (%lld messages so far)",
             (long long)r->pub.publish_errors);
  }
  if (r->lv.saving && f->index % o->every == 0) {
    char path[1400];
    snprintf(path, sizeof(path), "%s/frame_%06lld.pgm", o->save_dir, (long long)f->index);
    int wr = pgm_write_8bit(path, f->img.buf, f->img.width, f->img.height, f->img.stride);
    if (wr != 0) {
      st->output_errors++;
      st->saves_failed++;
      snprintf(st->message, sizeof(st->message), "%.300s: %s", path, strerror(-wr));
      if (st->saves_failed == 1) fprintf(stderr, "vsn-edge: %s\n", st->message);
    }
  }
  return r->learning ? run_learn(r, f) : 0;
}

/* After config_poll() handled configs: acts on their mask and saving
 * requests, and says so in a status message at once (the host waits for
 * it). Returns the time of that message. */
static int64_t run_configs_applied(run_t *r) {
  config_t *cf = &r->cf;
  status_stats_t *st = &r->st;
  if (cf->mask_request == VSN_EDGE_CONFIG_T_MASK_LEARN) {
    memset(r->seen, 0, r->npix);
    r->cfg.mask = NULL;
    r->learning = 1;
    r->learn_first = st->frames;
    r->learn_from_host = 1;
    r->lv.mask_state = VSN_EDGE_STATUS_T_MASK_LEARNING;
  } else if (cf->mask_request == VSN_EDGE_CONFIG_T_MASK_CLEAR) {
    r->cfg.mask = NULL;
    r->learning = 0;
    r->lv.mask_state = VSN_EDGE_STATUS_T_MASK_NONE;
  }
  if (cf->save_request) r->lv.saving = cf->save_request == VSN_EDGE_CONFIG_T_SAVE_START;
  cf->mask_request = cf->save_request = 0;
  snprintf(st->message, sizeof(st->message), "config %lld applied%s%.300s",
           (long long)cf->last_sequence, cf->refused_fields ? ", refused: " : "", cf->refused_text);
  if (!r->o->quiet) fprintf(stderr, "vsn-edge: %s\n", st->message);
  const int64_t now = source_now_mono_us();
  status_send(&r->pub, r->o->camera_id, &r->cfg, &r->lv, cf, st, now);
  return now;
}

/* Step: the end of a run that got to the frame loop: the raw stream's
 * verdict, the STOPPED status, the summary. Returns exit_code, or 1 when
 * frames could not be saved. */
static int run_finish(run_t *r, int exit_code) {
  const options_t *o = r->o;
  status_stats_t *st = &r->st;
  if (o->raw && exit_code == 0) {
    const long long frame_bytes = (long long)o->width * o->height;
    if (r->fs.trailing > 0)
      fprintf(stderr,
              "vsn-edge: %s: the stream ends inside frame %lld (%zu of %lld bytes): kept the "
              "%lld whole frames; its size is not a multiple of %dx%d\n",
              o->raw, (long long)r->fs.index, r->fs.trailing, frame_bytes, (long long)r->fs.index,
              o->width, o->height);
    else if (!o->quiet)
      fprintf(stderr, "vsn-edge: %s: %lld frames; the stream size is a multiple of %dx%d\n", o->raw,
              (long long)r->fs.index, o->width, o->height);
  }
  st->state = VSN_EDGE_STATUS_T_STATE_STOPPED;
  status_send(&r->pub, o->camera_id, &r->cfg, &r->lv, &r->cf, st, source_now_mono_us());
  if (!o->quiet)
    fprintf(stderr, "vsn-edge: %lld frames, %lld dropped, %lld errors, %lld reconnects\n",
            (long long)st->frames, (long long)st->dropped,
            (long long)(st->errors + st->output_errors), (long long)st->reconnects);
  /* Outputs that are files must be complete: a failed write is an exit 1. */
  if (st->saves_failed > 0) {
    fprintf(stderr, "vsn-edge: %lld frames could not be saved to %s\n", (long long)st->saves_failed,
            o->save_dir);
    exit_code = 1;
  }
  return exit_code;
}

/* Releases what run_setup() took and closes the source; a failed run's CSV
 * is dropped, a failed output write makes the exit code 1. */
static int run_close(run_t *r, int exit_code) {
  if (r->cf_ok) config_close(&r->cf); /* before publish_close destroys the LCM instance */
  if (r->pub_ok) {
    /* Nothing partial: drop the CSV of a failed run. */
    if (exit_code != 0) publish_discard_csv(&r->pub);
    const int had_csv = r->pub.csv != NULL;
    const int to_file = r->pub.log_on;
    int cr = publish_close(&r->pub);
    if (cr != 0 && had_csv) {
      fprintf(stderr, "vsn-edge: %s: write failed: %s\n", r->o->csv, strerror(-cr));
      exit_code = 1;
    }
    /* A log (file://...?mode=w) must be complete: a failed write is exit 1. */
    if (r->pub.publish_errors > 0) {
      fprintf(stderr, "vsn-edge: %lld LCM messages could not be published%s\n",
              (long long)r->pub.publish_errors, to_file ? " (no log written)" : "");
      if (to_file) exit_code = 1;
    }
  }
  if (r->det_ok) blobs_release(&r->det);
  free(r->mask);
  free(r->seen);
  if (r->is_v4l2)
    v4l2src_close(&r->vs);
  else
    filesrc_close(&r->fs);
  return exit_code;
}

int edge_run(const options_t *o) {
  run_t run;
  run_t *r = &run;
  memset(r, 0, sizeof(*r));
  r->o = o;
  r->is_v4l2 = o->device != NULL;
  if (run_open_source(r) != 0) return 1;
  if (run_setup(r) != 0) return run_close(r, 1);

  struct sigaction sa;
  memset(&sa, 0, sizeof(sa));
  sa.sa_handler = on_signal; /* no SA_RESTART: poll() returns EINTR */
  sigaction(SIGINT, &sa, NULL);
  sigaction(SIGTERM, &sa, NULL);

  r->st.state = VSN_EDGE_STATUS_T_STATE_STREAMING;
  const int64_t interval_us = (int64_t)(o->status_interval * 1e6);
  status_send(&r->pub, o->camera_id, &r->cfg, &r->lv, &r->cf, &r->st, source_now_mono_us());

  /* Step: the frame loop. */
  int exit_code = 0;
  while (!stop_requested && (o->frames == 0 || r->st.frames < o->frames)) {
    source_frame_t f;
    const int got = run_next(r, &f);
    if (got == RUN_FAILED) exit_code = 1;
    if (got == RUN_FAILED || got == RUN_END) break;
    int64_t now = source_now_mono_us();
    if (got == 1) {
      const int fr = run_frame(r, &f);
      if (fr == RUN_SKIP) continue;
      if (fr == RUN_FAILED) {
        exit_code = 1;
        break;
      }
    }
    /* The host's configs: never blocks, nothing allocated when none came. */
    if (config_poll(&r->cf, &r->tgt) > 0) now = run_configs_applied(r);
    if (now - r->st.last_status_us >= interval_us)
      status_send(&r->pub, o->camera_id, &r->cfg, &r->lv, &r->cf, &r->st, now);
  }
  return run_close(r, run_finish(r, exit_code));
}
