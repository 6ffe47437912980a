// vsncal report: a calibration as one self-contained HTML page
// (host/lib/report.h).
#include <cstdio>
#include <cstdlib>
#include <string>

#include "host/cli/command.h"
#include "host/lib/report.h"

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
      "  --quiet          no progress lines on stderr (one per stage by default)\n"
      "The page leads with calibrate's verdict (good / usable / poor) and the cameras\n"
      "that did not pass, worst first, each with its next step.\n");
}

int RunReport(int argc, char** argv) {
  std::string calibration, dataset, output;
  ReportOptions options;
  options.progress = true;
  bool quiet = false;
  auto usage = [](const std::string& msg) {
    std::fprintf(stderr, "vsncal report: %s (see --help)\n", msg.c_str());
    return 2;
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](std::string* v) {
      if (i + 1 >= argc) return false;
      *v = argv[++i];
      return true;
    };
    std::string v;
    if (a == "--help" || a == "-h") {
      PrintHelp(stdout);
      return 0;
    } else if (a == "-o" || a == "--output") {
      if (!value(&output)) return usage(a + " needs a file");
    } else if (a == "--quiet") {
      quiet = true;
      options.progress = false;
    } else if (a == "--developer") {
      options.developer = true;
    } else if (a == "--bench") {
      if (!value(&options.bench_json)) return usage(a + " needs a file");
      options.developer = true;
    } else if (a == "--title") {
      if (!value(&options.title)) return usage(a + " needs a text");
    } else if (a == "--tolerance") {
      char* end = nullptr;
      if (!value(&v)) return usage(a + " needs a number");
      options.match_tolerance_px = std::strtod(v.c_str(), &end);
      if (*end != '\0' || !(options.match_tolerance_px > 0))
        return usage(a + " needs a positive number of pixels");
    } else if (!a.empty() && a[0] == '-') {
      return usage("unknown option '" + a + "'");
    } else if (calibration.empty()) {
      calibration = a;
    } else if (dataset.empty()) {
      dataset = a;
    } else {
      return usage("too many arguments ('" + a + "')");
    }
  }
  if (calibration.empty()) return usage("no calibration file given");
  if (output.empty()) return usage("no output file given (-o REPORT.html)");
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
