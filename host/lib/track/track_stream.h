// The streaming side of `vsncal track`: validated blob lists (LcmInput's
// CameraFrame) -> trigger synchronization (FrameSync) -> Tracker -> one
// output frame per trigger, with the vsn.markers3d_t message and CSV rows.
// An adapter over FrameSync for a consumer that needs each frame as soon as
// it is complete (and its board time), without changing sync.h.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "host/lib/track/body_track.h"
#include "host/lib/track/calib_monitor.h"
#include "host/lib/live/lcm_input.h"
#include "host/lib/live/sync.h"
#include "host/lib/track/time_sync.h"
#include "host/lib/track/track.h"
#include "vsn/markers3d_t.hpp"
#include "vsn/rigid_body_t.hpp"

namespace vsn {

// What the synchronizer knew about an output frame.
struct TrackFrameInfo {
  int64_t t_realtime_us = 0;  // board realtime clock of the first camera present (0 = unknown)
  int64_t t_host_us = 0;      // host time when the frame was complete (receive time, µs)
  int num_cameras_present = 0;
  uint64_t cameras_present_mask = 0;  // bit i: camera i (0..63)
  bool cameras_missing = false;       // a usable camera's message is missing
};

struct TrackStreamOptions {
  SyncOptions sync;        // num_cameras is set from the cameras given
  TrackerOptions tracker;  // matching, triangulation and identities
  // Free-running cameras (`vsncal track --unsynchronized`): frames grouped by
  // common time (host/lib/track/time_sync.h; its window, stale time and period from
  // `sync`) instead of by trigger, every camera's rays moved to the slot's
  // time (Tracker::Process with dt); an output frame's trigger is the slot
  // index and its t_realtime_us the slot's time on the reference clock.
  bool unsynchronized = false;
  std::vector<CameraClock> clocks;  // per camera, with unsynchronized
};

class TrackStream {
 public:
  TrackStream(const std::vector<Camera>& cameras, const std::vector<Rigid3d>& cam_from_world,
              const std::vector<bool>& usable, const TrackStreamOptions& options);
  TrackStream(const TrackStream&) = delete;
  TrackStream& operator=(const TrackStream&) = delete;

  // Rigid bodies to find in every frame (host/lib/track/body_track.h); their poses
  // go to on_bodies after on_frame.
  void SetBodies(std::vector<RigidBody> bodies, const BodyTrackerOptions& options);

  // Calibration monitoring (host/lib/track/calib_monitor.h) of every frame, after
  // the tracker; calib: the calibration the cameras came from.
  CalibMonitor* EnableMonitor(const CalibrationResult& calib, const CalibMonitorOptions& options);

  // One validated message; the frames it completes are tracked and handed to
  // on_frame (in trigger order).
  void Add(const CameraFrame& frame);
  // Host time passed without messages (live input idle).
  void Advance(int64_t now_us);
  // End of input: everything held is handed out.
  void Flush();

  std::function<void(const TrackFrame&, const TrackFrameInfo&)> on_frame;
  std::function<void(const BodyFrame&, const TrackFrameInfo&)> on_bodies;

  const FrameSync& sync() const { return sync_; }
  const TimeSync& time_sync() const { return time_sync_; }
  bool unsynchronized() const { return unsynchronized_; }
  const Tracker& tracker() const { return tracker_; }
  const BodyTracker* body_tracker() const { return bodies_.get(); }
  CalibMonitor* monitor() const { return monitor_.get(); }

 private:
  // A frame's cameras present, missing and its host time (not its board time).
  TrackFrameInfo FrameInfo(const SyncedFrame& f, int64_t now_us) const;
  void Emit(int64_t now_us);
  void EmitTimed(int64_t now_us);
  void Track(const SyncedFrame& f, TrackFrameInfo* info, const std::vector<double>* dt);

  std::vector<bool> usable_;
  bool unsynchronized_ = false;
  FrameSync sync_;
  TimeSync time_sync_;
  std::vector<TimedFrame> timed_ready_;
  Tracker tracker_;
  std::vector<SyncedFrame> ready_;
  TrackFrame out_;
  std::unique_ptr<BodyTracker> bodies_;
  std::unique_ptr<CalibMonitor> monitor_;
  BodyFrame body_out_;
  // Per camera, the recent messages' (sequence, board realtime), a ring
  // indexed by sequence, to give an output frame its board time.
  static constexpr int kRing = 256;
  std::vector<std::vector<std::pair<int64_t, int64_t>>> recent_;
};

// The output frame as a vsn.markers3d_t (at most MAX_MARKERS markers, lowest
// ids first; FLAG_MARKER_OVERFLOW when more).
void ToMarkersMessage(const TrackFrame& frame, const TrackFrameInfo& info, markers3d_t* msg);

// The bodies of a frame as a vsn.rigid_body_t (at most MAX_BODIES, in list
// order; FLAG_BODY_OVERFLOW when more).
void ToBodiesMessage(const BodyFrame& frame, const std::vector<RigidBody>& bodies,
                     const TrackFrameInfo& info, rigid_body_t* msg);
// Bodies CSV: one row per body with a measured pose in the frame.
const char*
BodiesCsvHeader();  // "trigger,t_realtime_us,body,x,y,z,qw,qx,qy,qz,std_pos_mm,std_rot_deg,markers\n"
std::string BodiesCsvRows(const BodyFrame& frame, const std::vector<RigidBody>& bodies,
                          const TrackFrameInfo& info);

// CSV: one row per output marker.
const char* TrackCsvHeader();  // "trigger,t_realtime_us,id,x,y,z,rms_px,num_cameras,cameras\n"
std::string TrackCsvRows(const TrackFrame& frame, const TrackFrameInfo& info);

}  // namespace vsn
