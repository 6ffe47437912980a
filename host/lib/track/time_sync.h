// Grouping of free-running (unsynchronized) cameras' frames by time, for
// `vsncal track --unsynchronized` (issue 22): the counterpart of FrameSync
// (host/lib/live/sync.h) for cameras without a common trigger.
//
// Each camera's board time t (t_realtime_us) is mapped to the common time,
// the reference camera's clock, by the calibration's clock model
// (calibration.yaml's time_offset_s and time_rate_ppm):
//   t_common = t + offset + rate * (t + offset - t0),
// t0 the first message's t + offset (the calibration keeps no time origin,
// so a rate is applied from the start of tracking). The common time is cut
// into slots one frame period P apart, slot k at t_origin + k P (t_origin
// the first message's common time); a camera's frame goes to its nearest
// slot, with dt = (t_common - slot time) / P in [-0.5, 0.5]. Two frames of
// one camera in one slot: the nearer is kept. A slot is handed out, in
// increasing k, when every camera heard within stale_us has a frame in it or
// a later one, or window_us of host time after its first frame; a frame for
// a slot already handed out is late (dropped).
#pragma once

#include <cstdint>
#include <climits>
#include <map>
#include <vector>

#include "host/lib/live/lcm_input.h"
#include "host/lib/live/sync.h"

namespace vsn {

struct CameraClock {
  double offset_s = 0;  // t_common = t + offset + rate (t + offset - t0)
  double rate = 0;      // fraction (calibration.yaml's time_rate_ppm * 1e-6)
};

struct TimeSyncOptions {
  std::vector<CameraClock> clocks;  // per camera (missing: offset 0, rate 0)
  int num_cameras = 0;              // camera indices 0..M-1
  double frame_period_us = 0.0;     // P; 0 = the median board-clock step of the first camera
  double window_us = 250000.0;      // a slot is handed out this long after its first frame
  double stale_us = 1.0e6;          // a camera silent this long is not waited for
  int period_messages = 8;          // messages of one camera that give P (when not given)
  int max_pending_slots = 4096;     // hard cap on slots held (oldest handed out first)
};

// One slot: the cameras' frames nearest to its time.
struct TimedFrame {
  SyncedFrame frame;        // trigger = the slot index k
  std::vector<double> dt;   // per camera: its frame's time minus the slot's, in periods
  int64_t t_common_us = 0;  // the slot's time on the reference camera's board clock
};

struct TimeSyncStats {
  int64_t slots = 0;       // handed out
  int64_t messages = 0;    // placed in a slot
  int64_t late = 0;        // for a slot already handed out
  int64_t collisions = 0;  // a second frame of one camera in a slot (the farther dropped)
  double frame_period_us = 0.0;
};

class TimeSync {
 public:
  explicit TimeSync(const TimeSyncOptions& options);

  void Add(const CameraFrame& frame, std::vector<TimedFrame>* out);
  void Advance(int64_t now_us, std::vector<TimedFrame>* out);
  void Flush(std::vector<TimedFrame>* out);

  const TimeSyncStats& stats() const { return stats_; }
  double CommonTimeUs(int camera, int64_t t_realtime_us) const;

 private:
  struct Pending {
    int64_t first_recv = 0;
    TimedFrame slot;
  };
  void Place(const CameraFrame& frame);
  // The frame period from board-clock steps per frame (their median), and the
  // held frames placed with it.
  void AdoptPeriod(const std::vector<double>& steps);
  void Emit(int64_t now_us, bool all, std::vector<TimedFrame>* out);
  bool Ready(int64_t k, const Pending& p, int64_t now_us) const;

  TimeSyncOptions opt_;
  TimeSyncStats stats_;
  double P_ = 0.0;  // frame period, µs (0 until known)
  bool has_origin_ = false;
  double t0_us_ = 0;               // the first message's t + offset (rates apply from it)
  double origin_us_ = 0.0;         // slot 0's common time
  std::vector<CameraFrame> held_;  // until P is known
  std::map<int64_t, Pending> pending_;
  int64_t emitted_upto_ = INT64_MIN;
  std::vector<int64_t> last_recv_;  // per camera (0 = never)
  std::vector<int64_t> last_slot_;  // per camera: the latest slot it delivered to
};

}  // namespace vsn
