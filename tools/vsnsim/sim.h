// vsnsim: the headless virtual VSN platform. A Scene (cameras, occluders,
// wand, floor triangle, wand motion, imperfections) is simulated into the
// interchange Dataset plus ground truth; the same result can be written as an
// LCM log, rendered into IR frames or published live.
//
// Determinism: every random draw comes from a counter-based generator keyed by
// (scene.seed, stream, frame, camera, ...), so a seed gives the same output
// whatever the order of evaluation, and a part (one camera, one frame) can be
// recomputed alone (the LCM writer recomputes timings, the renderer blobs).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "host/lib/camera/camera.h"
#include "host/lib/dataset/dataset.h"
#include "host/lib/geometry/geometry.h"

namespace vsn {
namespace sim {

struct SimCamera {
  std::string name;        // "cam0", "Cam1", ... (free text, for reports)
  Camera camera;           // model, resolution, intrinsics (host/lib/camera/camera.h)
  Rigid3d cam_from_world;  // x_cam = R x_world + t
};

// Axis-aligned box that blocks lines of sight (walls are thin boxes). Metres.
struct Box {
  Eigen::Vector3d min = Eigen::Vector3d::Zero();
  Eigen::Vector3d max = Eigen::Vector3d::Zero();
};

struct Imperfections {
  double pixel_noise = 0;    // sigma of the Gaussian centroid noise, px (per axis)
  double spurious_rate = 0;  // expected spurious blobs (reflections) per camera-frame (Poisson)
  double drop_rate = 0;      // probability that one marker observation is lost
  double merge_distance_px =
      0;  // markers projecting closer than this merge into one blob (0 = off)
  std::vector<double> clock_offset_s;  // per camera offset of its realtime clock, s (empty = 0)
  double jitter_s = 0;                 // sigma of the per-frame timestamp jitter, s
  double frame_drop_rate = 0;          // probability that a camera loses a whole frame
  // Transport only (the LCM log and live publishing; the dataset is unchanged):
  double duplicate_rate = 0;  // probability that a blob message is received twice
  double reorder_rate = 0;    // probability that a blob message arrives after the next trigger's
  // Added for real-recording-like data (issue 14):
  double misplaced_rate = 0;    // probability that a wand marker's blob is misplaced by 5-50 px
                                // (label -3; it stays a blob)
  double intrinsics_error = 0;  // the dataset's fx, fy are the true ones times (1 +- this), sign
                                // random per camera; the simulation uses the true ones
  // The pixel noise and the drops drawn from this seed instead of the
  // scene's (0: the scene's): the same cameras, wand path and blobs' true
  // pixels with fresh noise, for Monte Carlo runs of one scene.
  uint64_t noise_seed = 0;
  // Free-running cameras (issue 22; Scene::free_running): per camera its
  // first frame's true time (s, in [0, 1/fps)) and its clock's rate error
  // (ppm). Empty = 0. With free_running, clock_offset_s is the offset of the
  // board clock the dataset's t column reads: t = (1 + rate) * time + offset.
  std::vector<double> phase_s;
  std::vector<double> rate_ppm;
};

// A camera that moves during a run (issue 18): a bump (at `trigger` the pose
// turns by deg about an axis across the optical axis and the camera moves by
// mm, both directions drawn from the seed and the camera) or a slow drift
// (deg_per_min about such an axis, from trigger 0). In the camera frame:
// R' = exp(w) R, t' = exp(w) t + v.
struct CameraMotion {
  int camera = 0;
  int64_t trigger = 0;  // bump: from this trigger on
  double deg = 0, mm = 0;
  double deg_per_min = 0;  // drift (0 = a bump)
};

struct Scene {
  std::string name;
  std::vector<SimCamera> cameras;
  std::vector<Box> occluders;
  WandSpec wand;
  bool has_triangle = false;
  TriangleSpec triangle;                                 // rows E, F, G, D, world metres
  Eigen::Vector3d volume_min = Eigen::Vector3d::Zero();  // the wand's centre stays inside, metres
  Eigen::Vector3d volume_max = Eigen::Vector3d::Zero();
  int num_frames = 0;  // wand frames (triggers 0..num_frames-1)
  double fps = 100;    // trigger rate, Hz
  Imperfections imperfections;
  uint64_t seed = 1;
  // Added fields (beyond the list):
  int triangle_frames = 5;   // static frames of the floor triangle (triangle.csv frames 0..n-1)
  double max_range_m = 0;    // markers farther than this from a camera are not seen (0 = off)
  double min_range_m = 0.2;  // markers closer than this are not seen (they would blind it)
  double marker_radius_m = 0.0125;  // retro-reflective sphere radius, for blob size and rendering
  double wand_speed = 1.0;          // scale of the motion's frequencies (1 = about 1 m/s)
  int max_blobs = 40;               // blob cap per camera-frame (<= vsn.blob_list_t.MAX_BLOBS)
  int64_t epoch_us = 1767225600000000;  // realtime of trigger 0 (2026-01-01T00:00:00Z), us
  // Explicit wand positions (markers A, B[, C] in world metres) per frame;
  // when non-empty it replaces the motion and num_frames == wand_path.size().
  std::vector<std::vector<Eigen::Vector3d>> wand_path;
  int num_points = 0;  // unpaired background points seen by >= 2 cameras (points.csv)
  // Issue 22: no common trigger. Camera c's frame j is taken at true time
  // phase_c + j / (fps (1 + rate_c)) (its own counter j from 0; frames while
  // the time is below num_frames / fps) and stamped with its board clock
  // (1 + rate_c) time + offset_c (+ jitter). The dataset gets the t column.
  // Not with wand_path, the LCM log, live output or rendering.
  bool free_running = false;
  bool write_time = false;  // triggered cameras too: blobs.csv's t = frame / fps + clock offset
  std::vector<CameraMotion> camera_motions;  // bumps and drifts (vsnsim --bump, --drift)
};

// Camera c's true pose at a trigger (its cam_from_world moved by the scene's
// camera_motions up to then).
Rigid3d CameraPoseAt(const Scene& scene, int camera, int64_t trigger);
// Parses --bump CAM:TRIGGER:DEG:MM or --drift CAM:DEG_PER_MIN into a motion.
bool ParseCameraMotion(const std::string& text, bool drift, CameraMotion* out, std::string* error);
// CSV of the moved cameras' true poses (trigger,camera,qw,qx,qy,qz,tx,ty,tz,
// cam_from_world): every camera at trigger 0, a bumped one at its bump, a
// drifting one every second and at the last trigger. Written atomically.
bool WriteCameraPoses(const std::string& path, const Scene& scene, int64_t num_frames,
                      std::string* error);

// Built-in scenes. `spec` is a preset name optionally followed by options:
//   "paper8"                                the paper's 8 cameras (README)
//   "ring:cameras=6,frames=2000,radius=5"   M cameras on a circle looking in
//   "chain:cameras=6"                       a corridor, only neighbours overlap
//   "random:cameras=16"                     M cameras at random around a volume
//   "sparse"                                an easyWand-like wind-tunnel recording:
//                                           4 cameras, 100 frames, few common ones
//   "annex"                                 ring of 12 + a camera linked to one
//                                           ring camera only, by far frames
// Options common to all: frames=N, fps=F, seed=S, noise=PX, spurious=R,
// drop=P, merge=PX, jitter=S, frame_drop=P, clock_offset=S (random offsets
// uniform in +-S per camera), triangle=0|1, walls=0|1 (paper8), points=N,
// misplaced=P, intrinsics_error=F (README "### Presets").
// On error returns false with a message naming the option.
bool PresetScene(const std::string& spec, Scene* scene, std::string* error);

// Reads a scene file (YAML or JSON, OpenCV FileStorage; format in README
// "## vsnsim (simulator)"). Errors name the file and the key.
bool LoadScene(const std::string& path, Scene* scene, std::string* error);

// Checks a scene for consistency (called by Simulate and LoadScene).
bool ValidateScene(const Scene& scene, std::string* error);

struct Truth {
  std::vector<Rigid3d> cam_from_world;
  std::vector<int64_t> wand_frames;                        // frames with a wand (all triggers)
  std::vector<std::vector<Eigen::Vector3d>> wand_markers;  // per frame, A,B,(C) world coordinates
  struct LabelledBlob {
    int64_t frame;
    int camera;
    int marker;  // 0..2 wand, -1 spurious, -2 merged wand markers, -3 misplaced wand marker,
                 // 100+k triangle marker k
    Eigen::Vector2d uv;       // as observed (noise, float rounding)
    Eigen::Vector2d uv_true;  // noise-free position (merged: mean of the merged markers;
                              // misplaced: where the blob was moved to)
    double radius_px = 0;     // apparent marker radius (blob size in LCM messages and renders)
  };
  std::vector<LabelledBlob> blobs;           // wand capture (matches dataset.blobs one to one)
  std::vector<LabelledBlob> triangle_blobs;  // triangle capture (matches dataset.triangle_blobs)
  struct CameraFrame {
    int64_t frame;
    int camera;
  };
  std::vector<CameraFrame> dropped_frames;   // camera-frames lost (no message, no blobs)
  std::vector<CameraFrame> overflow_frames;  // camera-frames capped at max_blobs
  std::vector<Camera> cameras;               // the true intrinsics (the dataset's may be off)
  std::vector<Eigen::Vector3d> points;       // unpaired point i (dataset.points id i), world m
  // Per camera its clock and first frame (free_running / write_time scenes;
  // empty otherwise): board time = (1 + rate) * true time + offset_s, frame
  // 0 at true time phase_s. truth/clocks.csv: camera,offset_s,rate_ppm,phase_s.
  struct Clock {
    double offset_s = 0;
    double rate = 0;  // fraction (1e-6 = 1 ppm)
    double phase_s = 0;
  };
  std::vector<Clock> clocks;
};

struct SimResult {
  Dataset dataset;
  Truth truth;
};

// Simulates the wand capture and the triangle capture. Deterministic for
// scene.seed. Dataset blobs are in (frame, camera) order, raster (v, u) order
// inside a camera-frame, coordinates rounded to float (as the LCM message has).
bool Simulate(const Scene& scene, SimResult* out, std::string* error);

// dir/ (the truth folder, e.g. DATASET/truth): cameras.yaml (cam<i>: R, t,
// center as FileStorage matrices), cameras/cam<i>.yaml (the true intrinsics,
// camera files), points.csv (point,x,y,z; when there are points), wand.csv (frame,ax,ay,az,bx,...),
// blobs_labelled.csv (frame,camera,marker,u,v,u_true,v_true),
// triangle_labelled.csv (same columns), scene.yaml (the scene, re-loadable).
bool WriteTruth(const std::string& dir, const Truth& truth, const Scene& scene, std::string* error);

// Writes a scene file (LoadScene reads it back).
bool WriteScene(const std::string& path, const Scene& scene, std::string* error);

// ---- projection helpers (through host/lib's models) ------------------------

// Pose of a camera at `position` looking at `target` (world z up), rotated by
// `roll_rad` about its optical axis; image x right, y down.
Rigid3d LookAt(const Eigen::Vector3d& position, const Eigen::Vector3d& target, double roll_rad = 0);

// World positions of the wand's markers (A, B[, C]) at trigger `frame`.
std::vector<Eigen::Vector3d> WandMarkersAt(const Scene& scene, int64_t frame);
// ... at a true time (s; the motion, not wand_path).
std::vector<Eigen::Vector3d> WandMarkersAtTime(const Scene& scene, double time_s);

// True when the world point is seen by the camera: in front, within the
// model's monotonic range, inside the image, within range, not occluded.
bool ProjectVisible(const Scene& scene, int camera, const Eigen::Vector3d& p_world,
                    Eigen::Vector2d* uv);
// ... with the camera where it is at `trigger` (CameraPoseAt).
bool ProjectVisibleAt(const Scene& scene, int camera, int64_t trigger,
                      const Eigen::Vector3d& p_world, Eigen::Vector2d* uv);
// ProjectVisible for many points: the per-camera precomputation (the models'
// monotonic range) done once. Keeps a reference to the scene.
class SceneProjector {
 public:
  explicit SceneProjector(const Scene& scene);
  ~SceneProjector();
  SceneProjector(const SceneProjector&) = delete;
  SceneProjector& operator=(const SceneProjector&) = delete;
  bool Project(int camera, const Eigen::Vector3d& p_world, Eigen::Vector2d* uv) const;
  // ... with the camera where it is at `trigger` (CameraPoseAt).
  bool ProjectAt(int camera, int64_t trigger, const Eigen::Vector3d& p_world,
                 Eigen::Vector2d* uv) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};
// True when the segment a-b passes through the box.
bool SegmentHitsBox(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Box& box);

// ---- timing of camera-frames (LCM fields) -----------------------------------
struct FrameTiming {
  bool dropped = false;       // the camera lost this frame
  int64_t sequence = 0;       // driver sequence number (= trigger index)
  int64_t t_mono_us = 0;      // camera's monotonic clock at capture
  int64_t t_realtime_us = 0;  // camera's realtime clock (epoch + trigger time + offset + jitter)
  int64_t t_receive_us = 0;   // host receive time (the log's event timestamp)
};
FrameTiming TimingOf(const Scene& scene, int camera, int64_t frame);

// ---- LCM output ---------------------------------------------------------------
struct LcmEvent {
  int64_t timestamp_us;       // log event timestamp (host receive time)
  std::string channel;        // VSN_BLOBS_<id> or VSN_STATUS_<id>
  std::vector<uint8_t> data;  // encoded vsn.blob_list_t / vsn.edge_status_t
};
// Calls fn for every message the edges would publish, in timestamp order: one
// vsn.blob_list_t per camera-frame (empty frames too; none for dropped frames)
// and a vsn.edge_status_t per camera about once a second. Stops early (false)
// when fn returns false.
bool ForEachLcmEvent(const Scene& scene, const SimResult& result,
                     const std::function<bool(const LcmEvent&)>& fn, std::string* error);
// Writes them as an lcm-logger file (atomically).
bool WriteLcmLog(const std::string& path, const Scene& scene, const SimResult& result,
                 std::string* error);
// Publishes them to an LCM URL at `rate` frames per second (0 = as fast as
// possible). For tests inside a network namespace or memq://.
bool PublishLive(const std::string& url, const Scene& scene, const SimResult& result, double rate,
                 std::string* error);

// ---- rendered IR frames -----------------------------------------------------
struct RenderOptions {
  double background_dn = 8;   // mean background level, DN
  double noise_dn = 1.0;      // sigma of the per-pixel read noise, DN
  double peak_dn = 220;       // peak of a marker at 1 m... scaled and clamped below 255
  double blur_px = 0.6;       // sigma of the optical blur added to the marker profile, px
  double min_sigma_px = 0.8;  // smallest marker profile sigma, px
  int64_t first_frame = 0;    // frames [first_frame, first_frame + num_frames)
  int64_t num_frames = -1;    // -1 = all
};
// Renders one camera-frame into an 8-bit image (width*height bytes, row-major).
void RenderFrame(const Scene& scene, const SimResult& result, int camera, int64_t frame,
                 const RenderOptions& options, std::vector<uint8_t>* image);
// Writes dir/cam<i>/frame_<NNNNNNN>.pgm (binary P5) for every camera-frame.
bool RenderFrames(const std::string& dir, const Scene& scene, const SimResult& result,
                  const RenderOptions& options, std::string* error);

}  // namespace sim
}  // namespace vsn
