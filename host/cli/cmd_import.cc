// vsncal import: other tools' wand recordings into the interchange dataset
// folder. `import dltdv`: DLTdv / easyWand / Argus xypts CSV files and
// easyWand's camera profile (host/lib/io/interop_dltdv.h, docs/interop.md).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "host/cli/command.h"
#include "host/lib/util/args.h"
#include "host/lib/dataset/dataset.h"
#include "host/lib/io/interop_dltdv.h"
#include "host/lib/util/io_util.h"
#include "host/lib/util/path_util.h"

namespace vsn {
namespace {

void PrintHelp(FILE* out) {
  std::fprintf(
      out,
      "usage: vsncal import dltdv --xypts WAND_xypts.csv --profile cameras.txt --wand-length M\n"
      "                           [--background BKGD_xypts.csv] [--origin top-left|bottom-left]\n"
      "                           -o DATASET_DIR [--force] [--quiet]\n\n"
      "Converts a DLTdv / easyWand / Argus wand recording into a dataset folder for\n"
      "`vsncal calibrate` (cameras/cam<i>.yaml, blobs.csv, wand.yaml, points.csv).\n"
      "  --xypts FILE        the wand's points: pt1 and pt2 are its two ends; columns\n"
      "                      pt1_cam1_X,pt1_cam1_Y,pt1_cam2_X,...; NaN where missing;\n"
      "                      1-based pixels; one row per frame (frame = row from 0)\n"
      "  --profile FILE      easyWand camera profile: camera focal width height ppx ppy\n"
      "                      model k1 k2 t1 t2 k3, one camera a line\n"
      "  --wand-length M     distance between the two wand ends (metres)\n"
      "  --background FILE   unpaired background points (same columns, any number of\n"
      "                      points); each row-point seen by >= 2 cameras becomes a point\n"
      "  --origin O          top-left (DLTdv 8, default): y down from the top;\n"
      "                      bottom-left (DLTdv 5-7): y up from the bottom\n"
      "  -o DIR              the dataset folder to write (refused when not empty)\n"
      "  --force             replace the dataset files in a non-empty DIR\n"
      "  --quiet             no summary line\n"
      "Pixels become OpenCV's ((0,0) = centre of the top-left pixel): u = x - 1 and\n"
      "v = y - 1 (top-left) or v = height - y (bottom-left); see docs/interop.md.\n");
}

int RunImport(int argc, char** argv) {
  ArgParser args("vsncal import", argc, argv, 2);
  auto usage = [&](const std::string& msg) { return args.Usage(msg); };
  if (argc >= 2 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h")) {
    PrintHelp(stdout);
    return kExitOk;
  }
  if (argc < 2) return usage("give a source format: dltdv");
  const std::string format = argv[1];
  if (format != "dltdv") return usage("unknown source format '" + format + "' (known: dltdv)");
  std::string xypts, profile, background, out_dir;
  DltdvImportOptions options;
  bool have_length = false, force = false, quiet = false;
  while (args.Next()) {
    std::string v;
    if (args.Is("--help", "-h")) {
      PrintHelp(stdout);
      return kExitOk;
    } else if (args.Is("--xypts")) {
      if (!args.Value(&xypts, "a file")) return kExitUsage;
    } else if (args.Is("--profile")) {
      if (!args.Value(&profile, "a file")) return kExitUsage;
    } else if (args.Is("--background")) {
      if (!args.Value(&background, "a file")) return kExitUsage;
    } else if (args.Is("--wand-length")) {
      if (!args.Double(&options.wand_length, ArgParser::kAboveZero, ArgParser::kInf,
                       "a length in metres > 0"))
        return kExitUsage;
      have_length = true;
    } else if (args.Is("--origin")) {
      if (!args.Value(&v, "top-left or bottom-left")) return kExitUsage;
      if (v == "top-left")
        options.origin = DltdvOrigin::kTopLeft;
      else if (v == "bottom-left")
        options.origin = DltdvOrigin::kBottomLeft;
      else
        return usage("--origin '" + v + "': top-left or bottom-left");
    } else if (args.Is("-o", "--output")) {
      if (!args.Value(&out_dir, "a folder")) return kExitUsage;
    } else if (args.Is("--force")) {
      force = true;
    } else if (args.Is("--quiet")) {
      quiet = true;
    } else {
      return args.Unknown();
    }
  }
  if (args.failed()) return kExitUsage;
  if (xypts.empty()) return usage("--xypts is required");
  if (profile.empty()) return usage("--profile is required");
  if (!have_length) return usage("--wand-length is required (metres)");
  if (out_dir.empty()) return usage("-o is required");

  auto refuse = [](const std::string& msg) {
    std::fprintf(stderr, "vsncal import: %s; nothing written\n", msg.c_str());
    return 1;
  };
  const std::vector<std::string> inputs = {xypts, profile, background};
  for (const auto& f : DatasetInputPaths(out_dir)) {
    const std::string hit = InputNamedBy(f, inputs);
    if (!hit.empty()) return refuse("the input " + hit + " is in the output folder's place " + f);
  }
  const std::vector<std::string> stale = ListFolder(out_dir);
  if (!stale.empty() && !force)
    return refuse(out_dir + " is not empty (" + JoinNames(stale) +
                  "): give --force to replace the dataset in it, or another -o");

  Dataset dataset;
  DltdvImportSummary summary;
  std::string error;
  if (!ImportDltdv(xypts, profile, background, options, &dataset, &summary, &error))
    return refuse(error);

  if (!WriteDataset(out_dir, dataset, &error)) {
    std::fprintf(stderr, "vsncal import: %s\n", error.c_str());
    return 1;
  }
  if (force) {
    // Files of an earlier dataset that this one did not overwrite (removed
    // only after the new one is in place).
    std::vector<std::string> left = {"triangle.csv", "triangle.yaml"};
    if (dataset.points.empty()) left.push_back("points.csv");
    for (const auto& n : left) std::remove((out_dir + "/" + n).c_str());
    for (size_t k = dataset.cameras.size();
         FileExists(out_dir + "/cameras/cam" + std::to_string(k) + ".yaml"); ++k)
      std::remove((out_dir + "/cameras/cam" + std::to_string(k) + ".yaml").c_str());
  }
  if (!quiet)
    std::printf(
        "wrote %s: %zu cameras, %d frames, %d wand blobs (%d camera-frames with both ends), "
        "%d background points (%d observations; %d seen by one camera left out)\n",
        out_dir.c_str(), dataset.cameras.size(), summary.frames, summary.wand_blobs,
        summary.full_views, summary.points, summary.point_observations, summary.single_view_points);
  return 0;
}

const bool kRegistered = RegisterCommand(
    {"import", "a DLTdv/easyWand/Argus wand recording -> dataset folder", &RunImport});

}  // namespace
}  // namespace vsn
