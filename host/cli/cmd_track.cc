// vsncal track: the edges' blob lists (live LCM or a log) -> synchronized
// frames -> 3-D markers with identities (host/lib/track/track.h), published as
// vsn.markers3d_t on VSN_MARKERS3D and optionally written as CSV.
#include <lcm/lcm.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "host/cli/command.h"
#include "host/cli/stream_args.h"
#include "host/cli/track_console.h"
#include "host/cli/track_input.h"
#include "host/lib/util/args.h"
#include "host/lib/track/calib_output.h"
#include "host/lib/io/calibration_io.h"
#include "host/lib/util/io_util.h"
#include "host/lib/live/lcm_input.h"
#include "host/lib/track/rigid_body.h"
#include "host/lib/track/track_stream.h"
#include "vsn/calib_status_t.hpp"
#include "vsn/markers3d_t.hpp"
#include "vsn/rigid_body_t.hpp"
#include "proto/vsn_channels.h"

namespace vsn {
namespace {

constexpr char kChannel[] = VSN_CHANNEL_MARKERS3D;
constexpr char kBodiesChannel[] = VSN_CHANNEL_BODIES;
constexpr char kCalibChannel[] = VSN_CHANNEL_CALIB_STATUS;

void PrintHelp(FILE* out) {
  std::fprintf(
      out,
      "usage: vsncal track --calib calibration.yaml [--lcm-url URL | --log FILE]\n"
      "                    [--publish-url URL | --no-publish] [--csv FILE] [--duration S]\n"
      "                    [--fps F] [--window-ms MS] [--confirm N] [--gate-px PX] [--quiet]\n"
      "                    [--bodies a.yaml,b.yaml [--bodies-csv FILE]] [--http [ADDR:]PORT]\n"
      "                    [--calib-dir DIR] [--status-csv FILE] [--no-monitor]\n"
      "                    [--unsynchronized] [--refine-continuously]\n\n"
      "Receives vsn.blob_list_t (VSN_BLOBS_<id>) from the edges, validates every message,\n"
      "groups the cameras' frames by hardware trigger, matches blobs across cameras by\n"
      "their epipolar geometry, triangulates every marker seen by >= 2 cameras and keeps\n"
      "its identity from frame to frame. Publishes one vsn.markers3d_t per trigger on\n"
      "VSN_MARKERS3D. Stops on Ctrl-C or --duration; a log input stops at its end.\n"
      "  --calib FILE       calibration.yaml (vsncal calibrate): intrinsics and R, t per camera;\n"
      "                     cameras not calibrated are ignored\n"
      "  --lcm-url URL      live LCM URL (default: LCM's default, $LCM_DEFAULT_URL)\n"
      "  --log FILE         read an LCM log (lcm-logger format) instead, as fast as possible\n"
      "  --publish-url URL  where to publish (default: the live input's URL; with --log:\n"
      "                     nowhere unless given, e.g. 'file:///tmp/markers.lcmlog?mode=w')\n"
      "  --no-publish       do not publish\n"
      "  --csv FILE         also write trigger,t_realtime_us,id,x,y,z,rms_px,num_cameras,cameras\n"
      "  --duration S       stop after S seconds (of log time for --log)\n"
      "  --fps F            trigger rate (default: measured from the board clocks)\n"
      "  --window-ms MS     reorder window for late messages (default 250)\n"
      "  --confirm N        frames a new marker must be seen before it is output (default 3)\n"
      "  --gate-px PX       epipolar and reprojection gate, pixels (default 3)\n"
      "  --bodies LIST      rigid bodies to find (comma-separated body files of `vsncal body\n"
      "                     define`, at most 16): their 6-DoF poses are published as\n"
      "                     vsn.rigid_body_t on VSN_BODIES\n"
      "  --bodies-csv FILE  also write trigger,t_realtime_us,body,x,y,z,qw,qx,qy,qz,std_pos_mm,\n"
      "                     std_rot_deg,markers (one row per body with a measured pose)\n"
      "  --http [ADDR:]PORT serve a live page (cameras, markers, bodies, rate, latency); as\n"
      "                     for capture: PORT alone binds 127.0.0.1, ADDR:PORT needs the\n"
      "                     token of the URL printed at start\n"
      "  --calib-dir DIR    where a corrected calibration is written, as calibration-NNNN.yaml\n"
      "                     (never over an existing one; created at start if missing;\n"
      "                     default: --calib's folder)\n"
      "  --status-csv FILE  the calibration monitor's state per camera and second:\n"
      "                     t_realtime_us,camera,state,rms_px,offset_px,correction_deg,\n"
      "                     correction_mm (also published as vsn.calib_status_t on\n"
      "                     VSN_CALIB_STATUS about once a second)\n"
      "  --no-monitor       no calibration monitoring (bump detection and camera recovery)\n"
      "  --unsynchronized   free-running cameras (calibrate --unsynchronized): frames grouped\n"
      "                     by common time (each board clock mapped by the calibration's\n"
      "                     time_offset_s, time_rate_ppm), rays moved to that time by the\n"
      "                     tracks' velocities; output stamped with it (no monitor, no bodies)\n"
      "  --refine-continuously  also refine every camera's pose slowly (thermal drift): a\n"
      "                     bundle adjustment of the last 4 s of markers every 2 s, in a\n"
      "                     worker thread, the world frame and scale held by the camera\n"
      "                     centres; a camera changed beyond its noise is a new file\n"
      "  --quiet            no summary line\n");
}

struct LcmDeleter {
  void operator()(lcm_t* l) const { lcm_destroy(l); }
};

int RunTrackCommand(int argc, char** argv) {
  std::string calib_path, publish_url, csv_path, bodies_list, bodies_csv_path, http;
  std::string calib_dir, status_csv_path;
  bool monitor_on = true, unsynchronized = false, refine = false;
  double gate_px = 3;
  int confirm = 3;
  bool quiet = false, have_publish = false, no_publish = false;
  ArgParser args("vsncal track", argc, argv);
  auto usage = [&](const std::string& msg) { return args.Usage(msg); };
  StreamArgs source;  // --lcm-url, --log, --duration, --fps, --window-ms
  constexpr double kPos = ArgParser::kAboveZero;
  bool taken = true;
  while (args.Next()) {
    if (args.Is("--help", "-h")) {
      PrintHelp(stdout);
      return kExitOk;
    } else if (args.Is("--calib")) {
      if (!args.Value(&calib_path, "calibration.yaml")) return kExitUsage;
    } else if (args.Is("--publish-url")) {
      if (!args.Value(&publish_url, "a URL")) return kExitUsage;
      have_publish = true;
    } else if (args.Is("--no-publish")) {
      no_publish = true;
    } else if (args.Is("--csv")) {
      if (!args.Value(&csv_path, "a file")) return kExitUsage;
    } else if (args.Is("--bodies")) {
      if (!args.Value(&bodies_list, "a comma-separated list of body files")) return kExitUsage;
    } else if (args.Is("--bodies-csv")) {
      if (!args.Value(&bodies_csv_path, "a file")) return kExitUsage;
    } else if (args.Is("--calib-dir")) {
      if (!args.Value(&calib_dir, "a folder")) return kExitUsage;
    } else if (args.Is("--status-csv")) {
      if (!args.Value(&status_csv_path, "a file")) return kExitUsage;
    } else if (args.Is("--no-monitor")) {
      monitor_on = false;
    } else if (args.Is("--unsynchronized")) {
      unsynchronized = true;
    } else if (args.Is("--refine-continuously")) {
      refine = true;
    } else if (args.Is("--confirm")) {
      if (!args.Int(&confirm, 1, 1000, "an integer 1..1000")) return kExitUsage;
    } else if (args.Is("--gate-px")) {
      if (!args.Double(&gate_px, kPos, 100, "0 < PX <= 100")) return kExitUsage;
    } else if (source.Take(&args, &taken)) {
      if (!taken) return kExitUsage;
    } else if (args.Is("--http")) {
      if (!args.Value(&http, "PORT or ADDR:PORT")) return kExitUsage;
    } else if (args.Is("--quiet", "-q")) {
      quiet = true;
    } else {
      return args.Unknown();
    }
  }
  if (args.failed()) return kExitUsage;
  if (calib_path.empty()) return usage("--calib is required");
  if (source.Check(args) != kExitOk) return kExitUsage;
  if (have_publish && no_publish) return usage("give --publish-url or --no-publish, not both");
  if (!bodies_csv_path.empty() && bodies_list.empty()) return usage("--bodies-csv needs --bodies");
  if (!monitor_on && (!calib_dir.empty() || !status_csv_path.empty() || refine))
    return usage(
        "--calib-dir, --status-csv and --refine-continuously need the monitor (not --no-monitor)");
  if (unsynchronized &&
      (!bodies_list.empty() || !calib_dir.empty() || !status_csv_path.empty() || refine))
    return usage(
        "--unsynchronized: no --bodies, --calib-dir, --status-csv or --refine-continuously "
        "(they assume simultaneous views)");
  if (unsynchronized) monitor_on = false;
  std::vector<std::string> body_paths;
  if (!bodies_list.empty()) {
    size_t a = 0;
    while (a <= bodies_list.size()) {
      const size_t b = std::min(bodies_list.find(',', a), bodies_list.size());
      if (b == a) return usage("--bodies: an empty entry in '" + bodies_list + "'");
      body_paths.push_back(bodies_list.substr(a, b - a));
      a = b + 1;
    }
    if (body_paths.size() > static_cast<size_t>(rigid_body_t::MAX_BODIES))
      return usage("--bodies: at most 16 bodies");
  }

  std::string error;
  CalibrationResult calib;
  if (!ReadCalibration(calib_path, &calib, &error)) {
    std::fprintf(stderr, "vsncal track: %s\n", error.c_str());
    return 1;
  }
  std::vector<Camera> cameras;
  std::vector<Rigid3d> poses;
  std::vector<bool> usable;
  int num_usable = 0;
  for (const CameraCalibration& c : calib.cameras) {
    cameras.push_back(c.camera);
    poses.push_back(c.cam_from_world);
    usable.push_back(c.calibrated);
    num_usable += c.calibrated ? 1 : 0;
  }
  bool has_clocks = false;
  for (const CameraCalibration& c : calib.cameras)
    has_clocks = has_clocks || c.time_offset_s != 0 || c.time_offset_std_s >= 0 || c.has_rate;
  if (unsynchronized && !has_clocks) {
    std::fprintf(stderr,
                 "vsncal track: %s: --unsynchronized needs the cameras' time_offset_s "
                 "(vsncal calibrate --unsynchronized)\n",
                 calib_path.c_str());
    return 1;
  }
  if (num_usable < 2) {
    std::fprintf(stderr, "vsncal track: %s: fewer than 2 calibrated cameras\n", calib_path.c_str());
    return 1;
  }
  std::vector<RigidBody> bodies;
  for (const std::string& bp : body_paths) {
    RigidBody b;
    if (!ReadRigidBody(bp, &b, &error)) {
      std::fprintf(stderr, "vsncal track: %s\n", error.c_str());
      return 1;
    }
    for (const RigidBody& o : bodies)
      if (o.name == b.name) {
        std::fprintf(stderr, "vsncal track: %s: body name '%s' given twice\n", bp.c_str(),
                     b.name.c_str());
        return 1;
      }
    std::string why;
    if (!CheckLayout(b.markers, LayoutOptions(), &why))
      std::fprintf(stderr, "vsncal track: warning: %s: %s\n", bp.c_str(), why.c_str());
    bodies.push_back(b);
  }
  {
    std::string why;
    if (!CheckDistinct(bodies, LayoutOptions(), &why))
      std::fprintf(stderr, "vsncal track: warning: %s (poses flagged ambiguous when it matters)\n",
                   why.c_str());
  }
  const bool live = source.log_path.empty();
  if (!live && !FileExists(source.log_path)) {
    std::fprintf(stderr, "vsncal track: %s: no such log\n", source.log_path.c_str());
    return 1;
  }

  // Output: LCM (the live URL by default), CSV (temporary file, renamed at the end).
  std::unique_ptr<lcm_t, LcmDeleter> out_lcm;
  if (!no_publish && (live || have_publish)) {
    const std::string u = have_publish ? publish_url : source.url;
    out_lcm.reset(lcm_create(u.empty() ? nullptr : u.c_str()));
    if (!out_lcm) {
      std::fprintf(stderr, "vsncal track: cannot open LCM URL '%s' for publishing\n", u.c_str());
      return 1;
    }
  }
  AtomicFile csv_file;  // streamed into its temporary, renamed at the end
  FILE* csv = nullptr;
  if (!csv_path.empty()) {
    if (!csv_file.Open(csv_path, &error)) {
      std::fprintf(stderr, "vsncal track: %s\n", error.c_str());
      return 1;
    }
    csv = csv_file.file();
    std::fputs(TrackCsvHeader(), csv);
  }

  AtomicFile bodies_csv_file;
  FILE* bodies_csv = nullptr;
  if (!bodies_csv_path.empty()) {
    if (!bodies_csv_file.Open(bodies_csv_path, &error)) {
      std::fprintf(stderr, "vsncal track: %s\n", error.c_str());
      return 1;
    }
    bodies_csv = bodies_csv_file.file();
    std::fputs(BodiesCsvHeader(), bodies_csv);
  }

  AtomicFile status_csv_file;
  FILE* status_csv = nullptr;
  if (!status_csv_path.empty()) {
    if (!status_csv_file.Open(status_csv_path, &error)) {
      std::fprintf(stderr, "vsncal track: %s\n", error.c_str());
      return 1;
    }
    status_csv = status_csv_file.file();
    std::fputs(CalibStatusCsvHeader(), status_csv);
  }
  const bool calib_dir_given = !calib_dir.empty();
  if (!calib_dir_given) {
    const size_t slash = calib_path.find_last_of('/');
    calib_dir = slash == std::string::npos ? "." : calib_path.substr(0, std::max<size_t>(slash, 1));
  }
  // checked now, not at the first change hours into a session ("/." makes a
  // plain file fail with ENOTDIR): a given --calib-dir is created if need be
  // and must be a writable folder; the default (the calibration's folder)
  // may be read-only, which is said once
  if (monitor_on && calib_dir_given && !MakeDirs(calib_dir, &error)) {
    std::fprintf(stderr, "vsncal track: --calib-dir %s\n", error.c_str());
    return 1;
  }
  if (monitor_on && access((calib_dir + "/.").c_str(), W_OK) != 0) {
    if (calib_dir_given) {
      std::fprintf(stderr, "vsncal track: --calib-dir %s: not a writable folder (%s)\n",
                   calib_dir.c_str(), std::strerror(errno));
      return 1;
    }
    std::fprintf(stderr,
                 "vsncal track: warning: %s is not writable (%s): a corrected calibration "
                 "cannot be written there; give --calib-dir\n",
                 calib_dir.c_str(), std::strerror(errno));
  }

  TrackStreamOptions opt;
  source.ApplyTo(&opt.sync);
  opt.tracker.confirm_frames = confirm;
  opt.tracker.epipolar_gate_px = gate_px;
  opt.tracker.reprojection_gate_px = gate_px;
  opt.unsynchronized = unsynchronized;
  for (const CameraCalibration& c : calib.cameras)
    opt.clocks.push_back({c.time_offset_s, c.time_rate});
  TrackStream stream(cameras, poses, usable, opt);
  if (!bodies.empty()) {
    BodyTrackerOptions bo;
    bo.sigma_px = calib.sigma_px;  // 0 (unknown): from the refinements' residuals
    stream.SetBodies(bodies, bo);
  }

  TrackConsole console;  // --http: the live page
  std::vector<std::string> body_names;
  for (const RigidBody& b : bodies) body_names.push_back(b.name);
  if (!http.empty() && !console.Start(http, cameras, poses, usable, body_names, live, &error)) {
    std::fprintf(stderr, "vsncal track: --http %s: %s\n", http.c_str(), error.c_str());
    return 1;
  }

  // Calibration monitoring (host/lib/track/calib_monitor.h): status once a second
  // and at changes; a new calibration-NNNN.yaml at every change.
  int generation = 0, next_number = NextCalibrationNumber(calib_dir), calib_errors = 0;
  int64_t t0_us = -1;
  std::vector<std::string> written;
  std::vector<uint8_t> status_buf;
  calib_status_t status_msg;
  CalibMonitor* monitor = nullptr;
  if (monitor_on) {
    CalibMonitorOptions mo;
    if (source.fps > 0) mo.fps = source.fps;
    mo.refine_continuously = refine;
    monitor = stream.EnableMonitor(calib, mo);
    monitor->on_status = [&](const std::vector<CameraCalibStatus>& st, int64_t trigger,
                             int64_t t_us, bool tick) {
      if (t0_us < 0) t0_us = t_us;
      if (tick && status_csv) std::fputs(CalibStatusCsvRows(st, t_us).c_str(), status_csv);
      if (out_lcm) {
        ToCalibStatusMessage(*monitor, generation, trigger, t_us, LiveClockUs(), &status_msg);
        status_buf.resize(static_cast<size_t>(status_msg.getEncodedSize()));
        const int n = status_msg.encode(status_buf.data(), 0, static_cast<int>(status_buf.size()));
        if (n < 0 || lcm_publish(out_lcm.get(), kCalibChannel, status_buf.data(),
                                 static_cast<unsigned>(n)) != 0)
          calib_errors++;
      }
    };
    monitor->on_change = [&](const CalibrationResult& c, const std::vector<int>& changed, int64_t,
                             int64_t t_us) {
      std::string path, why;
      if (!WriteCalibrationGeneration(calib_dir, c, t_us, changed, &next_number, &path, &why)) {
        std::fprintf(stderr, "vsncal track: %s\n", why.c_str());
        calib_errors++;
        return;
      }
      generation = next_number++;
      written.push_back(path);
    };
  }

  std::vector<uint8_t> buf(4096);  // encode buffer (a full message is 1248 bytes)
  int64_t frames = 0, markers = 0, publish_errors = 0;
  markers3d_t msg;
  stream.on_frame = [&](const TrackFrame& f, const TrackFrameInfo& info) {
    frames++;
    markers += static_cast<int64_t>(f.markers.size());
    if (out_lcm) {
      ToMarkersMessage(f, info, &msg);
      const int n = msg.encode(buf.data(), 0, static_cast<int>(buf.size()));
      if (n < 0 || lcm_publish(out_lcm.get(), kChannel, buf.data(), static_cast<unsigned>(n)) != 0)
        publish_errors++;
    }
    if (csv) std::fputs(TrackCsvRows(f, info).c_str(), csv);
    console.OnFrame(f, info, stream);
  };
  rigid_body_t body_msg;
  stream.on_bodies = [&](const BodyFrame& f, const TrackFrameInfo& info) {
    if (out_lcm) {
      ToBodiesMessage(f, bodies, info, &body_msg);
      const int n = body_msg.encode(buf.data(), 0, static_cast<int>(buf.size()));
      if (n < 0 ||
          lcm_publish(out_lcm.get(), kBodiesChannel, buf.data(), static_cast<unsigned>(n)) != 0)
        publish_errors++;
    }
    if (bodies_csv) std::fputs(BodiesCsvRows(f, bodies, info).c_str(), bodies_csv);
    console.OnBodies(f, stream);
  };

  InputStats input_stats;
  std::string input_error;
  const TrackInputResult in_result =
      RunTrackInput(source, cameras, &stream, &input_stats, &input_error);
  if (in_result == TrackInputResult::kOpenFailed) {
    std::fprintf(stderr, "vsncal track: %s\n", input_error.c_str());
    return 1;
  }
  console.Finish(stream);
  bool ok = in_result == TrackInputResult::kOk;
  if (!ok) std::fprintf(stderr, "vsncal track: %s\n", input_error.c_str());

  if (csv && (!ok || !csv_file.Commit(&error))) {
    if (ok) std::fprintf(stderr, "vsncal track: %s\n", error.c_str());
    csv_file.Discard();
    ok = false;
  }
  if (bodies_csv && (!ok || !bodies_csv_file.Commit(&error))) {
    if (ok) std::fprintf(stderr, "vsncal track: %s\n", error.c_str());
    bodies_csv_file.Discard();
    ok = false;
  }
  if (status_csv && (!ok || !status_csv_file.Commit(&error))) {
    if (ok) std::fprintf(stderr, "vsncal track: %s\n", error.c_str());
    status_csv_file.Discard();
    ok = false;
  }
  const TrackerStats& ts = stream.tracker().stats();
  const InputStats& is = input_stats;
  if (!quiet)
    std::printf(
        "track: %lld frames, %lld markers (%.2f per frame), %lld tracks confirmed, %lld lost, "
        "%lld blob lists, %lld bad messages%s%s%s%s\n",
        static_cast<long long>(frames), static_cast<long long>(markers),
        frames ? static_cast<double>(markers) / frames : 0.0,
        static_cast<long long>(ts.tracks_confirmed), static_cast<long long>(ts.tracks_lost),
        static_cast<long long>(is.blob_lists), static_cast<long long>(is.Bad()),
        is.Bad() ? " (last: " : "", is.Bad() ? (is.last_bad + ")").c_str() : "",
        is.log_bad_spans ? "; " : "", LogDamageText(is).c_str());
  if (!quiet && stream.body_tracker()) {
    const BodyTrackerStats& bs = stream.body_tracker()->stats();
    std::printf(
        "bodies: %zu bodies, %lld poses measured, %lld coasting, %lld lost, %lld ambiguous\n",
        bodies.size(), static_cast<long long>(bs.measured), static_cast<long long>(bs.coasting),
        static_cast<long long>(bs.lost), static_cast<long long>(bs.ambiguous));
  }
  if (!quiet && monitor) {
    std::printf(
        "calibration: sigma %.3f px, designed false alarms %g per camera-hour (h %.1f, "
        "%.1f, %.1f), %zu state changes, %zu new calibration files%s\n",
        monitor->sigma_px(), monitor->options().false_alarms_per_hour, monitor->threshold_offset(),
        monitor->threshold_scale(), monitor->threshold_outlier(), monitor->history().size(),
        written.size(), written.empty() ? "" : ":");
    for (const std::string& w : written) std::printf("  %s\n", w.c_str());
    if (monitor->refiner())
      std::printf("refinement: %d windows solved, %d camera corrections\n",
                  monitor->refiner()->jobs(), monitor->refinements());
    std::fputs(CalibHistoryText(*monitor, t0_us < 0 ? 0 : t0_us).c_str(), stdout);
  }
  if (calib_errors) ok = false;
  if (quiet && is.log_bad_spans)
    std::fprintf(stderr, "vsncal track: %s: %s\n", source.log_path.c_str(),
                 LogDamageText(is).c_str());
  if (publish_errors) {
    std::fprintf(stderr, "vsncal track: %lld messages could not be published\n",
                 static_cast<long long>(publish_errors));
    ok = false;
  }
  return ok ? 0 : 1;
}

const bool kRegistered =
    RegisterCommand({"track", "live 3-D marker positions from a calibrated network (LCM or a log)",
                     &RunTrackCommand});

}  // namespace
}  // namespace vsn
