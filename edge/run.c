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

int edge_run(const options_t *o) {
  char err[512] = "";
  /* Step: open the source; its size sizes everything else. */
  filesrc_t fs;
  v4l2src_t vs;
  int is_v4l2 = o->device != NULL;
  status_stats_t st;
  memset(&st, 0, sizeof(st));
  int rc;
  if (is_v4l2) {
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
    rc = v4l2src_open(&vs, &vc, err, sizeof(err));
    if (rc == 0) {
      st.width = vs.width;
      st.height = vs.height;
      v4l2src_fourcc_name(vs.fourcc, st.pixfmt);
      snprintf(st.source, sizeof(st.source), "%s", o->device);
      snprintf(st.message, sizeof(st.message), "%s", vs.message);
      if (vs.message[0] && !o->quiet) fprintf(stderr, "vsn-edge: %s\n", vs.message);
    }
  } else if (o->images) {
    rc = filesrc_open_images(&fs, o->images, o->fps, err, sizeof(err));
    snprintf(st.source, sizeof(st.source), "images:%s", o->images);
    snprintf(st.pixfmt, sizeof(st.pixfmt), "PGM");
  } else {
    rc = filesrc_open_raw(&fs, o->raw, o->width, o->height, o->fps, err, sizeof(err));
    snprintf(st.source, sizeof(st.source), "raw:%s", o->raw);
    snprintf(st.pixfmt, sizeof(st.pixfmt), "GREY");
  }
  if (rc != 0) {
    fprintf(stderr, "vsn-edge: %s\n", err);
    return 1;
  }
  if (!is_v4l2) {
    st.width = fs.width;
    st.height = fs.height;
  }

  /* Step: everything the frame loop needs, allocated once. */
  int exit_code = 0;
  blobs_t det;
  publish_t pub;
  memset(&pub, 0, sizeof(pub));
  uint8_t *mask = NULL, *seen = NULL;
  int det_ok = 0, pub_ok = 0, cf_ok = 0;
  if (blobs_init(&det, st.width, st.height) != 0) {
    fprintf(stderr, "vsn-edge: cannot size the detector for %dx%d\n", st.width, st.height);
    exit_code = 1;
    goto done;
  }
  det_ok = 1;
  blobs_config_t cfg = o->det;
  size_t npix = (size_t)st.width * (size_t)st.height;
  /* Always: the host may ask to learn a mask at any time. */
  {
    mask = calloc(npix, 1);
    seen = calloc(npix, 1);
    if (!mask || !seen) {
      fprintf(stderr, "vsn-edge: out of memory\n");
      exit_code = 1;
      goto done;
    }
  }
  if (o->mask) {
    if (mask_load(o->mask, st.width, st.height, mask, err, sizeof(err)) != 0) {
      fprintf(stderr, "vsn-edge: %s\n", err);
      exit_code = 1;
      goto done;
    }
    cfg.mask = mask;
    cfg.mask_stride = st.width;
  }
  if (publish_init(&pub, o->use_lcm, o->lcm_url, o->camera_id, err, sizeof(err)) != 0) {
    fprintf(stderr, "vsn-edge: %s\n", err);
    exit_code = 1;
    goto done;
  }
  pub_ok = 1;
  config_t cf;
  if (config_init(&cf, pub.lcm, o->camera_id) != 0) {
    fprintf(stderr, "vsn-edge: cannot subscribe to VSN_CONFIG_%d\n", o->camera_id);
    exit_code = 1;
    goto done;
  }
  cf_ok = 1;
  status_live_t lv = {o->exposure_us, o->gain, (float)o->fps,
                      o->mask         ? VSN_EDGE_STATUS_T_MASK_IN_FORCE
                      : o->learn_mask ? VSN_EDGE_STATUS_T_MASK_LEARNING
                                      : VSN_EDGE_STATUS_T_MASK_NONE,
                      o->save_dir != NULL};
  int learning = o->learn_mask != NULL; /* learning a mask from the coming frames */
  int64_t learn_first = 0;              /* st.frames when the learning started */
  int learn_from_host = 0;              /* the learning was asked by a config */
  config_target_t tgt;
  memset(&tgt, 0, sizeof(tgt));
  tgt.det = &cfg;
  tgt.exposure_us = &lv.exposure_us;
  tgt.gain = &lv.gain;
  tgt.frame_rate = &lv.frame_rate;
  tgt.can_save = o->save_dir != NULL;
  if (is_v4l2) {
    tgt.set_exposure = cam_set_exposure;
    tgt.set_gain = cam_set_gain;
    tgt.set_frame_rate = cam_set_frame_rate;
    tgt.src = &vs;
    tgt.src_name = "the camera";
  } else {
    tgt.set_frame_rate = files_set_frame_rate;
    tgt.src = &fs;
    tgt.src_name = o->images ? "the image-file source" : "the raw-file source";
  }
  if (o->csv && publish_open_csv(&pub, o->csv, err, sizeof(err)) != 0) {
    fprintf(stderr, "vsn-edge: %s\n", err);
    exit_code = 1;
    goto done;
  }
  if (o->save_dir) {
    struct stat sd;
    if (stat(o->save_dir, &sd) != 0 && mkdir(o->save_dir, 0777) != 0) {
      fprintf(stderr, "vsn-edge: %s: cannot create: %s\n", o->save_dir, strerror(errno));
      exit_code = 1;
      goto done;
    }
    if (stat(o->save_dir, &sd) != 0 || !S_ISDIR(sd.st_mode)) {
      fprintf(stderr, "vsn-edge: %s: not a directory\n", o->save_dir);
      exit_code = 1;
      goto done;
    }
  }

  struct sigaction sa;
  memset(&sa, 0, sizeof(sa));
  sa.sa_handler = on_signal; /* no SA_RESTART: poll() returns EINTR */
  sigaction(SIGINT, &sa, NULL);
  sigaction(SIGTERM, &sa, NULL);

  st.state = VSN_EDGE_STATUS_T_STATE_STREAMING;
  int64_t interval_us = (int64_t)(o->status_interval * 1e6);
  status_send(&pub, o->camera_id, &cfg, &lv, &cf, &st, source_now_mono_us());
  int64_t pending_dropped = 0; /* reported in the next message */
  blobs_result_t res;

  /* Step: the frame loop. */
  while (!stop_requested && (o->frames == 0 || st.frames < o->frames)) {
    source_frame_t f;
    int got;
    if (is_v4l2) {
      got = v4l2src_next(&vs, &f, 200);
      st.errors = vs.errors;
      st.reconnects = vs.reconnects;
      st.state = vs.state == V4L2SRC_STREAMING ? VSN_EDGE_STATUS_T_STATE_STREAMING
                                               : VSN_EDGE_STATUS_T_STATE_RECONNECTING;
      if (vs.message[0] && strcmp(vs.message, st.message) != 0) {
        snprintf(st.message, sizeof(st.message), "%s", vs.message);
        if (!o->quiet) fprintf(stderr, "vsn-edge: %s\n", vs.message);
      }
    } else {
      got = filesrc_next(&fs, &f, err, sizeof(err));
      if (got < 0) {
        fprintf(stderr, "vsn-edge: %s\n", err);
        exit_code = 1;
        break;
      }
      if (got == 0) break;
    }
    int64_t now = source_now_mono_us();
    if (got == 1) {
      if (blobs_detect(&det, &f.img, &cfg, &res) != 0) {
        /* A frame of another size than the detector was sized for. */
        st.errors++;
        snprintf(st.message, sizeof(st.message), "frame %dx%d does not fit the detector",
                 f.img.width, f.img.height);
        continue;
      }
      st.frames++;
      st.dropped += f.dropped;
      pending_dropped += f.dropped;
      publish_meta_t m;
      memset(&m, 0, sizeof(m));
      m.sequence = f.sequence;
      m.t_mono_us = f.t_mono_us;
      m.t_realtime_us = f.t_realtime_us;
      m.exposure_us = lv.exposure_us;
      m.gain = lv.gain;
      m.threshold = cfg.threshold;
      m.flags = (f.monotonic ? 0 : VSN_BLOB_LIST_T_FLAG_TIMESTAMP_NOT_MONOTONIC) |
                (cfg.mask ? VSN_BLOB_LIST_T_FLAG_MASKED : 0);
      m.frames_dropped = (int32_t)pending_dropped;
      int pr = publish_blobs(&pub, &f.img, &m, &res, f.index);
      if (pr == 0) {
        pending_dropped = 0;
      } else {
        st.output_errors++;
        snprintf(st.message, sizeof(st.message), "LCM publish failed (%lld messages so far)",
                 (long long)pub.publish_errors);
      }
      if (lv.saving && f.index % o->every == 0) {
        char path[1400];
        snprintf(path, sizeof(path), "%s/frame_%06lld.pgm", o->save_dir, (long long)f.index);
        int wr = pgm_write_8bit(path, f.img.buf, f.img.width, f.img.height, f.img.stride);
        if (wr != 0) {
          st.output_errors++;
          st.saves_failed++;
          snprintf(st.message, sizeof(st.message), "%.300s: %s", path, strerror(-wr));
          if (st.saves_failed == 1) fprintf(stderr, "vsn-edge: %s\n", st.message);
        }
      }
      if (learning) {
        mask_learn_frame(&f.img, cfg.threshold, seen);
        if (st.frames - learn_first >= o->learn_frames) {
          mask_grow(seen, st.width, st.height, MASK_GROW, mask);
          learning = 0;
          if (o->learn_mask) {
            int wr = pgm_write_8bit(o->learn_mask, mask, st.width, st.height, st.width);
            if (wr != 0 && !learn_from_host) { /* the --learn-mask of the command line */
              fprintf(stderr, "vsn-edge: %s: %s\n", o->learn_mask, strerror(-wr));
              exit_code = 1;
              break;
            }
            if (wr != 0) st.output_errors++;
          }
          cfg.mask = mask;
          cfg.mask_stride = st.width;
          lv.mask_state = VSN_EDGE_STATUS_T_MASK_IN_FORCE;
          snprintf(st.message, sizeof(st.message), "mask learned from %d frames%s%s",
                   o->learn_frames, o->learn_mask ? ": " : "", o->learn_mask ? o->learn_mask : "");
        }
      }
    }
    /* The host's configs: never blocks, nothing allocated when none came. */
    if (config_poll(&cf, &tgt) > 0) {
      if (cf.mask_request == VSN_EDGE_CONFIG_T_MASK_LEARN) {
        memset(seen, 0, npix);
        cfg.mask = NULL;
        learning = 1;
        learn_first = st.frames;
        learn_from_host = 1;
        lv.mask_state = VSN_EDGE_STATUS_T_MASK_LEARNING;
      } else if (cf.mask_request == VSN_EDGE_CONFIG_T_MASK_CLEAR) {
        cfg.mask = NULL;
        learning = 0;
        lv.mask_state = VSN_EDGE_STATUS_T_MASK_NONE;
      }
      if (cf.save_request) lv.saving = cf.save_request == VSN_EDGE_CONFIG_T_SAVE_START;
      cf.mask_request = cf.save_request = 0;
      snprintf(st.message, sizeof(st.message), "config %lld applied%s%.300s",
               (long long)cf.last_sequence, cf.refused_fields ? ", refused: " : "",
               cf.refused_text);
      if (!o->quiet) fprintf(stderr, "vsn-edge: %s\n", st.message);
      now = source_now_mono_us();
      status_send(&pub, o->camera_id, &cfg, &lv, &cf, &st, now); /* the host waits for it */
    }
    if (now - st.last_status_us >= interval_us)
      status_send(&pub, o->camera_id, &cfg, &lv, &cf, &st, now);
  }

  if (o->raw && exit_code == 0) {
    const long long frame_bytes = (long long)o->width * o->height;
    if (fs.trailing > 0)
      fprintf(stderr,
              "vsn-edge: %s: the stream ends inside frame %lld (%zu of %lld bytes): kept the "
              "%lld whole frames; its size is not a multiple of %dx%d\n",
              o->raw, (long long)fs.index, fs.trailing, frame_bytes, (long long)fs.index, o->width,
              o->height);
    else if (!o->quiet)
      fprintf(stderr, "vsn-edge: %s: %lld frames; the stream size is a multiple of %dx%d\n", o->raw,
              (long long)fs.index, o->width, o->height);
  }
  st.state = VSN_EDGE_STATUS_T_STATE_STOPPED;
  status_send(&pub, o->camera_id, &cfg, &lv, &cf, &st, source_now_mono_us());
  if (!o->quiet)
    fprintf(stderr, "vsn-edge: %lld frames, %lld dropped, %lld errors, %lld reconnects\n",
            (long long)st.frames, (long long)st.dropped, (long long)(st.errors + st.output_errors),
            (long long)st.reconnects);
  /* Outputs that are files must be complete: a failed write is an exit 1. */
  if (st.saves_failed > 0) {
    fprintf(stderr, "vsn-edge: %lld frames could not be saved to %s\n", (long long)st.saves_failed,
            o->save_dir);
    exit_code = 1;
  }

done:
  if (cf_ok) config_close(&cf); /* before publish_close destroys the LCM instance */
  if (pub_ok) {
    /* Nothing partial: drop the CSV of a failed run. */
    if (exit_code != 0) publish_discard_csv(&pub);
    const int had_csv = pub.csv != NULL;
    const int to_file = pub.log_on;
    int cr = publish_close(&pub);
    if (cr != 0 && had_csv) {
      fprintf(stderr, "vsn-edge: %s: write failed: %s\n", o->csv, strerror(-cr));
      exit_code = 1;
    }
    /* A log (file://...?mode=w) must be complete: a failed write is exit 1. */
    if (pub.publish_errors > 0) {
      fprintf(stderr, "vsn-edge: %lld LCM messages could not be published%s\n",
              (long long)pub.publish_errors, to_file ? " (no log written)" : "");
      if (to_file) exit_code = 1;
    }
  }
  if (det_ok) blobs_release(&det);
  free(mask);
  free(seen);
  if (is_v4l2)
    v4l2src_close(&vs);
  else
    filesrc_close(&fs);
  return exit_code;
}
