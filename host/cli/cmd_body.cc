// vsncal body: define a rigid body from a log of it held still (its markers
// averaged, in its own frame; layouts that cannot be identified refused), and
// check body files against each other (host/lib/track/rigid_body.h).
#include <lcm/lcm.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "host/cli/command.h"
#include "host/cli/stream_args.h"
#include "host/cli/track_input.h"
#include "host/lib/util/args.h"
#include "host/lib/io/calibration_io.h"
#include "host/lib/util/io_util.h"
#include "host/lib/live/lcm_input.h"
#include "host/lib/track/rigid_body.h"
#include "host/lib/track/track_stream.h"

namespace vsn {
namespace {

// A marker must be in this share of the frames to belong to the body.
constexpr double kMinPresence = 0.5;
// A marker scattering more than this (RMS, mm) moved: the body was not still.
constexpr double kMaxScatterMm = 3.0;

void PrintHelp(FILE* out) {
  std::fprintf(
      out,
      "usage: vsncal body define --calib calibration.yaml (--log FILE | --lcm-url URL)\n"
      "                          --name NAME -o BODY.yaml [--forward I] [--up J]\n"
      "                          [--others a.yaml,b.yaml] [--min-separation-mm MM]\n"
      "                          [--duration S] [--quiet]\n"
      "       vsncal body check BODY.yaml [BODY.yaml ...] [--min-separation-mm MM]\n\n"
      "define: the markers of one object held still (a log of the edges' blob lists, or\n"
      "live), tracked, averaged over the frames and written as the body's marker\n"
      "coordinates in its own frame: origin at the markers' centroid, z the layout's\n"
      "normal pointing up (or toward marker --up), x toward the marker farthest from the\n"
      "centroid (or --forward). Refused, with the reason: fewer than 3 markers, markers\n"
      "that moved, a near-symmetric layout whose markers can swap (the smallest distance\n"
      "difference and the pose error of that swap are given), a body that can be confused\n"
      "with one of --others.\n"
      "check: every file's layout and every pair of them (exit 1 when one is refused).\n"
      "  --calib FILE            calibration.yaml (vsncal calibrate)\n"
      "  --log FILE | --lcm-url URL   the input (a log is read as fast as possible;\n"
      "                          live input runs for --duration S or until Ctrl-C)\n"
      "  --name NAME             the body's name (no commas)\n"
      "  -o, --output FILE       the body file (OpenCV FileStorage YAML), written atomically\n"
      "  --forward I, --up J     marker indices (in the order written) for the axes\n"
      "  --others LIST           body files the new body must not be confused with\n"
      "  --min-separation-mm MM  refuse layouts closer than this (default 6)\n"
      "  --quiet                 no summary line\n");
}

bool ReadBodyList(const std::string& list, std::vector<RigidBody>* out, std::string* error) {
  size_t a = 0;
  while (a <= list.size()) {
    const size_t b = std::min(list.find(',', a), list.size());
    RigidBody body;
    if (b > a && !ReadRigidBody(list.substr(a, b - a), &body, error)) return false;
    if (b > a) out->push_back(body);
    a = b + 1;
  }
  return true;
}

int RunDefine(int argc, char** argv) {
  std::string calib_path, name, out_path, others;
  int forward = -1, up = -1;
  bool quiet = false;
  LayoutOptions lo;
  StreamArgs source;
  ArgParser args("vsncal body define", argc, argv, 2);
  bool taken = true;
  while (args.Next()) {
    if (args.Is("--help", "-h")) {
      PrintHelp(stdout);
      return kExitOk;
    } else if (args.Is("--calib")) {
      if (!args.Value(&calib_path, "calibration.yaml")) return kExitUsage;
    } else if (args.Is("--name")) {
      if (!args.Value(&name, "a name")) return kExitUsage;
    } else if (args.Is("-o", "--output")) {
      if (!args.Value(&out_path, "a file")) return kExitUsage;
    } else if (args.Is("--forward")) {
      if (!args.Int(&forward, 0, kMaxBodyMarkers - 1, "a marker index")) return kExitUsage;
    } else if (args.Is("--up")) {
      if (!args.Int(&up, 0, kMaxBodyMarkers - 1, "a marker index")) return kExitUsage;
    } else if (args.Is("--others")) {
      if (!args.Value(&others, "a comma-separated list of body files")) return kExitUsage;
    } else if (args.Is("--min-separation-mm")) {
      if (!args.Double(&lo.min_separation_mm, 0, 1000, "0..1000")) return kExitUsage;
    } else if (source.Take(&args, &taken)) {
      if (!taken) return kExitUsage;
    } else if (args.Is("--quiet", "-q")) {
      quiet = true;
    } else {
      return args.Unknown();
    }
  }
  if (args.failed()) return kExitUsage;
  if (calib_path.empty()) return args.Usage("--calib is required");
  if (name.empty()) return args.Usage("--name is required");
  if (name.find_first_of(",\n\r\"") != std::string::npos)
    return args.Usage("--name: no commas, quotes or line breaks");
  if (out_path.empty()) return args.Usage("-o is required");
  if (forward >= 0 && forward == up) return args.Usage("--forward and --up name the same marker");
  if (source.Check(args) != kExitOk) return kExitUsage;

  std::string error;
  CalibrationResult calib;
  if (!ReadCalibration(calib_path, &calib, &error)) {
    std::fprintf(stderr, "vsncal body define: %s\n", error.c_str());
    return 1;
  }
  std::vector<RigidBody> other_bodies;
  if (!ReadBodyList(others, &other_bodies, &error)) {
    std::fprintf(stderr, "vsncal body define: %s\n", error.c_str());
    return 1;
  }
  std::vector<Camera> cameras;
  std::vector<Rigid3d> poses;
  std::vector<bool> usable;
  for (const CameraCalibration& c : calib.cameras) {
    cameras.push_back(c.camera);
    poses.push_back(c.cam_from_world);
    usable.push_back(c.calibrated);
  }
  const bool live = source.log_path.empty();
  if (!live && !FileExists(source.log_path)) {
    std::fprintf(stderr, "vsncal body define: %s: no such log\n", source.log_path.c_str());
    return 1;
  }

  // ---- track the markers, accumulate each track's positions
  TrackStreamOptions opt;
  source.ApplyTo(&opt.sync);
  TrackStream stream(cameras, poses, usable, opt);
  struct Acc {
    int n = 0;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    Eigen::Vector3d sum2 = Eigen::Vector3d::Zero();
  };
  std::map<int, Acc> acc;
  int64_t frames = 0;
  stream.on_frame = [&](const TrackFrame& f, const TrackFrameInfo&) {
    frames++;
    for (const TrackedMarker& m : f.markers) {
      Acc& a = acc[m.id];
      a.n++;
      a.sum += m.position;
      a.sum2 += m.position.cwiseProduct(m.position);
    }
  };
  InputStats input_stats;
  if (RunTrackInput(source, cameras, &stream, &input_stats, &error) != TrackInputResult::kOk) {
    std::fprintf(stderr, "vsncal body define: %s\n", error.c_str());
    return 1;
  }

  // ---- the markers held still: present in most frames, not moving
  std::vector<Eigen::Vector3d> world;
  double scatter2 = 0;
  for (const auto& [id, a] : acc) {
    if (a.n < kMinPresence * static_cast<double>(frames)) continue;
    const Eigen::Vector3d mean = a.sum / a.n;
    const double var = std::max(0.0, (a.sum2 / a.n - mean.cwiseProduct(mean)).sum());
    if (std::sqrt(var) * 1e3 > kMaxScatterMm) {
      std::fprintf(stderr,
                   "vsncal body define: %s: a marker moved by %.1f mm RMS (at most %.1f): hold "
                   "the body still\n",
                   name.c_str(), std::sqrt(var) * 1e3, kMaxScatterMm);
      return 1;
    }
    world.push_back(mean);
    scatter2 += var;
  }
  std::string why;
  if (world.size() < 3) {
    std::fprintf(stderr,
                 "vsncal body define: %s: %zu markers seen in at least half of %lld frames: a "
                 "rigid body needs at least 3\n",
                 name.c_str(), world.size(), static_cast<long long>(frames));
    return 1;
  }
  RigidBody body;
  body.name = name;
  Rigid3d world_from_body;
  if (!BodyFrameFromMarkers(world, forward, up, &body.markers, &world_from_body, &why) ||
      !CheckLayout(body.markers, lo, &why)) {
    std::fprintf(stderr, "vsncal body define: %s: %s\n", name.c_str(), why.c_str());
    return 1;
  }
  for (const RigidBody& o : other_bodies) {
    if (!CheckDistinct({body, o}, lo, &why)) {
      std::fprintf(stderr, "vsncal body define: %s\n", why.c_str());
      return 1;
    }
  }
  const SwapRisk risk = SelfSwapRisk(body.markers);
  body.frames = static_cast<int>(frames);
  body.marker_std_mm = std::sqrt(scatter2 / static_cast<double>(world.size())) * 1e3;
  body.min_distance_difference_mm = risk.distance_difference_mm;
  body.swap_error_mm = risk.pose_error_mm;
  body.swap_error_deg = risk.pose_error_deg;
  if (!WriteRigidBody(out_path, body, &error)) {
    std::fprintf(stderr, "vsncal body define: %s\n", error.c_str());
    return 1;
  }
  if (!quiet)
    std::printf(
        "body define: %s: %zu markers from %lld frames, scatter %.3f mm RMS, separation %.2f mm "
        "(a swap would cost %.1f mm, %.1f deg) -> %s\n",
        name.c_str(), body.markers.size(), static_cast<long long>(frames), body.marker_std_mm,
        body.min_distance_difference_mm, body.swap_error_mm, body.swap_error_deg, out_path.c_str());
  return 0;
}

int RunCheck(int argc, char** argv) {
  std::vector<std::string> paths;
  LayoutOptions lo;
  ArgParser args("vsncal body check", argc, argv, 2);
  while (args.Next()) {
    if (args.Is("--help", "-h")) {
      PrintHelp(stdout);
      return kExitOk;
    } else if (args.Is("--min-separation-mm")) {
      if (!args.Double(&lo.min_separation_mm, 0, 1000, "0..1000")) return kExitUsage;
    } else if (args.Positional()) {
      paths.push_back(args.arg());
    } else {
      return args.Unknown();
    }
  }
  if (args.failed()) return kExitUsage;
  if (paths.empty()) return args.Usage("give body files");
  std::vector<RigidBody> bodies;
  std::string error, why;
  int status = 0;
  for (const std::string& p : paths) {
    RigidBody b;
    if (!ReadRigidBody(p, &b, &error)) {
      std::fprintf(stderr, "vsncal body check: %s\n", error.c_str());
      return 1;
    }
    if (!CheckLayout(b.markers, lo, &why)) {
      std::printf("%s: refused: %s\n", p.c_str(), why.c_str());
      status = 1;
    } else {
      std::printf("%s: %s, %zu markers, separation %.2f mm\n", p.c_str(), b.name.c_str(),
                  b.markers.size(), SelfSwapRisk(b.markers).distance_difference_mm);
    }
    bodies.push_back(b);
  }
  if (!CheckDistinct(bodies, lo, &why)) {
    std::printf("refused: %s\n", why.c_str());
    status = 1;
  }
  return status;
}

int RunBodyCommand(int argc, char** argv) {
  ArgParser args("vsncal body", argc, argv);
  const std::string sub = argc > 1 ? argv[1] : "";
  if (sub == "define") return RunDefine(argc, argv);
  if (sub == "check") return RunCheck(argc, argv);
  if (sub == "--help" || sub == "-h") {
    PrintHelp(stdout);
    return kExitOk;
  }
  return args.Usage(sub.empty() ? "give a subcommand: define or check"
                                : "unknown subcommand '" + sub + "' (define, check)");
}

const bool kRegistered = RegisterCommand(
    {"body", "rigid bodies: define one from a log of it held still, check body files",
     &RunBodyCommand});

}  // namespace
}  // namespace vsn
