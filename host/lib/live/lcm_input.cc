#include "host/lib/live/lcm_input.h"

#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include <poll.h>
#include <time.h>
#include <unistd.h>

#include <lcm/lcm.h>

#include "host/lib/io/event_log.h"
#include "host/lib/util/io_util.h"

#include "proto/vsn_check.h"
#include "vsn/blob_list_t.hpp"
#include "vsn/edge_status_t.hpp"
#include "proto/vsn_channels.h"

namespace vsn {

namespace {
constexpr int kLcmQueueCapacity = 20000;  // messages queued per subscription (LCM's default: 30)
// A log's receive time this far from its neighbours' and from its board
// clock's line is bad. Messages of one log are milliseconds apart, and a
// board's clock minus the receive time varies by the network's jitter.
constexpr int64_t kLogTimeToleranceUs = 500000;
// A live message queued longer than this (or "received" in the future) had
// its wall-clock stamp cut by a clock step: it gets the time of handling.
constexpr int64_t kMaxQueueDelayUs = 2000000;

int64_t ClockUs(clockid_t id) {
  struct timespec ts;
  clock_gettime(id, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}
}  // namespace

int64_t LiveClockUs() {
  static const int64_t wall0 = ClockUs(CLOCK_REALTIME);
  static const int64_t mono0 = ClockUs(CLOCK_MONOTONIC);
  return wall0 + (ClockUs(CLOCK_MONOTONIC) - mono0);
}

int64_t LiveReceiveTime(int64_t lcm_recv_wall_us, int64_t wall_now_us, int64_t live_now_us) {
  const int64_t t = live_now_us - (wall_now_us - lcm_recv_wall_us);
  if (t > live_now_us || live_now_us - t > kMaxQueueDelayUs) return live_now_us;
  return t;
}

std::string LogDamageText(const InputStats& s) {
  if (s.log_bad_spans == 0) return "";
  return "corrupt log: " + std::to_string(s.log_skipped_bytes) + " bytes skipped at " +
         std::to_string(s.log_bad_spans) + (s.log_bad_spans == 1 ? " place" : " places");
}

const char* BadReasonName(BadReason reason) {
  switch (reason) {
    case BadReason::kStructure:
      return "malformed";
    case BadReason::kChannel:
      return "channel";
    case BadReason::kCameraId:
      return "camera id";
    case BadReason::kImageSize:
      return "image size";
    case BadReason::kCoordinates:
      return "coordinates";
    case BadReason::kReceiveTime:
      return "receive time";
    case BadReason::kField:
    default:
      return "field";
  }
}

int64_t InputStats::Bad() const {
  int64_t n = 0;
  for (int64_t b : bad) n += b;
  return n;
}

int ChannelCameraId(const std::string& channel, char* kind) {
  static const char kBlobs[] = VSN_CHANNEL_BLOBS_PREFIX;
  static const char kStatus[] = VSN_CHANNEL_STATUS_PREFIX;
  size_t prefix = 0;
  *kind = 0;
  if (channel.compare(0, sizeof(kBlobs) - 1, kBlobs) == 0) {
    *kind = 'B';
    prefix = sizeof(kBlobs) - 1;
  } else if (channel.compare(0, sizeof(kStatus) - 1, kStatus) == 0) {
    *kind = 'S';
    prefix = sizeof(kStatus) - 1;
  } else {
    return -1;
  }
  const size_t n = channel.size() - prefix;
  if (n < 1 || n > 5) return -1;
  int id = 0;
  for (size_t i = prefix; i < channel.size(); ++i) {
    if (channel[i] < '0' || channel[i] > '9') return -1;
    id = id * 10 + (channel[i] - '0');
  }
  // No leading zeros: "VSN_BLOBS_03" is not camera 3's channel.
  if (n > 1 && channel[prefix] == '0') return -1;
  return id <= 32767 ? id : -1;
}

namespace {

bool Fail(BadReason r, const std::string& text, BadReason* reason, std::string* why) {
  *reason = r;
  *why = text;
  return false;
}

bool Finite(float x) {
  return std::isfinite(x);
}

// Printable ASCII only, at most n characters: text from the network goes to
// a terminal (no escape sequences from an untrusted edge).
std::string Printable(const std::string& s, size_t n) {
  std::string out;
  for (size_t i = 0; i < s.size() && out.size() < n; ++i)
    out += (s[i] >= 0x20 && s[i] < 0x7f) ? s[i] : '?';
  return out;
}

}  // namespace

bool ParseBlobList(const std::string& channel, const void* data, int len, int64_t recv_us,
                   const std::vector<Camera>& cameras, CameraFrame* frame, BadReason* reason,
                   std::string* why) {
  char kind = 0;
  const int channel_id = ChannelCameraId(channel, &kind);
  if (kind != 'B' || channel_id < 0)
    return Fail(BadReason::kChannel, "not a VSN_BLOBS_<id> channel", reason, why);
  char err[128] = "";
  if (vsn_blob_list_check(data, len, err, sizeof(err)) != 0)
    return Fail(BadReason::kStructure, err, reason, why);
  blob_list_t msg;
  if (msg.decode(data, 0, len) != len)
    return Fail(BadReason::kStructure, "decode failed", reason, why);
  if (msg.camera_id < 0 || msg.camera_id >= static_cast<int>(cameras.size()))
    return Fail(BadReason::kCameraId,
                "camera id " + std::to_string(msg.camera_id) + " outside 0.." +
                    std::to_string(static_cast<int>(cameras.size()) - 1),
                reason, why);
  if (msg.camera_id != channel_id)
    return Fail(BadReason::kChannel,
                "camera id " + std::to_string(msg.camera_id) + " on camera " +
                    std::to_string(channel_id) + "'s channel",
                reason, why);
  const Camera& cam = cameras[msg.camera_id];
  if (cam.width > 0 && (msg.width != cam.width || msg.height != cam.height))
    return Fail(BadReason::kImageSize,
                "image " + std::to_string(msg.width) + "x" + std::to_string(msg.height) +
                    ", camera file says " + std::to_string(cam.width) + "x" +
                    std::to_string(cam.height),
                reason, why);
  if (msg.sequence < 0 || msg.t_realtime_us <= 0 || msg.frames_dropped < 0 || msg.num_blobs < 0 ||
      msg.num_blobs > blob_list_t::MAX_BLOBS || static_cast<int>(msg.blobs.size()) != msg.num_blobs)
    return Fail(BadReason::kField, "negative sequence, time, counter or blob count", reason, why);
  frame->camera = msg.camera_id;
  frame->sequence = msg.sequence;
  frame->t_realtime_us = msg.t_realtime_us;
  frame->t_mono_us = msg.t_mono_us;
  frame->recv_us = recv_us;
  frame->flags = msg.flags;
  frame->frames_dropped = msg.frames_dropped;
  frame->uv.clear();
  frame->uv.reserve(msg.blobs.size());
  for (size_t i = 0; i < msg.blobs.size(); ++i) {
    const blob_t& b = msg.blobs[i];
    if (!Finite(b.u) || !Finite(b.v) || !Finite(b.intensity) || !Finite(b.mxx) || !Finite(b.mxy) ||
        !Finite(b.myy))
      return Fail(BadReason::kCoordinates, "blob " + std::to_string(i) + " has a non-finite value",
                  reason, why);
    const Eigen::Vector2d uv(b.u, b.v);
    if (cam.width > 0 && !cam.InImage(uv))
      return Fail(BadReason::kCoordinates,
                  "blob " + std::to_string(i) + " at (" + std::to_string(b.u) + ", " +
                      std::to_string(b.v) + ") is outside the image",
                  reason, why);
    if (b.area < 0) return Fail(BadReason::kField, "negative blob area", reason, why);
    frame->uv.push_back(uv);
  }
  return true;
}

bool ParseEdgeStatus(const std::string& channel, const void* data, int len, int64_t recv_us,
                     int num_cameras, int* camera, EdgeStatus* status, BadReason* reason,
                     std::string* why) {
  char kind = 0;
  const int channel_id = ChannelCameraId(channel, &kind);
  if (kind != 'S' || channel_id < 0)
    return Fail(BadReason::kChannel, "not a VSN_STATUS_<id> channel", reason, why);
  char err[128] = "";
  if (vsn_edge_status_check(data, len, err, sizeof(err)) != 0)
    return Fail(BadReason::kStructure, err, reason, why);
  edge_status_t msg;
  if (msg.decode(data, 0, len) != len)
    return Fail(BadReason::kStructure, "decode failed", reason, why);
  if (msg.camera_id < 0 || msg.camera_id >= num_cameras)
    return Fail(BadReason::kCameraId,
                "camera id " + std::to_string(msg.camera_id) + " out of range", reason, why);
  if (msg.camera_id != channel_id)
    return Fail(BadReason::kChannel, "camera id differs from the channel's", reason, why);
  if (!std::isfinite(msg.fps) || msg.frames < 0 || msg.frames_dropped < 0 || msg.errors < 0)
    return Fail(BadReason::kField, "bad fps or counters", reason, why);
  *camera = msg.camera_id;
  status->seen = true;
  status->recv_us = recv_us;
  status->state = msg.state;
  status->fps = msg.fps;
  status->frames = msg.frames;
  status->frames_dropped = msg.frames_dropped;
  status->errors = msg.errors;
  status->message = Printable(msg.message, 200);
  status->source = Printable(msg.source, 200);
  status->version = Printable(msg.version, 100);
  status->width = msg.width;
  status->height = msg.height;
  status->threshold = msg.threshold;
  status->min_area = msg.min_area;
  status->max_area = msg.max_area;
  status->exposure_us = msg.exposure_us;
  status->gain = std::isfinite(msg.gain) ? msg.gain : 0.0;
  status->frame_rate = std::isfinite(msg.frame_rate) ? msg.frame_rate : 0.0;
  status->mask_state = msg.mask_state;
  status->saving_frames = msg.saving_frames != 0;
  status->config_sequence = msg.config_sequence;
  status->configs_applied = msg.configs_applied;
  status->configs_refused = msg.configs_refused;
  status->configs_malformed = msg.configs_malformed;
  status->refused_fields = msg.refused_fields;
  status->refused = Printable(msg.refused, 200);
  return true;
}

std::string LogUrl(const std::string& path) {
  std::string abs = path;
  if (abs.empty() || abs[0] != '/') {
    char cwd[PATH_MAX];
    if (getcwd(cwd, sizeof(cwd))) abs = std::string(cwd) + "/" + path;
  }
  return "file://" + abs + "?speed=0";
}

struct LcmInput::Impl {
  lcm_t* lcm = nullptr;
  lcm_subscription_t* sub = nullptr;
  AtomicFile log;  // the kept log
  bool logging = false;
  bool log_failed = false;
  int64_t log_events = 0;
  bool is_file = false;
  // A file:// URL's log, read one event ahead (the next receive time is a
  // neighbour of the current one's).
  EventLogReader reader;
  bool reading = false;
  bool primed = false;
  LogEvent cur, next;
  bool has_next = false;
  bool has_prev = false;
  int64_t prev_recv = 0;            // the last accepted receive time
  std::vector<int64_t> cam_offset;  // per camera: receive time - board clock, last accepted
  std::vector<uint8_t> cam_has_offset;
  std::string read_error;
};

LcmInput::LcmInput() : impl_(new Impl) {}

LcmInput::~LcmInput() {
  std::string ignored;
  Close(&ignored);
}

namespace {
void OnLcmMessage(const lcm_recv_buf_t* rbuf, const char* channel, void* user) {
  auto* handle = static_cast<std::function<void(const char*, const void*, int, int64_t)>*>(user);
  // LCM stamps with the wall clock; the same instant on the live clock.
  const int64_t t = LiveReceiveTime(rbuf->recv_utime, ClockUs(CLOCK_REALTIME), LiveClockUs());
  (*handle)(channel, rbuf->data, static_cast<int>(rbuf->data_size), t);
}
}  // namespace

bool LcmInput::Open(const LcmInputOptions& options, const std::vector<Camera>& cameras,
                    std::string* error) {
  cameras_ = cameras;
  status_.assign(cameras.size(), EdgeStatus{});
  impl_->is_file = options.url.compare(0, 7, "file://") == 0;
  if (!options.keep_log_path.empty()) {
    if (!impl_->log.Open(options.keep_log_path, error)) return false;
    impl_->logging = true;
  }
  if (impl_->is_file) {
    // A log is read here with our checked reader rather than through LCM's
    // file provider: LCM 1.3.1's provider stamps every message with the wall
    // clock at replay (the synchronization needs the log's receive times),
    // and its reader trusts the log's lengths. All that follows (validation,
    // recording, synchronization) is the same path.
    std::string path = options.url.substr(7);
    const size_t query = path.find('?');
    if (query != std::string::npos) path.resize(query);
    if (!impl_->reader.Open(path, error)) return false;
    impl_->reading = true;
    impl_->cam_offset.assign(cameras.size(), 0);
    impl_->cam_has_offset.assign(cameras.size(), 0);
    return true;
  }
  impl_->lcm = lcm_create(options.url.empty() ? nullptr : options.url.c_str());
  if (!impl_->lcm) {
    *error = "cannot open LCM URL '" + options.url + "'" +
             (impl_->is_file ? " (missing or unreadable log?)" : "");
    return false;
  }
  // The C callback gets a pointer to a member std::function that forwards to
  // Handle(); it lives as long as this object.
  handler_ = [this](const char* ch, const void* d, int n, int64_t t) { Handle(ch, d, n, t); };
  impl_->sub = lcm_subscribe(impl_->lcm, ".*", &OnLcmMessage, &handler_);
  if (!impl_->sub) {
    *error = "cannot subscribe on LCM URL '" + options.url + "'";
    return false;
  }
  // LCM queues at most 30 messages per subscription between its receive
  // thread and lcm_handle() and silently drops the rest: 32 cameras at
  // 100 Hz overrun that in one scheduling hiccup. 20000 messages (at most
  // ~28 MB of 1.4 kB datagrams) is a few seconds of the largest network.
  lcm_subscription_set_queue_capacity(impl_->sub, kLcmQueueCapacity);
  return true;
}

int LcmInput::Poll(int timeout_ms) {
  if (impl_->reading) {
    Impl& im = *impl_;
    int handled = 0;
    if (!im.primed) {
      im.has_next = im.reader.Next(&im.next);
      im.primed = true;
    }
    while (handled < 256 && im.has_next) {
      std::swap(im.cur, im.next);
      im.has_next = im.reader.Next(&im.next);
      Handle(im.cur.channel.c_str(), im.cur.data.data(), static_cast<int>(im.cur.data.size()),
             im.cur.timestamp_us);
      ++handled;
    }
    stats_.log_bad_spans = im.reader.stats().bad_spans;
    stats_.log_skipped_bytes = im.reader.stats().skipped_bytes;
    if (!im.has_next && !im.reader.error().empty()) im.read_error = im.reader.error();
    return handled > 0 ? 1 : -1;
  }
  if (!impl_->lcm) return -1;
  const int fd = lcm_get_fileno(impl_->lcm);
  if (fd < 0) return -1;
  struct pollfd pfd = {fd, POLLIN, 0};
  int handled = 0;
  for (;;) {
    const int r = poll(&pfd, 1, handled ? 0 : timeout_ms);
    if (r < 0 && errno == EINTR) return handled ? 1 : 0;
    if (r < 0) return -1;
    if (r == 0) return handled ? 1 : 0;
    if (lcm_handle(impl_->lcm) != 0) return -1;  // end of a log, or LCM failed
    // Bounded burst so the caller can refresh its display and check signals.
    if (++handled >= 256) return 1;
  }
}

bool LcmInput::LogTimeIsBad(int camera, int64_t recv_us, int64_t board_us) {
  Impl& im = *impl_;
  const auto off = [](int64_t a, int64_t b) {
    return a > b ? static_cast<uint64_t>(a) - static_cast<uint64_t>(b) >
                       static_cast<uint64_t>(kLogTimeToleranceUs)
                 : static_cast<uint64_t>(b) - static_cast<uint64_t>(a) >
                       static_cast<uint64_t>(kLogTimeToleranceUs);
  };
  const bool has_next = im.has_next;
  const int64_t next = im.next.timestamp_us;
  // Off its neighbours: off each one it has, while they agree with each other.
  const bool off_neighbours =
      (im.has_prev || has_next) && (!im.has_prev || off(recv_us, im.prev_recv)) &&
      (!has_next || off(recv_us, next)) && (!(im.has_prev && has_next) || !off(next, im.prev_recv));
  // Off its board clock: receive minus board time moved (no board clock: no evidence).
  bool off_board = true;
  if (camera >= 0 && camera < static_cast<int>(im.cam_has_offset.size()) &&
      im.cam_has_offset[camera])
    off_board = off(recv_us - board_us, im.cam_offset[camera]);
  if (off_neighbours && off_board) return true;
  im.has_prev = true;
  im.prev_recv = recv_us;
  if (camera >= 0 && camera < static_cast<int>(im.cam_has_offset.size()) && board_us > 0) {
    im.cam_offset[camera] = recv_us - board_us;
    im.cam_has_offset[camera] = 1;
  }
  return false;
}

void LcmInput::Handle(const char* channel, const void* data, int len, int64_t recv_us) {
  ++stats_.messages;
  if (!impl_->reading) last_recv_us_ = recv_us;
  const std::string ch(channel ? channel : "");
  if (impl_->logging && !impl_->log_failed) {
    if (!WriteLogEvent(impl_->log.file(), impl_->log_events++, recv_us, ch, data, len))
      impl_->log_failed = true;
  }
  char kind = 0;
  ChannelCameraId(ch, &kind);
  BadReason reason = BadReason::kStructure;
  std::string why;
  if (kind == 'B') {
    CameraFrame frame;
    if (ParseBlobList(ch, data, len, recv_us, cameras_, &frame, &reason, &why)) {
      if (impl_->reading) {
        if (LogTimeIsBad(frame.camera, recv_us, frame.t_realtime_us)) {
          ++stats_.bad[static_cast<int>(BadReason::kReceiveTime)];
          stats_.last_bad = Printable(ch, 40) + ": receive time " + std::to_string(recv_us) +
                            " us disagrees with the log's and the board clock's";
          return;
        }
        last_recv_us_ = recv_us;
      }
      ++stats_.blob_lists;
      if (on_frame) on_frame(frame);
      return;
    }
  } else if (kind == 'S') {
    int cam = -1;
    EdgeStatus st;
    if (ParseEdgeStatus(ch, data, len, recv_us, static_cast<int>(cameras_.size()), &cam, &st,
                        &reason, &why)) {
      if (impl_->reading) {
        if (LogTimeIsBad(-1, recv_us, 0)) {
          ++stats_.bad[static_cast<int>(BadReason::kReceiveTime)];
          stats_.last_bad = Printable(ch, 40) + ": receive time " + std::to_string(recv_us) +
                            " us disagrees with the log's";
          return;
        }
        last_recv_us_ = recv_us;
      }
      ++stats_.statuses;
      status_[cam] = st;
      if (on_status) on_status(cam, st);
      return;
    }
  } else {
    ++stats_.other_channels;
    return;
  }
  ++stats_.bad[static_cast<int>(reason)];
  stats_.last_bad = Printable(ch, 40) + ": " + why;
  const int id = ChannelCameraId(ch, &kind);
  if (kind == 'B' && reason == BadReason::kCameraId && id >= static_cast<int>(cameras_.size()))
    ++stats_.without_camera_file[id];
}

bool LcmInput::Close(std::string* error) {
  bool ok = true;
  if (impl_->lcm) {
    if (impl_->sub) lcm_unsubscribe(impl_->lcm, impl_->sub);
    lcm_destroy(impl_->lcm);
    impl_->lcm = nullptr;
    impl_->sub = nullptr;
  }
  if (impl_->reading) {
    impl_->reading = false;
    if (!impl_->read_error.empty()) {
      *error = impl_->read_error;
      ok = false;
    }
  }
  if (impl_->logging) {
    impl_->logging = false;
    if (impl_->log_failed) {
      const std::string path = impl_->log.path();
      impl_->log.Discard();
      *error = path + ": write failed (disk full?); no log kept";
      ok = false;
    } else if (!impl_->log.Commit(error)) {
      ok = false;
    }
  }
  return ok;
}

}  // namespace vsn
