// vsncal calibrate: the whole extrinsic calibration (host/lib/calib/calibrate.h)
// of a dataset folder or of an LCM log of the edges' messages.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

#include "host/cli/command.h"
#include "host/lib/util/args.h"
#include "host/lib/calib/calibrate.h"
#include "host/lib/io/calibration_io.h"
#include "host/lib/io/calibration_outcome.h"
#include "host/lib/live/capture.h"
#include "host/lib/dataset/dataset.h"
#include "host/lib/calib/dataset_check.h"
#include "host/lib/util/interrupt.h"
#include "host/lib/util/path_util.h"
#include "host/lib/calib/unsync.h"

namespace vsn {
namespace {

void Usage(FILE* out) {
  std::fprintf(
      out,
      "usage: vsncal calibrate DATASET_DIR -o calibration.yaml [options]\n"
      "       vsncal calibrate --log FILE.lcmlog --cameras DIR --wand wand.yaml\n"
      "                        -o calibration.yaml [options]\n\n"
      "Calibrates every camera's pose from the wand frames (pairwise essential\n"
      "matrices, vision graph + Dijkstra, global bundle adjustment) and fixes the\n"
      "world frame with the floor triangle when the dataset has one.\n\n"
      "options:\n"
      "  -o, --output FILE      calibration.yaml to write (required)\n"
      "  --ref N                reference camera (default 0)\n"
      "  --refine-intrinsics [MODE]  also refine intrinsics in the final pass, with a prior\n"
      "                         at the given values: focal (fx, fy), focal,center,\n"
      "                         all (the default: focal, centre and distortion)\n"
      "  --threads N            threads of the pairwise stage and the BA (default 2)\n"
      "  --no-partial           do not use partially seen wands\n"
      "  --fallback-pairwise    the minimal pairwise stage (host/lib/calib/pair_init.h)\n"
      "  --ceres-ba             global BA by Ceres (SPARSE_SCHUR) instead of vsn's LM\n"
      "                         (the same optimum, slower: a baseline)\n"
      "  --from FILE            start from this calibration.yaml's poses (no pairwise\n"
      "                         stage) and keep its world frame: every camera refined\n"
      "                         from a new short wave\n"
      "  --cameras LIST         with --from: re-solve only these cameras (indices or\n"
      "                         camN, comma-separated: a moved, replaced or added\n"
      "                         camera), every other camera held at its pose\n"
      "  --unsynchronized       free-running cameras: blobs.csv's t column, offsets and\n"
      "                         rates to the reference camera's clock estimated\n"
      "                         (host/lib/calib/unsync.h); --time-rates also estimates rates\n"
      "  --quiet                no tables, no progress lines, only errors\n"
      "  --verbose              time per stage and solver reports on stderr\n"
      "exit status: 0 every camera calibrated and none failed its checks (verdict\n"
      "good, or usable with warnings); 1 bad input or failure (nothing written);\n"
      "2 bad usage; 3 some cameras not calibrated or failed (named; the file marks\n"
      "them) or the verdict is poor.\n");
}

void PrintTables(const CalibrationResult& r) {
  std::printf("world frame: %s (reference camera %d)\n", r.world_frame.c_str(), r.reference_camera);
  std::printf("\n%-6s %10s %10s %10s %10s %8s %8s %9s %9s %9s %6s\n", "camera", "x (m)", "y (m)",
              "z (m)", "rms (px)", "obs", "partial", "std x mm", "std y mm", "std z mm", "parent");
  for (int c = 0; c < r.num_cameras; ++c) {
    const CameraCalibration& cc = r.cameras[c];
    if (!cc.calibrated) {
      std::printf("cam%-3d not calibrated: %s\n", c, cc.reason.c_str());
      continue;
    }
    const Eigen::Vector3d p = cc.cam_from_world.Center();
    const Eigen::Vector3d s = cc.position_std * 1e3;
    std::printf("cam%-3d %10.4f %10.4f %10.4f %10.4f %8d %8d %9.3f %9.3f %9.3f %6d\n", c, p.x(),
                p.y(), p.z(), cc.rms_px, cc.observations, cc.partial_observations, s.x(), s.y(),
                s.z(), cc.dijkstra_parent);
  }
  std::printf(
      "\nreprojection RMS %.4f px (2-D distance; %.4f px per coordinate), %d observations"
      " (%d from partially seen wands), %d wand frames, %zu outliers\n",
      r.reprojection_rms, r.reprojection_rms_coord, r.num_observations, r.num_partial_observations,
      r.num_wand_frames, r.outliers.size());
  if (r.num_points > 0) std::printf("unpaired points (points.csv) used: %d\n", r.num_points);
  std::printf("initial poses:");
  for (int c = 0; c < r.num_cameras; ++c)
    if (!r.cameras[c].init.empty()) std::printf("\n  cam%d: %s", c, r.cameras[c].init.c_str());
  std::printf("\n");
  std::printf("wand length error eps_d %.4f mm RMS over %d frames; pixel sigma estimate %.4f px\n",
              r.wand_length_rms * 1e3, r.wand_length_frames, r.sigma_px);
  if (!r.triangle_errors.empty()) {
    std::printf("floor triangle eps_e:");
    for (size_t k = 0; k < r.triangle_errors.size(); ++k)
      std::printf(" %s %.3f mm", k < r.triangle_names.size() ? r.triangle_names[k].c_str() : "?",
                  r.triangle_errors[k] * 1e3);
    std::printf("; reprojection RMS %.4f px\n", r.triangle_rms_px);
  }
  std::printf("time:");
  double total = 0;
  for (const auto& [stage, s] : r.stage_seconds) {
    std::printf(" %s %.3f s;", stage.c_str(), s);
    total += s;
  }
  std::printf(" total %.3f s\n", total);
}

// "3,5" or "cam3,cam5" (indices, or the names camN of the camera files)
// into indices.
bool ParseCameraList(const std::string& text, const std::vector<Camera>& cameras,
                     std::vector<int>* out, std::string* error) {
  out->clear();
  size_t begin = 0;
  while (begin <= text.size()) {
    const size_t end = std::min(text.find(',', begin), text.size());
    const std::string item = text.substr(begin, end - begin);
    int index = -1;
    const std::string digits = item.rfind("cam", 0) == 0 ? item.substr(3) : item;
    if (!digits.empty() && digits.find_first_not_of("0123456789") == std::string::npos &&
        digits.size() < 9)
      index = std::stoi(digits);
    if (index < 0 || index >= static_cast<int>(cameras.size())) {
      *error = "'" + item + "' is not a camera (0.." + std::to_string(cameras.size() - 1) +
               " or cam0..)";
      return false;
    }
    if (std::find(out->begin(), out->end(), index) == out->end()) out->push_back(index);
    begin = end + 1;
  }
  return true;
}

int RunCalibrate(int argc, char** argv) {
  std::string dataset_dir, output, log_path, cameras_dir, wand_path, from_path, camera_list;
  CalibrateOptions opt;
  UnsyncOptions unsync_opt;
  bool unsynchronized = false;
  bool quiet = false;
  ArgParser args("vsncal calibrate", argc, argv);
  while (args.Next()) {
    std::string mode;
    if (args.Is("-h", "--help")) {
      Usage(stdout);
      return kExitOk;
    } else if (args.Is("-o", "--output")) {
      if (!args.Value(&output)) return kExitUsage;
    } else if (args.Is("--ref")) {
      if (!args.Int(&opt.reference_camera, 0, 100000, "a camera index")) return kExitUsage;
    } else if (args.Is("--threads")) {
      if (!args.Int(&opt.num_threads, 1, 1024)) return kExitUsage;
    } else if (args.Is("--refine-intrinsics")) {
      // An optional mode: focal | focal,center | center | distortion | all
      // (comma-separated); alone it means all.
      if (!args.OptionalValue(
              &mode, [](const std::string& m) { return vsn::ParseIntrinsicsMask(m, nullptr); }) ||
          mode.empty())
        mode = "all";
      if (!vsn::ParseIntrinsicsMask(mode, &opt.refine_intrinsics))
        return args.Usage("--refine-intrinsics: '" + mode +
                          "' is not focal, focal,center, all (or center, distortion)");
    } else if (args.Is("--fallback-pairwise")) {
      opt.fallback_pairwise = true;
    } else if (args.Is("--ceres-ba")) {
      opt.ceres_ba = true;
    } else if (args.Is("--no-partial")) {
      opt.use_partial = false;
    } else if (args.Is("--unsynchronized")) {
      unsynchronized = true;
    } else if (args.Is("--time-rates")) {
      unsync_opt.estimate_rates = true;
    } else if (args.Is("--quiet")) {
      quiet = true;
    } else if (args.Is("--verbose")) {
      opt.verbose = true;
    } else if (args.Is("--log")) {
      if (!args.Value(&log_path)) return kExitUsage;
    } else if (args.Is("--from")) {
      if (!args.Value(&from_path)) return kExitUsage;
    } else if (args.Is("--cameras")) {
      if (!args.Value(&cameras_dir)) return kExitUsage;
    } else if (args.Is("--wand")) {
      if (!args.Value(&wand_path)) return kExitUsage;
    } else if (args.Positional() && dataset_dir.empty()) {
      dataset_dir = args.arg();
    } else {
      return args.Unknown();
    }
  }
  if (args.failed()) return kExitUsage;
  if (output.empty()) {
    return args.Usage("-o calibration.yaml is required");
  }
  // With --from and a dataset folder, --cameras is the list to re-solve
  // (with --log it stays the camera folder).
  if (!from_path.empty() && log_path.empty()) std::swap(camera_list, cameras_dir);
  std::vector<std::string> inputs = {log_path, wand_path, cameras_dir, from_path};
  if (!dataset_dir.empty())
    for (const auto& f : DatasetInputPaths(dataset_dir)) inputs.push_back(f);
  const std::string named = InputNamedBy(output, inputs);
  if (!named.empty()) {
    std::fprintf(stderr, "vsncal calibrate: -o %s is an input (%s); nothing written\n",
                 output.c_str(), named.c_str());
    return 1;
  }
  ExitOnInterrupt("vsncal calibrate");  // nothing is written before the end
  Dataset ds;
  std::string err;
  if (!log_path.empty()) {
    if (!dataset_dir.empty()) {
      return args.Usage("give a dataset folder or --log, not both");
    }
    if (cameras_dir.empty() || wand_path.empty()) {
      return args.Usage("--log needs --cameras DIR and --wand wand.yaml");
    }
    std::vector<Camera> cameras;
    WandSpec wand;
    if (!ReadCameraFolder(cameras_dir, &cameras, &err) || !ReadWandFile(wand_path, &wand, &err)) {
      std::fprintf(stderr, "vsncal calibrate: %s\n", err.c_str());
      return 1;
    }
    CaptureStats stats;
    CaptureOptions capture_opt;
    capture_opt.unsynchronized = unsynchronized;  // the log's frames kept per camera, with t
    if (!DatasetFromLog(log_path, cameras, wand, capture_opt, &ds, &stats, &err)) {
      std::fprintf(stderr, "vsncal calibrate: %s\n", err.c_str());
      return 1;
    }
    if (!quiet) std::printf("log %s: %s\n", log_path.c_str(), SummaryLine(stats).c_str());
    if (quiet && stats.input.log_bad_spans > 0)
      std::fprintf(stderr, "vsncal calibrate: %s: %s\n", log_path.c_str(),
                   LogDamageText(stats.input).c_str());
  } else {
    if (dataset_dir.empty()) {
      return args.Usage("a dataset folder (or --log) is required");
    }
    // The pre-flight check (vsncal check) first: its problems and warnings
    // are printed; calibrate's own checks decide.
    DatasetCheck check;
    CheckDataset(dataset_dir, DatasetCheckOptions(), &check);
    for (const auto& p : check.problems)
      std::fprintf(stderr, "vsncal check: PROBLEM: %s\n", p.c_str());
    for (const auto& w : check.warnings)
      std::fprintf(stderr, "vsncal check: warning: %s\n", w.c_str());
    if (!ReadDataset(dataset_dir, &ds, &err)) {
      std::fprintf(stderr, "vsncal calibrate: %s\n", err.c_str());
      return 1;
    }
  }
  if (!from_path.empty()) {
    auto from = std::make_shared<CalibrationResult>();
    if (!ReadCalibration(from_path, from.get(), &err)) {
      std::fprintf(stderr, "vsncal calibrate: --from: %s\n", err.c_str());
      return 1;
    }
    if (from->num_cameras != static_cast<int>(ds.cameras.size())) {
      std::fprintf(stderr, "vsncal calibrate: --from %s has %d cameras, the dataset %zu\n",
                   from_path.c_str(), from->num_cameras, ds.cameras.size());
      return 1;
    }
    if (!camera_list.empty() && !ParseCameraList(camera_list, ds.cameras, &opt.recalibrate, &err))
      return args.Usage("--cameras: " + err);
    opt.from = std::move(from);
    opt.from_name = from_path;
  }
  if (opt.reference_camera >= static_cast<int>(ds.cameras.size())) {
    std::fprintf(stderr, "vsncal calibrate: --ref %d: the dataset has %zu cameras\n",
                 opt.reference_camera, ds.cameras.size());
    return 1;
  }
  CalibrationResult result;
  opt.progress = !quiet;
  UnsyncReport unsync_report;
  if (unsynchronized && !ds.has_time) {
    std::fprintf(stderr,
                 "vsncal calibrate: --unsynchronized: %s/blobs.csv has no t column (header "
                 "frame,camera,u,v,t)\n",
                 dataset_dir.c_str());
    return 1;
  }
  if (unsynchronized ? !CalibrateUnsynchronized(ds, opt, unsync_opt, &result, &unsync_report, &err)
                     : !Calibrate(ds, opt, &result, &err)) {
    std::fprintf(stderr, "vsncal calibrate: %s\n", err.c_str());
    return 1;
  }
  if (unsynchronized && !quiet) {
    std::printf("clocks (t_ref = (1 + rate) t + offset; reference cam%d, frame period %.6f s):\n",
                opt.reference_camera, unsync_report.period_s);
    for (int c = 0; c < result.num_cameras; ++c) {
      const CameraCalibration& cc = result.cameras[c];
      if (!cc.has_time) {
        std::printf("  cam%d: no offset found\n", c);
        continue;
      }
      std::printf(
          "  cam%d: coarse %+.6f s, offset %+.7f s (std %.2g s), rate %+.2f ppm (std %.2g)\n", c,
          unsync_report.coarse[c].offset_s, cc.time_offset_s, cc.time_offset_std_s,
          cc.time_rate * 1e6, cc.time_rate_std * 1e6);
    }
  }
  DefaultInterrupts();  // the file is written whole (atomically) or not at all
  CalibrationOutcome outcome;
  if (!WriteCalibrationOutcome(output, result, &outcome, &err)) {
    std::fprintf(stderr, "vsncal calibrate: %s\n", err.c_str());
    return 1;
  }
  if (!result.usable) {
    std::fprintf(stderr, "vsncal calibrate: no usable calibration: %s\n", result.why.c_str());
  }
  if (!quiet) {
    PrintTables(result);
    std::printf("wrote %s\n", output.c_str());
    // The verdict: good / usable / poor, per camera pass / warn / fail with
    // the next step (the same in calibration.yaml and the report).
    std::printf("verdict: %s\n", outcome.Text().c_str());
  }
  for (const auto& p : outcome.problems) std::fprintf(stderr, "vsncal calibrate: %s\n", p.c_str());
  return outcome.exit_status;
}

const bool kRegistered = RegisterCommand(
    {"calibrate", "calibrate a network from a dataset folder or an LCM log", &RunCalibrate});

}  // namespace
}  // namespace vsn
