// vsncal report: a calibration as one self-contained HTML page
// (host/lib/report/report.h).
#include <cstdio>
#include <cstdlib>
#include <string>

#include <sys/stat.h>

#include "host/cli/command.h"
#include "host/lib/util/args.h"
#include "host/lib/report/report.h"

namespace vsn {
namespace {

void PrintHelp(FILE* out) {
  std::fprintf(
      out,
      "usage: vsncal report CALIBRATION.yaml [DATASET_DIR] -o REPORT.html [options]\n\n"
      "Writes one self-contained HTML page (inline SVG, no scripts, nothing fetched\n"
      "from the network): the vision graph and its adjacency matrix, the camera layout\n"
      "from above and from the side, the per-camera table (against the simulator's\n"
      "truth when DATASET_DIR/truth exists), each camera's image with its wand\n"
      "observations, coverage (wand markers only, on capture's grid) and magnified\n"
      "residuals, histograms of the residuals and of the wand-length errors, and the\n"
      "rejected outliers. Parts whose inputs are missing are skipped with a note.\n"
      "DATASET_DIR must be of the calibrated network (same cameras and image sizes).\n"
      "  -o FILE          the page to write (atomically)\n"
      "  --developer      also the developer panels: the noise sweep of `make bench`\n"
      "                   and the k-means++ point selection rings\n"
      "  --bench FILE     noise-sweep JSON (implies --developer; default with --developer:\n"
      "                   build/bench/calibrate_noise.json or build/bench/*noise*.json)\n"
      "  --title TEXT     page title\n"
      "  --tolerance PX   triangulation match tolerance for residuals (default 3 px,\n"
      "                   or 6x the calibration's RMS if larger)\n"
      "  --calib-dir DIR  where vsncal track wrote calibration-NNNN.yaml (its --calib-dir;\n"
      "                   default: CALIBRATION's folder): the history section, each\n"
      "                   generation's time, changed cameras and how far they moved\n"
      "  --quiet          no progress lines on stderr (one per stage by default)\n"
      "The page leads with calibrate's verdict (good / usable / poor) and the cameras\n"
      "that did not pass, worst first, each with its next step.\n");
}

int RunReport(int argc, char** argv) {
  std::string calibration, dataset, output;
  ReportOptions options;
  options.progress = true;
  bool quiet = false;
  ArgParser args("vsncal report", argc, argv);
  auto usage = [&](const std::string& msg) { return args.Usage(msg); };
  while (args.Next()) {
    if (args.Is("--help", "-h")) {
      PrintHelp(stdout);
      return kExitOk;
    } else if (args.Is("-o", "--output")) {
      if (!args.Value(&output, "a file")) return kExitUsage;
    } else if (args.Is("--quiet")) {
      quiet = true;
      options.progress = false;
    } else if (args.Is("--developer")) {
      options.developer = true;
    } else if (args.Is("--bench")) {
      if (!args.Value(&options.bench_json, "a file")) return kExitUsage;
      options.developer = true;
    } else if (args.Is("--calib-dir")) {
      if (!args.Value(&options.calib_dir, "a folder")) return kExitUsage;
    } else if (args.Is("--title")) {
      if (!args.Value(&options.title, "a text")) return kExitUsage;
    } else if (args.Is("--tolerance")) {
      if (!args.Double(&options.match_tolerance_px, ArgParser::kAboveZero, ArgParser::kInf,
                       "a positive number of pixels"))
        return kExitUsage;
    } else if (args.Positional() && calibration.empty()) {
      calibration = args.arg();
    } else if (args.Positional() && dataset.empty()) {
      dataset = args.arg();
    } else if (args.Positional()) {
      return usage("too many arguments ('" + args.arg() + "')");
    } else {
      return args.Unknown();
    }
  }
  if (args.failed()) return kExitUsage;
  if (calibration.empty()) return usage("no calibration file given");
  if (output.empty()) return usage("no output file given (-o REPORT.html)");
  struct stat st;
  if (!options.calib_dir.empty() &&
      (stat(options.calib_dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))) {
    std::fprintf(stderr, "vsncal report: --calib-dir %s: not a folder\n",
                 options.calib_dir.c_str());
    return kExitUsage;
  }
  std::string error;
  if (!WriteReport(calibration, dataset, output, &error, options)) {
    std::fprintf(stderr, "vsncal report: %s\n", error.c_str());
    return 1;
  }
  if (!quiet) std::printf("vsncal report: wrote %s\n", output.c_str());
  return 0;
}

const bool kRegistered =
    RegisterCommand({"report", "the calibration as a self-contained HTML page", &RunReport});

}  // namespace
}  // namespace vsn
