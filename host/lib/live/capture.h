// The capture pipeline of `vsncal capture` and `vsncal calibrate --log`:
// LCM messages (lcm_input.h) -> synchronized frames (sync.h) -> a Dataset
// (blobs.csv rows, frame = trigger index counted from the first trigger) plus
// live progress: per camera the frames with the whole wand identified
// (wand_id.h) and a coverage grid of the image, per camera pair the frames
// where both saw the wand, and whether that is enough to calibrate.
//
// Live input and logs run through the same code (RunCapture); the only
// difference is that a live run also advances the reorder window with the
// wall clock while the network is quiet.
#pragma once

#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "host/lib/camera/camera.h"
#include "host/lib/dataset/dataset.h"
#include "host/lib/live/lcm_input.h"
#include "host/lib/live/sync.h"
#include "host/lib/calib/coverage.h"
#include "host/lib/calib/wand_id.h"

namespace vsn {

struct CaptureOptions {
  SyncOptions sync;            // num_cameras is set from the cameras given
  bool triangle = false;       // the frames are the floor triangle's (triangle.csv), not the wand's
  TriangleSpec triangle_spec;  // used to identify the triangle in triangle mode
  WandIdOptions wand_id;       // identification used for the progress counts
  int grid_cols = kCoverageGridCols;  // coverage grid per image (coverage.h)
  int grid_rows = kCoverageGridRows;
  int min_wand_frames = 200;  // a camera is ready with this many frames with the whole wand ...
  // ... and this fraction of its grid cells visited (walls and the floor can
  // hide much of an image: in paper8, camera 2, the paper's Cam3, reaches 31 %).
  double min_coverage = kMinCoverage;
  int min_triangle_frames = 10;  // triangle mode: a camera that identified it this often is done
  int min_pair_frames = 30;      // common wand frames that make a pair an edge of the vision graph
  // Free-running cameras (issue 22): no grouping by trigger; every camera's
  // frames kept with its own counter (from its first message) and board time
  // (t_realtime_us, seconds from the first message of the capture), written
  // as blobs.csv's t column. Pairs count frames within half a period on the
  // boards' clocks.
  bool unsynchronized = false;
};

struct CameraProgress {
  int64_t frames = 0;       // synchronized frames with a message of this camera
  int64_t blob_frames = 0;  // ... with at least one blob
  int64_t wand_frames = 0;  // ... with the whole wand (or triangle) identified
  std::vector<int> cells;   // grid_rows x grid_cols, row-major: identified markers per cell
  std::deque<Eigen::Vector2d> trail;  // the identified wand's centre in its last views (px),
                                      // oldest first, at most kTrailLength
  static constexpr size_t kTrailLength = 48;
  double Coverage() const;  // fraction of cells with at least one marker
};

struct CaptureStats {
  InputStats input;
  std::vector<EdgeStatus> edges;  // latest vsn.edge_status_t per camera
  SyncStats sync;
  std::vector<CameraSyncState> cameras;  // clocks, drops, duplicates, late, ...
  std::vector<CameraProgress> progress;
  Eigen::MatrixXi pair_frames;  // M x M: frames with the whole wand seen by both
  int64_t frames = 0;           // synchronized frames kept
  int64_t blobs = 0;            // blob rows kept
  int64_t wand_frames = 0;      // frames where at least two cameras saw the whole wand
  bool free_running = false;    // CaptureOptions::unsynchronized: frames counts camera-frames
};

// Whether the capture is enough to calibrate, and what is missing.
struct Readiness {
  bool ready = false;              // every camera ready and the vision graph connected
  std::vector<bool> camera_ready;  // per camera
  int graph_components = 0;        // connected components of the vision graph
  std::vector<std::string> hints;  // "cam 3: needs wand motion in its top-left, bottom", ...
};

class CapturePipeline {
 public:
  CapturePipeline(const std::vector<Camera>& cameras, const WandSpec& wand,
                  const CaptureOptions& options);

