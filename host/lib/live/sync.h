// Synchronization of hardware-triggered cameras: groups the frames of all
// cameras that belong to the same trigger.
//
// Every camera is triggered at the same fixed rate (period T). Its messages
// carry the driver's sequence number (exact within one camera, gaps for
// frames the driver lost) and the board's realtime clock (offset and drift
// from the other boards, jitter). The host's receive time is the one clock
// common to all cameras.
//
// 1. Anchor. A camera's first few messages (or the messages after a jump) are
//    held; its sequence offset seq0 comes from the median over them of
//    seq - (recv - h)/T, where h is the host receive time of trigger 0 as seen
//    in the recent messages of the cameras already anchored (the first camera
//    defines trigger 0). Board clock offsets of any size do not matter, only
//    receive-latency differences between cameras below T/2. (With boards
//    synchronized by PTP/NTP, AnchorClock::kBoard uses their clocks instead,
//    and latency does not matter.) The trigger index of a message is then
//    k = seq - seq0, exact.
// 2. Track. Each later message is checked against the camera's last one: the
//    sequence step must agree with the board-clock step within a tolerance
//    (a fraction of T). A few inconsistent messages in a row (sequence reset,
//    clock jump, edge restart) re-anchor the camera; a lone one is dropped.
// 3. Assemble. Frames wait in a reorder window (host time) keyed by k and are
//    handed out in increasing k when every camera that is streaming has
//    delivered, or when the window has passed. A message for a frame already
//    handed out is late; a second message for the same camera and frame is a
//    duplicate. Memory is bounded: the window, the anchor buffers and a hard
//    cap on frames held.
// 4. Estimate. A least-squares line t_realtime = a + b·k per camera (over the
//    consistent messages) gives each board's clock offset and drift relative
//    to the reference camera.
#pragma once

#include <cstdint>
#include <climits>
#include <deque>
#include <map>
#include <vector>

#include <Eigen/Core>

#include "host/lib/live/lcm_input.h"

namespace vsn {

// The clock that aligns cameras with each other when a camera is anchored.
enum class AnchorClock {
  kReceive,  // the host's receive time: any board clock offsets; latency differences < T/2
  kBoard,    // the boards' realtime clocks: boards synchronized (PTP/NTP) to well below T/2,
             // any latency differences
};

struct SyncOptions {
  AnchorClock anchor_clock = AnchorClock::kReceive;  // see AnchorClock
  int num_cameras = 0;                               // M; camera indices 0..M-1
  double frame_period_us = 0.0;  // T; 0 = estimate from the first camera's board clock
  double window_us =
      250000.0;             // a frame is handed out this long (host time) after its first message
  int anchor_messages = 8;  // messages of a camera used to anchor it
  double tolerance = 0.4;   // |Δseq - Δt/T| allowed, in frame periods (< 0.5)
  int reanchor_after = 3;   // consecutive inconsistent messages that re-anchor a camera
  double stale_us = 1.0e6;  // a camera silent this long is not waited for
  int max_pending_frames = 4096;  // hard cap on frames held (oldest handed out first)
};

// All cameras' blobs of one trigger.
struct SyncedFrame {
  int64_t trigger = 0;                           // trigger index k
  std::vector<uint8_t> present;                  // per camera: 1 when its message arrived
  std::vector<std::vector<Eigen::Vector2d>> uv;  // per camera: blob centroids, pixels
  int NumPresent() const;
};

// Per camera: what the synchronizer knows about its board.
struct CameraSyncState {
  bool anchored = false;
  int64_t seq0 = 0;           // trigger index = sequence - seq0
  int64_t messages = 0;       // accepted into frames
  int64_t duplicates = 0;     // same camera and trigger twice
  int64_t late = 0;           // arrived after its frame was handed out
  int64_t inconsistent = 0;   // sequence and clock steps disagreed (dropped)
  int64_t reanchors = 0;      // times the camera was anchored again
  int64_t dropped = 0;        // sequence gaps (frames the camera never sent)
  int64_t first_trigger = 0;  // first and last trigger index seen
  int64_t last_trigger = 0;
  int64_t last_recv_us = 0;
  double anchor_residual = 0.0;  // last anchoring: its median distance from a whole trigger,
                                 // frame periods (near 0.5 = marginal alignment)
  double clock_offset_us = 0.0;  // board clock minus the reference board's, at the same trigger
  double drift_ppm = 0.0;        // board clock rate relative to the reference board's
  bool clock_fit = false;        // offset and drift are estimated (>= 2 triggers)
};

struct SyncStats {
  int64_t frames = 0;            // frames handed out
  int64_t complete_frames = 0;   // ... with every camera present
  int64_t forced_flushes = 0;    // frames handed out early because of max_pending_frames
  int64_t held_max = 0;          // most frames held at once
  double frame_period_us = 0.0;  // T in use
  int reference_camera = -1;     // the camera that defined trigger 0
};

class FrameSync {
 public:
  explicit FrameSync(const SyncOptions& options);

