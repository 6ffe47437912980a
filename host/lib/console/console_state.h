// The live page's state snapshots (one line of JSON each, what
// console_server.h publishes): capture's progress from the pipeline's own
// counters (CaptureStats, Readiness: the same figures and hints as the
// terminal display), and tracking's cameras, markers, bodies, rate and
// latency. Built on the capture or track thread, a few times a second.
#pragma once

#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "host/lib/track/body_track.h"
#include "host/lib/camera/camera.h"
#include "host/lib/track/calib_monitor.h"
#include "host/lib/live/capture.h"
#include "host/lib/console/console_config.h"
#include "host/lib/geometry/geometry.h"
#include "host/lib/live/sync.h"
#include "host/lib/track/track.h"
#include "host/lib/track/track_stream.h"

namespace vsn {

struct CaptureConsoleInfo {
  bool live = true;         // live input (false: a log)
  bool auto_stop = false;   // capture stops by itself when ready
  bool finished = false;    // capture has ended (the last snapshot)
  std::string output_dir;   // the dataset folder
  std::string end_message;  // when finished: "wrote DIR: ..." or what went wrong
  std::string next;         // when finished: the command that calibrates it
  // capture --calibrate, once finished: "calibrating" while it runs, then
  // "done" (verdict, report: the report's path on the server, "" if none)
  // or "failed" (verdict: why).
  std::string calibration;
  std::string calibration_verdict;  // "good (8 of 8 cameras pass)", or what went wrong
  std::vector<std::string> calibration_problems;
  std::string report;                   // "/report" once served
  bool settable = false;                // POST /config sends camera settings (a live capture)
  std::vector<SentEdgeConfig> configs;  // sent from the page, oldest first
};

// {"mode":"capture", "ready":..., "cameras":[{cells, trail, counts, clock}],
//  "pairs":[[i,j,n],...], "hints":[...], ...}; per camera "edge" (its
// vsn.edge_status_t: state, the settings in force) once heard, and "configs":
// the configs sent from the page with per camera their outcome (edge_config.h
// OutcomeOf: pending, applied, refused with the edge's reason, superseded).
std::string CaptureStateJson(const std::vector<Camera>& cameras, const CaptureStats& stats,
                             const Readiness& readiness, const CaptureOptions& options,
                             const CaptureConsoleInfo& info);

// Tracking's state: the calibrated cameras (centre and viewing direction),
// the latest frame's markers and bodies, per camera its share of the recent
// frames and its sync counters, the output rate and the host latency.
class TrackConsoleState {
 public:
  TrackConsoleState(const std::vector<Camera>& cameras, const std::vector<Rigid3d>& cam_from_world,
                    const std::vector<bool>& usable, std::vector<std::string> body_names,
                    bool live);

  // One output frame; now_us: the host clock (LiveClockUs) when it is out.
  void OnFrame(const TrackFrame& frame, const TrackFrameInfo& info, int64_t now_us);
  void OnBodies(const BodyFrame& frame);
  // True at most once per period_s of host time (then the snapshot is due).
  bool Due(int64_t now_us, double period_s);

  // {"mode":"track", "cameras":[...], "markers":[...], "bodies":[...], ...};
  // the latency figures are of the frames since the previous call.
  // calib: the calibration monitor's per-camera status (calib_monitor.h),
  // null when monitoring is off.
  std::string Json(const std::vector<CameraSyncState>& sync, bool finished,
                   const std::vector<CameraCalibStatus>* calib = nullptr);

 private:
  struct Cam {
    bool usable = false;
    Eigen::Vector3d centre, axis;  // world frame
    int width = 0, height = 0;
  };
  std::vector<Cam> cams_;
  std::vector<std::string> body_names_;
  bool live_ = true;
  int64_t frames_ = 0, markers_total_ = 0;
  int64_t last_due_us_ = 0;
  TrackFrame last_;
  TrackFrameInfo last_info_;
  BodyFrame bodies_;
  std::deque<std::pair<int64_t, uint64_t>> recent_;  // (host time, cameras present) of ~1 s
  double latency_sum_us_ = 0, latency_max_us_ = 0;
  int64_t latency_n_ = 0;
};

}  // namespace vsn
