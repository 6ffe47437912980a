// vsncal capture: the edges' LCM streams (live or a log) -> synchronized
// frames -> a dataset folder in the interchange format, with a live display
// of what the wand wave has covered so far, and the raw LCM log kept.
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "host/cli/command.h"
#include "host/cli/stream_args.h"
#include "host/lib/util/args.h"
#include "host/lib/calib/calibrate.h"
#include "host/lib/io/calibration_outcome.h"
#include "host/lib/live/capture.h"
#include "host/lib/console/console_config.h"
#include "host/lib/console/console_page.h"
#include "host/lib/console/console_server.h"
#include "host/lib/console/console_state.h"
#include "host/lib/dataset/dataset.h"
#include "host/lib/util/io_util.h"
#include "host/lib/util/path_util.h"
#include "host/lib/report/report.h"

namespace vsn {
namespace {

std::atomic<bool> g_stop{false};

void OnSignal(int) {
  g_stop.store(true);
}

void PrintHelp(FILE* out) {
  std::fprintf(
      out,
      "usage: vsncal capture --cameras DIR --wand wand.yaml [--lcm-url URL | --log FILE]\n"
      "                      -o DATASET_DIR [--keep-log FILE] [--duration S] [--quiet]\n"
      "                      [--triangle triangle.yaml] [--fps F] [--window-ms MS]\n"
      "                      [--min-frames N] [--min-coverage F] [--min-pair-frames N]\n"
      "                      [--sync-clock receive|board] [--unsynchronized]\n"
      "                      [--http [ADDR:]PORT] [--auto-stop] [--calibrate]\n"
      "                      [--linger S]\n\n"
      "Receives vsn.blob_list_t (VSN_BLOBS_<id>) and vsn.edge_status_t (VSN_STATUS_<id>)\n"
      "from the edges, validates every message (bad ones are counted and skipped), groups\n"
      "the cameras' frames by hardware trigger and writes a dataset folder (cameras/,\n"
      "blobs.csv with frame = trigger index, wand.yaml). Stops on Ctrl-C or --duration;\n"
      "a log input stops at its end.\n"
      "  --cameras DIR        camera files cam0.yaml, cam1.yaml, ... (or a dataset folder);\n"
      "                       camera i is camera_id i on VSN_BLOBS_i\n"
      "  --wand FILE          wand.yaml (L_AB, L_BC or markers: 2 and L_AB)\n"
      "  --lcm-url URL        live LCM URL (default: LCM's default, $LCM_DEFAULT_URL)\n"
      "  --log FILE           read an LCM log (lcm-logger format) instead, as fast as possible\n"
      "  -o DIR               dataset folder to write: new or empty (a wand capture), or\n"
      "                       a wand dataset without triangle.csv (--triangle)\n"
      "  --force              reuse a folder that already holds a capture: the files\n"
      "                       capture writes (blobs.csv, wand.yaml, cameras/cam*.yaml,\n"
      "                       triangle.csv, triangle.yaml, points.csv) are removed first\n"
      "                       (--triangle: only triangle.csv and triangle.yaml)\n"
      "  --keep-log FILE      record every message received (default for live input:\n"
      "                       DIR/capture.lcmlog, DIR/triangle.lcmlog in --triangle mode)\n"
      "  --duration S         stop after S seconds (of log time for --log)\n"
      "  --quiet              no live display; one summary line at the end\n"
      "  --triangle FILE      capture the floor triangle (FILE = triangle.yaml) instead of\n"
      "                       the wand: frames go to DIR/triangle.csv; an existing\n"
      "                       DIR/blobs.csv is kept\n"
      "  --fps F              trigger rate (default: measured from the board clocks)\n"
      "  --window-ms MS       reorder window for late messages (default 250)\n"
      "  --min-frames N       wand frames per camera to call it ready (default 200)\n"
      "  --min-coverage F     ... and fraction of its 8x6 image grid visited (default 0.3)\n"
      "  --min-pair-frames N  common frames for a vision graph edge (default 30)\n"
      "  --sync-clock CLOCK   align cameras by the host's receive time (receive, default:\n"
      "                       board clocks may differ by any amount, latency differences\n"
      "                       must stay below half a frame period) or by the boards'\n"
      "                       realtime clocks (board: boards synchronized by PTP/NTP)\n"
      "  --unsynchronized     free-running cameras (no trigger): no grouping; each camera's\n"
      "                       frames with its own counter and board time, blobs.csv\n"
      "                       frame,camera,u,v,t (t: seconds of the board's realtime clock\n"
      "                       from the capture's first message) for calibrate\n"
      "                       --unsynchronized; pair counts: frames within half a period\n"
      "                       on the boards' clocks\n"
      "  --http [ADDR:]PORT   serve a live page (coverage, trails, vision graph, what is\n"
      "                       missing, Stop, live: the edges' settings and a form to set\n"
      "                       them): PORT alone binds 127.0.0.1; ADDR:PORT binds\n"
      "                       ADDR, and every request then needs the token of the URL\n"
      "                       printed at start (http://ADDR:PORT/?token=...); Stop and\n"
      "                       settings need it on any address. PORT 0: any free port\n"
      "  --auto-stop          stop by itself once every camera and the vision graph have\n"
      "                       enough (READY TO CALIBRATE), as Ctrl-C does\n"
      "  --calibrate          then calibrate the dataset written, as `vsncal calibrate DIR`\n"
      "                       does, into DIR/calibration.yaml, and write its report\n"
      "                       DIR/report.html (`vsncal report`); the exit status is\n"
      "                       calibrate's (0, 3 partly calibrated or poor, 1 failed).\n"
      "                       With --http the page shows the verdict and links the\n"
      "                       report (GET /report, the page's token rules)\n"
      "  --linger S           with --http: keep serving the page (and the report) S\n"
      "                       seconds after the end, or until Ctrl-C (default 60 with\n"
      "                       --calibrate, else 0)\n");
}

// --calibrate: the dataset just written in DIR calibrated as `vsncal calibrate
// DIR` does, into DIR/calibration.yaml, and its report DIR/report.html (as
// `vsncal report`), served by the page's server at /report. Returns
// calibrate's exit status; *info gets the outcome for the page.
int CalibrateCapture(const std::string& dir, bool quiet, CaptureConsoleInfo* info,
                     ConsoleServer* console) {
  const std::string calib_path = dir + "/calibration.yaml", report_path = dir + "/report.html";
  auto failed = [&](const std::string& what) {
    std::fprintf(stderr, "vsncal capture: --calibrate: %s\n", what.c_str());
    info->calibration = "failed";
    info->calibration_verdict = what;
    return 1;
  };
  std::string error;
  Dataset ds;
  if (!ReadDataset(dir, &ds, &error)) return failed(error);
  CalibrateOptions opt;
  opt.progress = !quiet;
  CalibrationResult result;
  if (!Calibrate(ds, opt, &result, &error)) return failed(error);
  CalibrationOutcome outcome;
  if (!WriteCalibrationOutcome(calib_path, result, &outcome, &error)) return failed(error);
  std::printf("wrote %s\nverdict: %s\n", calib_path.c_str(), outcome.Text().c_str());
  for (const auto& p : outcome.problems) std::fprintf(stderr, "vsncal capture: %s\n", p.c_str());
  info->calibration_verdict = outcome.Text();
  info->calibration_problems = outcome.problems;
  if (!result.usable)
    info->calibration_problems.insert(info->calibration_problems.begin(),
                                      "no usable calibration: " + result.why);
  ReportOptions ropt;
  ropt.progress = !quiet;
  if (!WriteReport(calib_path, dir, report_path, &error, ropt))
    return failed("the report: " + error);
  std::printf("wrote %s\n", report_path.c_str());
  std::fflush(stdout);
  info->calibration = "done";
  if (console) {
    std::string html;
    if (!ReadWholeFile(report_path, &html, &error)) return failed(error);
    console->SetReport(std::move(html));
    info->report = "/report";
  }
  return outcome.exit_status;
}

int RunCaptureCommand(int argc, char** argv) {
  std::string cameras_dir, wand_path, out_dir, keep_log, triangle_path;
  double min_frames = 200, min_pair = 30, min_cov = 0.3;
  bool quiet = false, board_clock = false, force = false, auto_stop = false;
  bool unsynchronized = false, calibrate = false;
  double linger = -1;  // default: 60 s with --calibrate, else 0
  std::string http;
  ArgParser args("vsncal capture", argc, argv);
  auto usage = [&](const std::string& msg) { return args.Usage(msg); };
  StreamArgs source;  // --lcm-url, --log, --duration, --fps, --window-ms
  constexpr double kInf = ArgParser::kInf;
  bool taken = true;
  while (args.Next()) {
    std::string v;
    if (args.Is("--help", "-h")) {
      PrintHelp(stdout);
      return kExitOk;
    } else if (args.Is("--cameras")) {
      if (!args.Value(&cameras_dir, "a folder")) return kExitUsage;
    } else if (args.Is("--wand")) {
      if (!args.Value(&wand_path, "a file")) return kExitUsage;
    } else if (args.Is("-o", "--output")) {
      if (!args.Value(&out_dir, "a folder")) return kExitUsage;
    } else if (args.Is("--keep-log")) {
      if (!args.Value(&keep_log, "a file")) return kExitUsage;
    } else if (args.Is("--triangle")) {
      if (!args.Value(&triangle_path, "triangle.yaml")) return kExitUsage;
    } else if (args.Is("--min-frames")) {
      if (!args.Double(&min_frames, 1, kInf, "N >= 1")) return kExitUsage;
    } else if (args.Is("--sync-clock")) {
      if (!args.Value(&v, "receive or board")) return kExitUsage;
      if (v != "receive" && v != "board") return usage("--sync-clock needs receive or board");
      board_clock = v == "board";
    } else if (args.Is("--unsynchronized")) {
      unsynchronized = true;
    } else if (args.Is("--min-coverage")) {
      if (!args.Double(&min_cov, 0, 1, "0..1")) return kExitUsage;
    } else if (args.Is("--min-pair-frames")) {
      if (!args.Double(&min_pair, 1, kInf, "N >= 1")) return kExitUsage;
    } else if (source.Take(&args, &taken)) {
      if (!taken) return kExitUsage;
    } else if (args.Is("--quiet", "-q")) {
      quiet = true;
    } else if (args.Is("--force")) {
      force = true;
    } else if (args.Is("--http")) {
      if (!args.Value(&http, "PORT or ADDR:PORT")) return kExitUsage;
    } else if (args.Is("--auto-stop")) {
      auto_stop = true;
    } else if (args.Is("--calibrate")) {
      calibrate = true;
    } else if (args.Is("--linger")) {
      if (!args.Double(&linger, 0, 86400, "seconds (0..86400)")) return kExitUsage;
    } else {
      return args.Unknown();
    }
  }
  if (args.failed()) return kExitUsage;
  const bool triangle = !triangle_path.empty();
  if (cameras_dir.empty()) return usage("--cameras is required");
  if (out_dir.empty()) return usage("-o is required");
  if (source.Check(args) != kExitOk) return kExitUsage;
  // The triangle needs no wand: the folder's wand.yaml is kept (or none).
  if (wand_path.empty() && triangle && FileExists(out_dir + "/wand.yaml"))
    wand_path = out_dir + "/wand.yaml";
  if (wand_path.empty() && !triangle) return usage("--wand is required");
  if (unsynchronized && triangle)
    return usage("--unsynchronized is for the wand: capture the (static) triangle without it");
  if (unsynchronized && board_clock)
    return usage("--unsynchronized groups no frames: --sync-clock does not apply");
  if (calibrate && triangle)
    return usage("--calibrate is for a wand capture: run vsncal calibrate DIR after the triangle");
  if (calibrate && unsynchronized)
    return usage("--calibrate: run vsncal calibrate DIR --unsynchronized after the capture");
  if (linger >= 0 && http.empty()) return usage("--linger is for --http");
  if (linger < 0) linger = calibrate ? 60 : 0;
  HttpAddress http_addr;
  {
    std::string why;
    if (!http.empty() && !ParseHttpAddress(http, &http_addr, &why)) return usage(why);
  }

  // ---- the output is none of the inputs, and a reused folder is asked for ----
  auto refuse = [](const std::string& msg) {
    std::fprintf(stderr, "vsncal capture: %s; nothing written\n", msg.c_str());
    return 1;
  };
  if (!triangle && (SamePath(cameras_dir, out_dir) || SamePath(cameras_dir, out_dir + "/cameras")))
    return refuse("-o " + out_dir + " is the --cameras folder " + cameras_dir +
                  " (capture rewrites cameras/ in it): write the capture to another folder");
  if (!source.log_path.empty() &&
      (SamePath(source.log_path, keep_log) ||
       (!triangle && (SamePath(source.log_path, out_dir + "/blobs.csv")))))
    return refuse("the input log " + source.log_path + " is also an output");
  static const char* kWandOwned[] = {"blobs.csv", "wand.yaml", "triangle.csv", "triangle.yaml",
                                     "points.csv"};
  static const char* kTriangleOwned[] = {"triangle.csv", "triangle.yaml"};
  std::vector<std::string> stale;  // files of an earlier capture that this one would leave
  if (triangle) {
    if (FileExists(out_dir + "/triangle.csv")) stale.push_back("triangle.csv");
  } else {
    for (const auto& n : ListFolder(out_dir)) stale.push_back(n);
  }
  if (!stale.empty() && !force)
    return refuse(out_dir + (triangle ? " already holds a triangle capture (" : " is not empty (") +
                  JoinNames(stale) + "): give --force to replace the capture in it, or another -o");

  std::string error;
  std::vector<Camera> cameras;
  const std::string cam_dir =
      FileExists(cameras_dir + "/cameras/cam0.yaml") ? cameras_dir + "/cameras" : cameras_dir;
  WandSpec wand;
  CaptureOptions opt;
  if (!ReadCameraFolder(cam_dir, &cameras, &error) ||
      (!wand_path.empty() && !ReadWandFile(wand_path, &wand, &error)) ||
      (triangle && !ReadTriangleFile(triangle_path, &opt.triangle_spec, &error))) {
    std::fprintf(stderr, "vsncal capture: %s\n", error.c_str());
    return 1;
  }
  // In triangle mode an existing wand dataset in DIR is kept and extended.
  Dataset existing;
  const bool extend = triangle && FileExists(out_dir + "/blobs.csv");
  if (extend && !ReadDataset(out_dir, &existing, &error)) {
    std::fprintf(stderr, "vsncal capture: %s\n", error.c_str());
    return 1;
  }
  const bool created = !FileExists(out_dir);
  if (!MakeDirs(out_dir, &error)) {
    std::fprintf(stderr, "vsncal capture: %s\n", error.c_str());
    return 1;
  }
  // An input inside the folder is never removed.
  auto is_input = [&](const std::string& f) {
    return SamePath(f, source.log_path) || SamePath(f, wand_path) || SamePath(f, triangle_path) ||
           PathInside(f, cam_dir);
  };
  auto remove_owned = [&](const std::string& f) {
    if (!is_input(f)) std::remove(f.c_str());
  };
  if (force && !stale.empty()) {
    if (triangle) {
      for (const char* n : kTriangleOwned) remove_owned(out_dir + "/" + n);
    } else {
      for (const char* n : kWandOwned) remove_owned(out_dir + "/" + n);
      for (const auto& n : ListFolder(out_dir + "/cameras"))
        if (n.rfind("cam", 0) == 0 && n.size() > 5 && n.compare(n.size() - 5, 5, ".yaml") == 0)
          remove_owned(out_dir + "/cameras/" + n);
    }
  }

  opt.triangle = triangle;
  source.ApplyTo(&opt.sync);
  opt.min_wand_frames = static_cast<int>(min_frames);
  opt.min_pair_frames = static_cast<int>(min_pair);
  opt.min_coverage = min_cov;
  opt.sync.anchor_clock = board_clock ? AnchorClock::kBoard : AnchorClock::kReceive;
  opt.unsynchronized = unsynchronized;

  CaptureRun run;
  run.live = source.log_path.empty();
  run.url = run.live ? source.url : LogUrl(source.log_path);
  if (!run.live && !FileExists(source.log_path)) {
    std::fprintf(stderr, "vsncal capture: %s: no such log\n", source.log_path.c_str());
    return 1;
  }
  run.keep_log_path = keep_log;
  if (run.live && keep_log.empty())
    run.keep_log_path = out_dir + (triangle ? "/triangle.lcmlog" : "/capture.lcmlog");
  run.duration_s = source.duration;
  run.stop = &g_stop;
  const bool tty = isatty(STDOUT_FILENO) != 0;
  // The live page: its snapshot is built here, on the capture thread, and
  // handed to the server threads (console_server.h); nothing waits for them.
  ConsoleConfigSender config_sender;  // outlives the server, which calls it
  ConsoleServer console;
  CaptureConsoleInfo console_info;
  console_info.live = run.live;
  console_info.auto_stop = auto_stop;
  console_info.output_dir = out_dir;
  if (!http.empty()) {
    ConsoleServerOptions so;
    so.address = http_addr;
    so.page = ConsolePage();
    so.stop = &g_stop;
    // A live capture's page sets the cameras: published on a second lcm_t
    // of the same URL, from the server's thread (console_config.h).
    if (run.live) {
      if (!config_sender.Open(run.url, static_cast<int>(cameras.size()), &error)) {
        std::fprintf(stderr, "vsncal capture: --http %s: %s\n", http.c_str(), error.c_str());
        return 1;
      }
      so.on_config = [&config_sender](const std::string& body, std::string* reply) {
        return config_sender.Handle(body, reply);
      };
      console_info.settable = true;
    }
    if (!console.Start(so, &error)) {
      std::fprintf(stderr, "vsncal capture: --http %s: %s\n", http.c_str(), error.c_str());
      return 1;
    }
    std::fprintf(stderr, "vsncal capture: live page at %s\n", console.url().c_str());
  }
  const double display_s = quiet ? 0.0 : tty ? 0.25 : 1.0;
  int64_t last_display = 0;
  if (!quiet || !http.empty() || auto_stop) {
    run.refresh_s = http.empty() ? (quiet ? 0.25 : display_s) : 0.2;
    run.on_refresh = [&](const CapturePipeline& p) {
      const Readiness r = p.Assess();
      if (auto_stop && r.ready) g_stop.store(true);
      if (!http.empty()) {
        console_info.configs = config_sender.Sent();
        console.Publish(CaptureStateJson(cameras, p.stats(), r, opt, console_info));
      }
      const int64_t now = LiveClockUs();
      if (quiet || now - last_display < static_cast<int64_t>(display_s * 1e6) - 1000) return;
      last_display = now;
      if (tty) {
        std::printf("\x1b[H\x1b[J%s", RenderProgress(p.stats(), r, opt).c_str());
      } else {
        std::printf("%s\n", SummaryLine(p.stats()).c_str());
      }
      std::fflush(stdout);
    };
  }

  struct sigaction sa = {};
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND;  // a second Ctrl-C kills
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  CapturePipeline pipeline(cameras, wand, opt);
  const bool ok = vsn::RunCapture(run, cameras, &pipeline, &error);
  signal(SIGINT, SIG_DFL);
  signal(SIGTERM, SIG_DFL);
  if (!ok) {
    std::fprintf(stderr, "vsncal capture: %s\n", error.c_str());
    if (!http.empty()) console.Stop();
    return 1;
  }
  const CaptureStats& stats = pipeline.stats();
  const Readiness ready = pipeline.Assess();
  // The page's last snapshot: what was written and what to run next.
  auto publish_end = [&](const std::string& message, bool written) {
    if (http.empty()) return;
    console_info.finished = true;
    console_info.end_message = message;
    console_info.settable = false;
    console_info.configs = config_sender.Sent();
    if (written && !triangle)
      console_info.next = "vsncal calibrate " + out_dir + " -o " + out_dir + "/calibration.yaml";
    console.Publish(CaptureStateJson(cameras, stats, ready, opt, console_info));
  };
  // The page (and the report) stay up --linger seconds, or until Ctrl-C.
  auto end_server = [&](int status) {
    if (http.empty()) return status;
    if (linger > 0) {
      g_stop.store(false);
      sigaction(SIGINT, &sa, nullptr);
      sigaction(SIGTERM, &sa, nullptr);
      const int64_t until = LiveClockUs() + static_cast<int64_t>(linger * 1e6);
      while (!g_stop.load() && LiveClockUs() < until) usleep(50000);
      signal(SIGINT, SIG_DFL);
      signal(SIGTERM, SIG_DFL);
    }
    console.Stop();
    return status;
  };
  if (!quiet) std::printf("%s", RenderProgress(stats, ready, opt).c_str());
  std::printf("%s\n", SummaryLine(stats).c_str());
  if (stats.input.messages == 0 && !run.keep_log_path.empty()) {
    // Nothing received: no empty log (and no folder made only for it).
    std::remove(run.keep_log_path.c_str());
    if (created) rmdir(out_dir.c_str());
  }
  if (stats.input.blob_lists == 0) {
    std::fprintf(stderr,
                 "vsncal capture: no valid vsn.blob_list_t received (%lld messages, %lld bad%s%s); "
                 "nothing written\n",
                 static_cast<long long>(stats.input.messages),
                 static_cast<long long>(stats.input.Bad()),
                 stats.input.last_bad.empty() ? "" : ", last: ", stats.input.last_bad.c_str());
    publish_end("no valid vsn.blob_list_t received: nothing written", false);
    return end_server(1);
  }

  Dataset ds;
  pipeline.BuildDataset(&ds);
  if (extend) {
    existing.has_triangle = true;
    existing.triangle = ds.triangle;
    existing.triangle_blobs = std::move(ds.triangle_blobs);
    ds = std::move(existing);
  }
  bool written = false;
  if (triangle && !extend && wand_path.empty()) {
    // A triangle capture without a wand dataset: cameras/ and the triangle only.
    written = MakeDirs(out_dir + "/cameras", &error);
    for (size_t i = 0; written && i < ds.cameras.size(); ++i)
      written = WriteCameraFile(out_dir + "/cameras/cam" + std::to_string(i) + ".yaml",
                                ds.cameras[i], &error);
    written = written && WriteTriangleFile(out_dir + "/triangle.yaml", ds.triangle, &error) &&
              WriteBlobsCsv(out_dir + "/triangle.csv", ds.triangle_blobs, &error);
  } else {
    written = WriteDataset(out_dir, ds, &error);
  }
  if (!written) {
    std::fprintf(stderr, "vsncal capture: %s\n", error.c_str());
    publish_end("not written: " + error, false);
    return end_server(1);
  }
  std::printf("wrote %s: %s capture, %lld frames with blobs, %lld blobs%s%s\n", out_dir.c_str(),
              triangle ? "triangle" : "wand", static_cast<long long>(stats.frames),
              static_cast<long long>(stats.blobs), run.keep_log_path.empty() ? "" : "; raw log ",
              run.keep_log_path.c_str());
  if (!ready.ready) {
    std::printf("not enough to calibrate yet:\n");
    for (const auto& h : ready.hints) std::printf("  %s\n", h.c_str());
  }
  if (calibrate) console_info.calibration = "calibrating";
  publish_end("wrote " + out_dir + ": " + std::to_string(stats.frames) + " frames with blobs, " +
                  std::to_string(stats.blobs) + " blobs",
              true);
  if (!calibrate) return end_server(0);
  const int status =
      CalibrateCapture(out_dir, quiet, &console_info, http.empty() ? nullptr : &console);
  publish_end(console_info.end_message, true);
  return end_server(status);
}

const bool kRegistered =
    RegisterCommand({"capture", "receive the edges' blobs over LCM (live or a log) into a dataset",
                     &RunCaptureCommand});

}  // namespace
}  // namespace vsn
