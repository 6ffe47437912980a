// vsncal crb: the Cramér-Rao bound of the camera centres of a simulated
// dataset (host/lib/calib/crb.h), from its truth folder.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "host/cli/command.h"
#include "host/lib/util/args.h"
#include "host/lib/calib/crb.h"
#include "host/lib/dataset/dataset.h"
#include "host/lib/util/io_util.h"
#include "host/lib/calib/unsync.h"

namespace vsn {
namespace {

void Usage(FILE* out) {
  std::fprintf(
      out,
      "usage: vsncal crb DATASET_DIR --sigma PX [--ref N] [--frames full|any]\n"
      "                  [--free-intrinsics focal|focal,center|all] [--no-points]\n"
      "       vsncal crb DATASET_DIR --sigma PX --unsynchronized [--ref N] [--time-rates]\n\n"
      "The Cramer-Rao bound of every camera centre (reference camera fixed, scale\n"
      "from the wand) for pixel noise PX per coordinate, from DATASET_DIR/truth:\n"
      "the Jacobian of the global bundle adjustment at the true poses, wand\n"
      "positions and (with points.csv and truth/points.csv) unpaired points, the\n"
      "wand frames and points marginalised.\n"
      "  --frames full   frames where >= 2 cameras see the whole wand (default)\n"
      "  --frames any    frames whose labelled observations come from >= 2 cameras\n"
      "                  and give more than 5 scalars (--all-frames: the same)\n"
      "  --free-intrinsics focal|focal,center|all\n"
      "                  every camera's fx, fy / and cx, cy / every parameter free\n"
      "                  too, at the true intrinsics (truth/cameras/ when present),\n"
      "                  no prior; prints their bounds\n"
      "  --no-points     leave points.csv out\n"
      "  --unsynchronized\n"
      "                  free-running cameras (blobs.csv with t): the bound of the\n"
      "                  continuous-time bundle adjustment of `calibrate --unsynchronized`,\n"
      "                  time offsets (--time-rates: and rates) among its parameters, at\n"
      "                  the truth (reached by solving the labelled blobs at their true\n"
      "                  positions, truth/blobs_labelled.csv's u_true, v_true; refused when\n"
      "                  that solution's centres are off the truth); prints the offsets'\n"
      "                  bounds too\n");
}

// `--unsynchronized`: the continuous-time problem's bound (unsync.h UnsyncCrb).
// The per-camera bounds on the centres (mm, in the reference camera's frame)
// and their RMS over the non-reference cameras; with offset_std_s (seconds)
// also each camera's time-offset bound, in seconds and in periods.
void PrintCentreTable(const std::vector<Eigen::Matrix3d>& cov_ref,
                      const std::vector<double>* offset_std_s = nullptr, double period_s = 0) {
  std::printf("%-6s %10s %10s %10s %12s", "camera", "std x mm", "std y mm", "std z mm",
              "3-D rms mm");
  if (offset_std_s) std::printf(" %14s %10s", "offset std s", "periods");
  std::printf("\n");
  double sum = 0;
  for (size_t c = 0; c < cov_ref.size(); ++c) {
    const Eigen::Vector3d s = cov_ref[c].diagonal().cwiseMax(0).cwiseSqrt() * 1e3;
    const double rms = std::sqrt(std::max(0.0, cov_ref[c].trace()));
    sum += rms * rms;
    std::printf("cam%-3zu %10.4f %10.4f %10.4f %12.4f", c, s.x(), s.y(), s.z(), rms * 1e3);
    if (offset_std_s)
      std::printf(" %14.3e %10.4f", (*offset_std_s)[c], (*offset_std_s)[c] / period_s);
    std::printf("\n");
  }
  std::printf("RMS over non-reference cameras: %.4f mm (in the reference camera's frame)\n",
              std::sqrt(sum / std::max<size_t>(1, cov_ref.size() - 1)) * 1e3);
}

int UnsynchronizedCrb(const std::string& dir, double sigma, int ref, bool time_rates) {
  Dataset ds, twin;
  TruthFolder truth;
  std::string err;
  if (!ReadDataset(dir, &ds, &err) || !ReadTruthFolder(dir + "/truth", true, &truth, &err)) {
    std::fprintf(stderr, "vsncal crb: %s\n", err.c_str());
    return 1;
  }
  if (!ds.has_time) {
    std::fprintf(stderr,
                 "vsncal crb: --unsynchronized: %s/blobs.csv has no t column (header "
                 "frame,camera,u,v,t)\n",
                 dir.c_str());
    return 1;
  }
  if (truth.labelled_true.empty()) {
    std::fprintf(
        stderr, "vsncal crb: --unsynchronized: %s/truth/blobs_labelled.csv has no u_true, v_true\n",
        dir.c_str());
    return 1;
  }
  if (ref < 0 || ref >= static_cast<int>(ds.cameras.size())) {
    std::fprintf(stderr, "vsncal crb: --ref %d: the dataset has %zu cameras\n", ref,
                 ds.cameras.size());
    return 1;
  }
  if (!truth.cameras.empty()) ds.cameras = truth.cameras;
  if (!NoiseFreeTwin(ds, truth.labelled_true, &twin, &err)) {
    std::fprintf(stderr, "vsncal crb: %s\n", err.c_str());
    return 1;
  }
  CalibrateOptions opt;
  opt.reference_camera = ref;
  UnsyncOptions uo;
  uo.estimate_rates = time_rates;
  UnsyncReport rep;
  double gap = 0;
  if (!UnsyncCrb(twin, truth.cam_from_world, opt, uo, sigma, &rep, &gap, &err)) {
    std::fprintf(stderr, "vsncal crb: --unsynchronized: %s\n", err.c_str());
    return 1;
  }
  double smallest = 1e300;
  for (size_t c = 0; c < rep.centre_cov_ref.size(); ++c)
    if (static_cast<int>(c) != ref)
      smallest = std::min(smallest, std::sqrt(std::max(0.0, rep.centre_cov_ref[c].trace())));
  // The linearisation point must be the truth: a centre off by more than a
  // tenth of the smallest bound would make the bound another problem's.
  if (gap > 0.1 * smallest) {
    std::fprintf(stderr,
                 "vsncal crb: --unsynchronized: the noise-free solution is %.4f mm from the "
                 "truth (bound %.4f mm): no bound\n",
                 gap * 1e3, smallest * 1e3);
    return 1;
  }
  std::printf(
      "Cramer-Rao bound, unsynchronized, sigma %.3f px, reference camera %d: period %.6f s, "
      "%d spline control points, %d observations%s; noise-free solution %.2g mm from the truth\n",
      sigma, ref, rep.period_s, rep.num_nodes, rep.num_observations,
      time_rates ? ", rates free" : "", gap * 1e3);
  PrintCentreTable(rep.centre_cov_ref, &rep.offset_std_s, rep.period_s);
  return 0;
}

int RunCrb(int argc, char** argv) {
  std::string dir;
  double sigma = -1;
  int ref = 0;
  CrbFrames frames = CrbFrames::kFull;
  FreeIntrinsics free;
  bool use_points = true;
  bool unsynchronized = false, time_rates = false;
  ArgParser args("vsncal crb", argc, argv);
  while (args.Next()) {
    std::string v;
    if (args.Is("-h", "--help")) {
      Usage(stdout);
      return kExitOk;
    } else if (args.Is("--sigma")) {
      if (!args.Double(&sigma, ArgParser::kAboveZero, ArgParser::kInf, "PX > 0")) return kExitUsage;
    } else if (args.Is("--ref")) {
      if (!args.Int(&ref, 0, 100000, "a camera index")) return kExitUsage;
    } else if (args.Is("--all-frames")) {
      frames = CrbFrames::kAny;
    } else if (args.Is("--frames")) {
      if (!args.Value(&v, "full or any")) return kExitUsage;
      if (v == "full") {
        frames = CrbFrames::kFull;
      } else if (v == "any") {
        frames = CrbFrames::kAny;
      } else {
        return args.Usage("--frames " + v + ": expected full or any");
      }
    } else if (args.Is("--free-intrinsics")) {
      if (!args.Value(&v, "focal, focal,center or all")) return kExitUsage;
      if (!ParseFreeIntrinsics(v, &free))
        return args.Usage("--free-intrinsics " + v + ": expected focal, focal,center or all");
    } else if (args.Is("--no-points")) {
      use_points = false;
    } else if (args.Is("--unsynchronized")) {
      unsynchronized = true;
    } else if (args.Is("--time-rates")) {
      time_rates = true;
    } else if (args.Positional() && dir.empty()) {
      dir = args.arg();
    } else {
      return args.Unknown();
    }
  }
  if (args.failed()) return kExitUsage;
  if (dir.empty()) return args.Usage("a dataset folder is required");
  if (!(sigma > 0)) return args.Usage("--sigma PX is required");
  if (time_rates && !unsynchronized) return args.Usage("--time-rates needs --unsynchronized");
  if (unsynchronized && (free.Any() || frames != CrbFrames::kFull || !use_points))
    return args.Usage("--unsynchronized takes none of --frames, --free-intrinsics, --no-points");
  if (unsynchronized) return UnsynchronizedCrb(dir, sigma, ref, time_rates);
  Dataset ds;
  TruthFolder truth;
  std::string err;
  if (!ReadCameraFolder(dir + "/cameras", &ds.cameras, &err) ||
      !ReadWandFile(dir + "/wand.yaml", &ds.wand, &err) ||
      !ReadTruthFolder(dir + "/truth", true, &truth, &err)) {
    std::fprintf(stderr, "vsncal crb: %s\n", err.c_str());
    return 1;
  }
  CrbProblem pb;
  // The bound is at the truth: the true intrinsics when the truth has them.
  pb.cameras = truth.cameras.empty() ? ds.cameras : truth.cameras;
  if (pb.cameras.size() != ds.cameras.size()) {
    std::fprintf(stderr, "vsncal crb: %s/truth/cameras has %zu cameras, the dataset %zu\n",
                 dir.c_str(), pb.cameras.size(), ds.cameras.size());
    return 1;
  }
  pb.cam_from_world = truth.cam_from_world;
  pb.wand = ds.wand;
  pb.frames = truth.wand_frames;
  pb.markers = truth.wand_markers;
  pb.obs = SelectCrbObservations(truth.labelled, ds.wand.markers, frames);
  const std::string points_csv = dir + "/points.csv";
  if (use_points && FileExists(points_csv)) {
    if (truth.points.empty()) {
      std::fprintf(stderr, "vsncal crb: %s without %s/truth/points.csv: points left out\n",
                   points_csv.c_str(), dir.c_str());
    } else if (!ReadPointsCsv(points_csv, ds.cameras, &pb.point_obs, &err)) {
      std::fprintf(stderr, "vsncal crb: %s\n", err.c_str());
      return 1;
    }
    pb.point_ids = truth.point_ids;
    pb.points = truth.points;
  }
  CrbOptions options;
  options.sigma = sigma;
  options.reference = ref;
  options.intrinsics = free;
  CrbResult crb;
  if (!ComputeCrb(pb, options, &crb, &err)) {
    std::fprintf(stderr, "vsncal crb: %s\n", err.c_str());
    return 1;
  }
  std::printf(
      "Cramer-Rao bound, sigma %.3f px, reference camera %d: %d frames (%s), %d points, n %d, "
      "p %d%s\n",
      sigma, ref, crb.num_frames, frames == CrbFrames::kFull ? "full" : "any", crb.num_points,
      crb.num_residuals, crb.num_parameters,
      free.Any() ? (free.all      ? ", all intrinsics free"
                    : free.center ? (free.focal ? ", focal and center free" : ", center free")
                                  : ", focal free")
                 : "");
  PrintCentreTable(crb.center_cov_ref);
  if (free.Any()) {
    // Each free intrinsic parameter: its true value and its bound.
    static const char* const kNames[2][9] = {
        {"fx", "fy", "cx", "cy", "k1", "k2", "k3", "k4", ""},
        {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"}};
    std::printf("intrinsics (true value, bound):\n");
    for (size_t c = 0; c < crb.intrinsic_index.size(); ++c) {
      const int model = pb.cameras[c].model == CameraModelId::kFisheye ? 0 : 1;
      std::printf("cam%-3zu", c);
      for (size_t k = 0; k < crb.intrinsic_index[c].size(); ++k) {
        const int i = crb.intrinsic_index[c][k];
        std::printf(" %s %.6g +- %.4g", kNames[model][i], pb.cameras[c].params[i],
                    std::sqrt(std::max(0.0, crb.intrinsic_cov[c](k, k))));
      }
      std::printf("\n");
    }
  }
  return 0;
}

const bool kRegistered = RegisterCommand(
    {"crb", "Cramer-Rao bound of the camera centres of a simulated dataset", &RunCrb});

}  // namespace
}  // namespace vsn
