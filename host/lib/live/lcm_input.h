// LCM input of the host: the edges' vsn.blob_list_t (VSN_BLOBS_<id>) and
// vsn.edge_status_t (VSN_STATUS_<id>) messages from any LCM URL. A live
// network ("udpm://239.255.76.67:7667?ttl=0") and a recorded log
// ("file:///path/run.lcmlog?speed=0", the URL of LCM's file provider) go
// through the same code path, so `vsncal capture` and `vsncal calibrate
// --log` see the same messages. (A file:// URL is read with our own checked
// event-log reader, event_log.h, instead of LCM's file provider, whose 1.3.1
// version replaces the log's receive times by the wall clock at replay and
// trusts the log's lengths.)
//
// Receive times: live, the host's monotonic clock (LiveClockUs: immune to
// steps of the wall clock); in a log, the log's times, where one that
// disagrees both with its neighbours in the log and with its camera's board
// clock is a bad message (BadReason::kReceiveTime) and skipped.
//
// Every message is validated before it is decoded (proto/vsn_check.h: the
// fingerprint, counts against the payload) and after (camera id in range and
// equal to the channel's, image size equal to the camera file's, finite
// coordinates inside the image, sane counters). A bad message is counted
// under its reason and skipped; nothing that arrives can crash the host.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "host/lib/camera/camera.h"

namespace vsn {

// One camera's blobs of one frame, validated. Plain data; owns its blobs.
struct CameraFrame {
  int camera = 0;              // camera index (= camera_id of the message), 0..M-1
  int64_t sequence = 0;        // the driver's frame sequence number
  int64_t t_realtime_us = 0;   // the board's realtime clock at capture (µs since the epoch)
  int64_t t_mono_us = 0;       // the board's monotonic clock at capture (µs)
  int64_t recv_us = 0;         // host receive time (µs since the epoch; the log's time for logs)
  int32_t flags = 0;           // vsn.blob_list_t FLAG_* bits
  int32_t frames_dropped = 0;  // frames the driver lost just before this one
  std::vector<Eigen::Vector2d> uv;  // blob centroids, pixels
};

// Latest health report of one edge (vsn.edge_status_t, validated).
struct EdgeStatus {
  bool seen = false;
  int64_t recv_us = 0;
  int state = 0;  // vsn.edge_status_t STATE_*
  double fps = 0.0;
  int64_t frames = 0;
  int64_t frames_dropped = 0;
  int64_t errors = 0;
  std::string message;  // the edge's last error or event
  // What the edge reports of itself (for `vsncal cameras`): its source and
  // the settings in force, and the host's configs it handled.
  std::string source, version;
  int width = 0, height = 0;       // pixels
  int threshold = 0;               // DN (8-bit)
  int min_area = 0, max_area = 0;  // pixels (max 0 = no limit)
  int exposure_us = 0;             // 0 = driver default
  double gain = 0.0;               // 0 = driver default
  double frame_rate = 0.0;         // 0 = driver default / as fast as possible
  int mask_state = 0;              // vsn.edge_status_t MASK_*
  bool saving_frames = false;
  int64_t config_sequence = 0;  // the last config handled (0 = none)
  int configs_applied = 0, configs_refused = 0, configs_malformed = 0;
  int refused_fields = 0;  // vsn.edge_config_t FIELD_* refused in the last config
  std::string refused;     // why
};

// Why a message was rejected.
enum class BadReason {
  kStructure,    // failed vsn_*_check: wrong fingerprint, truncated, counts larger than the payload
  kChannel,      // VSN_BLOBS_/VSN_STATUS_ channel with a malformed id, or id != the message's
  kCameraId,     // camera id outside 0..M-1 (the cameras given)
  kImageSize,    // width/height differ from the camera file's
  kCoordinates,  // a non-finite value or a centroid outside the image
  kField,        // another field out of range (negative sequence, counters, time)
  kReceiveTime,  // a log's receive time off its neighbours' and its board clock's
};
constexpr int kNumBadReasons = 7;
const char* BadReasonName(BadReason reason);

struct InputStats {
  int64_t messages = 0;              // everything received on any channel
  int64_t blob_lists = 0;            // valid vsn.blob_list_t
  int64_t statuses = 0;              // valid vsn.edge_status_t
  int64_t other_channels = 0;        // messages on channels that are not ours (ignored)
  int64_t bad[kNumBadReasons] = {};  // rejected messages, indexed by BadReason
  std::string last_bad;              // the last rejection, "CHANNEL: reason"
  int64_t log_bad_spans = 0;         // a log's places with broken framing (skipped)
  int64_t log_skipped_bytes = 0;     // ... and the bytes skipped there
  // Cameras that publish blobs (VSN_BLOBS_<id>, id >= the cameras given)
  // without a camera file: id -> messages (all counted as bad kCameraId too).
  std::map<int, int64_t> without_camera_file;