  void OnFrame(const CameraFrame& frame);  // one validated message
  void Advance(int64_t now_us);            // host time passed (live input)
  void Finish();                           // end of input: flush everything
  void UpdateClocks();                     // refresh stats().cameras (clocks, drops) now

  // Statistics so far (input counters are copied in by RunCapture).
  const CaptureStats& stats() const { return stats_; }
  CaptureStats* mutable_stats() { return &stats_; }
  Readiness Assess() const;

  // Cameras, wand and the kept frames: blobs (or, in triangle mode,
  // triangle_blobs with has_triangle) with frame numbers from 0.
  void BuildDataset(Dataset* out) const;

 private:
  void Consume();
  void OnFreeRunningFrame(const CameraFrame& frame);
  // Progress of camera c's view: counts, coverage, trail; true when the
  // whole wand (triangle) is in it.
  bool ViewProgress(int c, const std::vector<Eigen::Vector2d>& uv);

  struct FreeCamera {  // free-running mode, per camera
    bool started = false;
    int64_t seq0 = 0, last_seq = 0;    // first and last sequence kept
    int64_t t0_us = 0, last_t_us = 0;  // their board times
    double period_s = 0;               // mean frame period of its board clock so far
    double last_wand_t = -1e300;       // its last view with the whole wand (s, capture time)
    int64_t messages = 0, repeats = 0, dropped = 0;
  };

  std::vector<Camera> cameras_;
  WandSpec wand_;
  CaptureOptions opt_;
  FrameSync sync_;
  CaptureStats stats_;
  std::vector<SyncedFrame> ready_;
  std::vector<BlobObservation> blobs_;  // frame = raw trigger index (free-running: own counter)
  std::vector<FreeCamera> free_;
  int64_t t_origin_us_ = 0;  // free-running: board time of the capture's first message
  bool have_origin_ = false;
};

struct CaptureRun {
  std::string url;                          // LCM URL; LogUrl(path) for a log
  bool live = true;                         // false: a log (ends at its end, its own time only)
  std::string keep_log_path;                // record every message received there ("" = no)
  double duration_s = 0.0;                  // stop after this long (0 = at the end or on stop)
  const std::atomic<bool>* stop = nullptr;  // set (e.g. by SIGINT) to stop cleanly
  double refresh_s = 0.25;                  // on_refresh period (wall clock)
  std::function<void(const CapturePipeline&)> on_refresh;  // live display
};

// Runs the input into the pipeline until the end of the log, the duration,
// or *stop; then flushes it. False (with *error) when the input cannot be
// opened or the kept log cannot be written.
bool RunCapture(const CaptureRun& run, const std::vector<Camera>& cameras,
                CapturePipeline* pipeline, std::string* error);

// An LCM log (lcm-logger format, e.g. kept by `vsncal capture`) into a Dataset
// with the cameras and wand given: what `vsncal calibrate --log` calls. False
// when the log cannot be read or holds no valid vsn.blob_list_t.
bool DatasetFromLog(const std::string& log_path, const std::vector<Camera>& cameras,
                    const WandSpec& wand, Dataset* out, CaptureStats* stats, std::string* error);
bool DatasetFromLog(const std::string& log_path, const std::vector<Camera>& cameras,
                    const WandSpec& wand, const CaptureOptions& options, Dataset* out,
                    CaptureStats* stats, std::string* error);

// The terminal display: per camera frames, wand frames and the coverage grid,
// the pair counts, the synchronization and input counters, and the verdict.
std::string RenderProgress(const CaptureStats& stats, const Readiness& readiness,
                           const CaptureOptions& options);
// "cam6, cam7": the cameras that publish without a camera file ("" = none).
std::string CamerasWithoutFile(const InputStats& input);
// One line for logs and --quiet runs' end: frames, wand frames, drops, bad
// messages, the cameras publishing without a camera file.
std::string SummaryLine(const CaptureStats& stats);

}  // namespace vsn