  // Adds one validated message; frames that became ready are appended to *out
  // in increasing trigger order.
  void Add(const CameraFrame& frame, std::vector<SyncedFrame>* out);
  // Host time has advanced to now_us without messages (live input idle).
  void Advance(int64_t now_us, std::vector<SyncedFrame>* out);
  // End of input: anchors what can be anchored and hands out everything.
  void Flush(std::vector<SyncedFrame>* out);

  const SyncStats& stats() const { return stats_; }
  // Per-camera states with the clock offsets and drifts filled in.
  std::vector<CameraSyncState> Cameras() const;
  int frames_held() const { return static_cast<int>(pending_.size()); }

 private:
  struct Msg {
    int64_t seq, t_rt, recv;
    int64_t frames_dropped;
    std::vector<Eigen::Vector2d> uv;
  };
  struct ClockFit {  // least squares of t_rt against k, centred at the first point
    bool has_origin = false;
    int64_t k0 = 0;
    int64_t t0 = 0;
    double n = 0, sk = 0, st = 0, skk = 0, skt = 0;
    void Add(int64_t k, int64_t t);
    bool Line(double* a_at_k0, double* slope) const;
  };
  struct Cam {
    CameraSyncState state;
    std::vector<Msg> anchor_buf;       // held until anchored
    std::vector<Msg> suspect;          // consecutive inconsistent messages
    int64_t last_seq = 0, last_t = 0;  // last consistent message
    ClockFit fit;
    std::vector<int64_t> delivered;  // ring: trigger k at k mod size when delivered (duplicates)
  };
  struct Pending {
    int64_t first_recv = 0;
    SyncedFrame frame;
  };

  void EstimatePeriod(const std::vector<Msg>& msgs);
  bool Anchor(int c, bool force);
  void Place(int c, Msg&& m, int64_t k);
  void Emit(int64_t now_us, bool all, std::vector<SyncedFrame>* out);
  bool WaitingFor(const SyncedFrame& f, int64_t now_us) const;

  SyncOptions opt_;
  SyncStats stats_;
  std::vector<Cam> cams_;
  std::map<int64_t, Pending> pending_;
  int64_t emitted_upto_ = INT64_MIN;  // every trigger <= this was handed out
  int64_t now_us_ = 0;                // latest host time seen
  double T_ = 0.0;                    // frame period, µs
  bool has_h_ = false;                // h_ is known
  double h_ = 0.0;                    // host receive time of trigger 0, µs (the latest estimate)
  // Recent (k, recv) of anchored cameras: the host time of trigger k, for anchoring.
  std::deque<std::pair<int64_t, int64_t>> recent_;
  int64_t AnchorTime(const Msg& m) const {
    return opt_.anchor_clock == AnchorClock::kBoard ? m.t_rt : m.recv;
  }
};

}  // namespace vsn