  int64_t Bad() const;
  int64_t Bad(BadReason r) const { return bad[static_cast<int>(r)]; }
};

// Validation and decoding of one message (no LCM involved; used by LcmInput
// and by the tests). Returns true and fills *frame for a valid blob list; on a
// bad message returns false with *reason and a one-line *why.
bool ParseBlobList(const std::string& channel, const void* data, int len, int64_t recv_us,
                   const std::vector<Camera>& cameras, CameraFrame* frame, BadReason* reason,
                   std::string* why);
bool ParseEdgeStatus(const std::string& channel, const void* data, int len, int64_t recv_us,
                     int num_cameras, int* camera, EdgeStatus* status, BadReason* reason,
                     std::string* why);

// The id in "VSN_BLOBS_12" / "VSN_STATUS_12": 12, or -1 for a malformed id.
// *kind is 'B' (blobs), 'S' (status) or 0 (not one of our channels).
int ChannelCameraId(const std::string& channel, char* kind);

struct LcmInputOptions {
  std::string url;            // LCM URL; "" = LCM's default (LCM_DEFAULT_URL or udpm)
  std::string keep_log_path;  // when set, every message received is recorded there (lcm-logger
                              // format; through AtomicFile, renamed into place at Close)
};

// Subscribes to every channel of an LCM URL and hands out validated frames.
// Single-threaded: call Poll() in a loop.
class LcmInput {
 public:
  LcmInput();
  ~LcmInput();
  LcmInput(const LcmInput&) = delete;
  LcmInput& operator=(const LcmInput&) = delete;

  bool Open(const LcmInputOptions& options, const std::vector<Camera>& cameras, std::string* error);
  // Waits at most timeout_ms for messages and handles those that arrived.
  // Returns 1 when messages were handled, 0 on timeout, -1 at the end of a log
  // (or when LCM fails).
  int Poll(int timeout_ms);
  // Closes LCM and the kept log (renamed into place). False on a write error.
  bool Close(std::string* error);

  std::function<void(const CameraFrame&)> on_frame;       // each valid blob list
  std::function<void(int, const EdgeStatus&)> on_status;  // each valid status (camera, status)

  const InputStats& stats() const { return stats_; }
  const std::vector<EdgeStatus>& statuses() const { return status_; }
  // The receive time of the last message (µs), 0 before the first.
  int64_t last_recv_us() const { return last_recv_us_; }

 private:
  struct Impl;
  void Handle(const char* channel, const void* data, int len, int64_t recv_us);
  // A log's receive time off its neighbours and its board clock (then not
  // remembered as a neighbour); camera -1 for messages without a board clock.
  bool LogTimeIsBad(int camera, int64_t recv_us, int64_t board_us);

  std::unique_ptr<Impl> impl_;
  // Target of LCM's C callback (forwards to Handle()); lives as long as this.
  std::function<void(const char*, const void*, int, int64_t)> handler_;
  std::vector<Camera> cameras_;
  InputStats stats_;
  std::vector<EdgeStatus> status_;
  int64_t last_recv_us_ = 0;
};

// "corrupt log: N bytes skipped at K places" ("" when the log was clean).
std::string LogDamageText(const InputStats& stats);

// The live receive clock: µs, the wall clock at the first call advanced by
// CLOCK_MONOTONIC since (so "since the epoch" near enough for a log, and
// never stepped by NTP or an operator).
int64_t LiveClockUs();
// A live message's receive time on that clock: LCM stamps it with the wall
// clock (lcm_recv_wall_us) when it arrives; it is handled at wall_now_us =
// live_now_us. A stamp in the future or older than 2 s (the wall clock was
// stepped in between) gives live_now_us.
int64_t LiveReceiveTime(int64_t lcm_recv_wall_us, int64_t wall_now_us, int64_t live_now_us);

// "file:///abs/path.lcmlog?speed=0" for a log path (relative paths are made
// absolute): replay as fast as possible, in the log's order, with the log's
// timestamps as receive times.
std::string LogUrl(const std::string& path);

}  // namespace vsn
