// vsncal evaluate: a calibration.yaml against the simulator's truth (the
// paper's Table I: camera positions and their errors in mm; Table II's
// per-camera reprojection RMS alongside).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "host/cli/command.h"
#include "host/lib/util/args.h"
#include "host/lib/io/calibration_io.h"
#include "host/lib/calib/crb.h"
#include "host/lib/util/io_util.h"

namespace vsn {
namespace {

void Usage(FILE* out) {
  std::fprintf(
      out,
      "usage: vsncal evaluate calibration.yaml TRUTH_DIR [--in-reference] [--max-error-mm X]\n"
      "                        [--json FILE]\n\n"
      "Compares the calibrated camera centres and rotations with the truth folder\n"
      "(DATASET/truth/cameras.yaml). With world_frame: triangle the comparison is in\n"
      "the world frame; with reference_camera both are expressed in the reference\n"
      "camera's frame (--in-reference: always so). Exit status 4 when --max-error-mm is exceeded "
      "or a camera is\n"
      "not calibrated (1 bad input, 2 bad usage).\n");
}

int RunEvaluate(int argc, char** argv) {
  std::string calib_path, truth_dir, json_path;
  double max_error_mm = -1;
  bool in_reference = false;
  ArgParser args("vsncal evaluate", argc, argv);
  while (args.Next()) {
    if (args.Is("-h", "--help")) {
      Usage(stdout);
      return kExitOk;
    } else if (args.Is("--max-error-mm")) {
      if (!args.Double(&max_error_mm, 0, ArgParser::kInf, "X >= 0 (mm)")) return kExitUsage;
    } else if (args.Is("--in-reference")) {
      in_reference = true;
    } else if (args.Is("--json")) {
      if (!args.Value(&json_path, "a file")) return kExitUsage;
    } else if (args.Positional() && calib_path.empty()) {
      calib_path = args.arg();
    } else if (args.Positional() && truth_dir.empty()) {
      truth_dir = args.arg();
    } else {
      return args.Unknown();
    }
  }
  if (args.failed()) return kExitUsage;
  if (calib_path.empty() || truth_dir.empty())
    return args.Usage("give calibration.yaml and TRUTH_DIR");
  CalibrationResult r;
  TruthFolder truth;
  std::string err;
  if (!ReadCalibration(calib_path, &r, &err) || !ReadTruthFolder(truth_dir, false, &truth, &err)) {
    std::fprintf(stderr, "vsncal evaluate: %s\n", err.c_str());
    return 1;
  }
  if (static_cast<int>(truth.cam_from_world.size()) != r.num_cameras) {
    std::fprintf(stderr, "vsncal evaluate: %s has %d cameras, the truth %zu\n", calib_path.c_str(),
                 r.num_cameras, truth.cam_from_world.size());
    return 1;
  }
  const bool in_world = r.world_frame == "triangle" && !in_reference;
  // --in-reference: the estimate re-expressed in its reference camera's
  // frame (separates the relative poses from the world-frame solve).
  if (in_reference && r.cameras[r.reference_camera].calibrated) {
    const Rigid3d world_from_ref = r.cameras[r.reference_camera].cam_from_world.Inverse();
    for (auto& cc : r.cameras)
      if (cc.calibrated) cc.cam_from_world = cc.cam_from_world * world_from_ref;
  }
  // Truth in the calibration's frame: the world, or the reference camera's.
  const Rigid3d frame_from_world = in_world ? Rigid3d() : truth.cam_from_world[r.reference_camera];
  std::printf("frame of comparison: %s\n", in_world ? "world (triangle)" : "reference camera");
  std::printf("%-6s %9s %9s %9s   %9s %9s %9s %10s %9s %9s\n", "camera", "true x", "true y",
              "true z", "est x", "est y", "est z", "error mm", "rot deg", "rms px");
  double sum2 = 0, max_err = 0;
  int n = 0, missing = 0;
  std::string json = "{\n  \"cameras\": [";
  for (int c = 0; c < r.num_cameras; ++c) {
    const Rigid3d tru = truth.cam_from_world[c] * frame_from_world.Inverse();
    const Eigen::Vector3d pt = tru.Center();
    const CameraCalibration& cc = r.cameras[c];
    if (!cc.calibrated) {
      std::printf("cam%-3d %9.4f %9.4f %9.4f   not calibrated: %s\n", c, pt.x(), pt.y(), pt.z(),
                  cc.reason.c_str());
      ++missing;
      continue;
    }
    const Eigen::Vector3d pe = cc.cam_from_world.Center();
    const double e = (pe - pt).norm();
    const double rot = cc.cam_from_world.rotation.angularDistance(tru.rotation) * 180.0 / M_PI;
    std::printf("cam%-3d %9.4f %9.4f %9.4f   %9.4f %9.4f %9.4f %10.3f %9.4f %9.4f\n", c, pt.x(),
                pt.y(), pt.z(), pe.x(), pe.y(), pe.z(), e * 1e3, rot, cc.rms_px);
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "%s\n    {\"camera\": %d, \"error_mm\": %.6f, \"rotation_deg\": %.6f, "
                  "\"rms_px\": %.6f, \"std_mm\": %.6f}",
                  n ? "," : "", c, e * 1e3, rot, cc.rms_px, cc.position_std.norm() * 1e3);
    json += buf;
    sum2 += e * e;
    max_err = std::max(max_err, e);
    ++n;
  }
  const double rms = n ? std::sqrt(sum2 / n) : 0;
  std::printf(
      "centre error: RMS %.3f mm, max %.3f mm over %d cameras; reprojection RMS %.4f px; "
      "eps_d %.4f mm\n",
      rms * 1e3, max_err * 1e3, n, r.reprojection_rms, r.wand_length_rms * 1e3);
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "\n  ],\n  \"rms_error_mm\": %.6f,\n  \"max_error_mm\": %.6f,\n  "
                "\"reprojection_rms_px\": %.6f,\n  \"not_calibrated\": %d\n}\n",
                rms * 1e3, max_err * 1e3, r.reprojection_rms, missing);
  json += buf;
  if (!json_path.empty() && !AtomicWriteFile(json_path, json, &err)) {
    std::fprintf(stderr, "vsncal evaluate: %s\n", err.c_str());
    return 1;
  }
  if (missing > 0) return 4;
  if (max_error_mm >= 0 && max_err * 1e3 > max_error_mm) {
    std::fprintf(stderr, "vsncal evaluate: max centre error %.3f mm exceeds %.3f mm\n",
                 max_err * 1e3, max_error_mm);
    return 4;
  }
  return 0;
}

const bool kRegistered = RegisterCommand(
    {"evaluate", "compare a calibration.yaml with the simulator's truth", &RunEvaluate});

}  // namespace
}  // namespace vsn
