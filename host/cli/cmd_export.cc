// vsncal export: calibration.yaml -> the files of DLTdv/easyWand, anipose,
// Pose2Sim, ROS and OpenCV's stereo functions (host/lib/io/export_formats.h,
// docs/interop.md).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "host/cli/command.h"
#include "host/lib/util/args.h"
#include "host/lib/io/calibration_io.h"
#include "host/lib/io/export_formats.h"
#include "host/lib/util/path_util.h"

namespace vsn {
namespace {

void PrintHelp(FILE* out) {
  std::fprintf(
      out,
      "usage: vsncal export calibration.yaml --to FORMAT -o OUT [--pair I,J] [--units m|mm]\n"
      "                     [--origin top-left|bottom-left] [--world-origin X,Y,Z] [--quiet]\n\n"
      "Writes a calibration for another tool (conventions: docs/interop.md).\n"
      "  --to dlt            OUT = CSV of 11 DLT coefficients, one column per camera\n"
      "                      (DLTdv/easyWand, 1-based pixels; pinhole part only; fisheye refused)\n"
      "  --to anipose        OUT = aniposelib calibration.toml\n"
      "  --to pose2sim       OUT = Pose2Sim Calib.toml\n"
      "  --to ros            OUT = folder: cam<i>.yaml (camera_info) + extrinsics.yaml\n"
      "                      (world -> cam<i>_optical_frame static transforms)\n"
      "  --to opencv-stereo  OUT = FileStorage YAML with M1 D1 M2 D2 R T E F of --pair I,J\n"
      "  --pair I,J          opencv-stereo: camera I is stereoCalibrate's camera 1, J camera 2\n"
      "  --units m|mm        lengths written (default m; ros is always m)\n"
      "  --origin O          dlt: top-left (DLTdv 8, default) or bottom-left (DLTdv 5-7)\n"
      "  --world-origin X,Y,Z  the calibration's world point (m) that becomes the\n"
      "                      exported origin, axes unchanged (dlt needs an origin off every\n"
      "                      camera's focal plane; a reference-camera world is not)\n"
      "  --quiet             no notes\n");
}

int RunExport(int argc, char** argv) {
  ArgParser args("vsncal export", argc, argv);
  auto usage = [&](const std::string& msg) { return args.Usage(msg); };
  std::string input, out, to;
  ExportOptions options;
  bool quiet = false, have_pair = false;
  while (args.Next()) {
    std::string v;
    if (args.Is("--help", "-h")) {
      PrintHelp(stdout);
      return kExitOk;
    } else if (args.Is("--to")) {
      const std::string need = std::string("a format: ") + ExportFormatNames();
      if (!args.Value(&to, need.c_str())) return kExitUsage;
    } else if (args.Is("-o", "--output")) {
      if (!args.Value(&out, "a file (a folder for ros)")) return kExitUsage;
    } else if (args.Is("--pair")) {
      int i1 = -1, i2 = -1, used = 0;
      if (!args.Value(&v, "I,J: two different camera indices")) return kExitUsage;
      if (std::sscanf(v.c_str(), "%d,%d%n", &i1, &i2, &used) != 2 ||
          used != static_cast<int>(v.size()) || i1 < 0 || i2 < 0 || i1 == i2)
        return usage("--pair needs I,J: two different camera indices");
      options.pair_first = i1;
      options.pair_second = i2;
      have_pair = true;
    } else if (args.Is("--units")) {
      if (!args.Value(&v, "m or mm")) return kExitUsage;
      if (v != "m" && v != "mm") return usage("--units: m or mm");
      options.units_per_metre = v == "mm" ? 1000.0 : 1.0;
    } else if (args.Is("--origin")) {
      if (!args.Value(&v, "top-left or bottom-left")) return kExitUsage;
      if (v != "top-left" && v != "bottom-left") return usage("--origin: top-left or bottom-left");
      options.origin = v == "top-left" ? DltdvOrigin::kTopLeft : DltdvOrigin::kBottomLeft;
    } else if (args.Is("--world-origin")) {
      double x, y, z;
      int used = 0;
      if (!args.Value(&v, "X,Y,Z (metres)")) return kExitUsage;
      if (std::sscanf(v.c_str(), "%lf,%lf,%lf%n", &x, &y, &z, &used) != 3 ||
          used != static_cast<int>(v.size()) || !std::isfinite(x + y + z))
        return usage("--world-origin needs X,Y,Z (metres)");
      options.world_origin = Eigen::Vector3d(x, y, z);
    } else if (args.Is("--quiet")) {
      quiet = true;
    } else if (args.Positional() && input.empty()) {
      input = args.arg();
    } else if (args.Positional()) {
      return usage("more than one calibration file given");
    } else {
      return args.Unknown();
    }
  }
  if (args.failed()) return kExitUsage;
  if (input.empty()) return usage("give the calibration.yaml to export");
  if (to.empty()) return usage(std::string("--to is required: ") + ExportFormatNames());
  const auto format = ExportFormatFromName(to);
  if (!format) return usage("--to '" + to + "': one of " + ExportFormatNames());
  options.format = *format;
  if (out.empty()) return usage("-o is required");
  if (*format == ExportFormat::kOpenCVStereo && !have_pair)
    return usage("--to opencv-stereo needs --pair I,J");
  if (*format != ExportFormat::kOpenCVStereo && have_pair)
    return usage("--pair is for --to opencv-stereo");
  if (SamePath(input, out) || PathInside(input, out))
    return usage("-o " + out + " would overwrite the input " + input);

  CalibrationResult calibration;
  std::string error;
  if (!ReadCalibration(input, &calibration, &error)) {
    std::fprintf(stderr, "vsncal export: %s; nothing written\n", error.c_str());
    return 1;
  }
  std::vector<std::string> notes;
  if (!ExportCalibration(calibration, options, out, &notes, &error)) {
    std::fprintf(stderr, "vsncal export: %s: %s; nothing written\n", input.c_str(), error.c_str());
    return 1;
  }
  if (!quiet) {
    for (const auto& n : notes) std::printf("note: %s\n", n.c_str());
    std::printf("wrote %s (%s)\n", out.c_str(), to.c_str());
  }
  return 0;
}

const bool kRegistered = RegisterCommand(
    {"export", "calibration.yaml -> DLT, anipose, Pose2Sim, ROS, OpenCV stereo files", &RunExport});

}  // namespace
}  // namespace vsn
