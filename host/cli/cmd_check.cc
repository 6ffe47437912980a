// vsncal check: the pre-flight check of a dataset folder (host/lib/calib/dataset_check.h).
#include <cstdio>
#include <string>

#include "host/cli/command.h"
#include "host/lib/util/args.h"
#include "host/lib/calib/dataset_check.h"

namespace vsn {
namespace {

void Usage(FILE* out) {
  std::fprintf(out,
               "usage: vsncal check DATASET_DIR [--quiet]\n\n"
               "Checks a dataset folder before a calibration, with numbers: camera files and\n"
               "their numbering, image sizes against the blobs, frames, duplicate rows, the\n"
               "wand (frames with its number of blobs, whole wand identified, the AB:BC\n"
               "spacing seen in the images against wand.yaml), whole-wand frames per camera\n"
               "and shared per pair, cameras without a partner, stale files.\n"
               "  --quiet   only the problems, the warnings and the closing line\n"
               "exit status: 0 no problem (warnings may be printed); 1 problems that stop a\n"
               "calibration (each named on a PROBLEM line); 2 bad usage.\n");
}

int RunCheck(int argc, char** argv) {
  std::string dir;
  bool quiet = false;
  ArgParser args("vsncal check", argc, argv);
  while (args.Next()) {
    if (args.Is("-h", "--help")) {
      Usage(stdout);
      return kExitOk;
    } else if (args.Is("--quiet")) {
      quiet = true;
    } else if (args.Positional() && dir.empty()) {
      dir = args.arg();
    } else {
      return args.Unknown();
    }
  }
  if (args.failed()) return kExitUsage;
  if (dir.empty()) return args.Usage("a dataset folder is required");
  DatasetCheck check;
  const bool ok = CheckDataset(dir, DatasetCheckOptions(), &check);
  for (size_t i = 0; i < check.lines.size(); ++i) {
    const std::string& line = check.lines[i];
    const bool flagged = line.rfind("PROBLEM: ", 0) == 0 || line.rfind("warning: ", 0) == 0;
    if (!quiet || flagged || i + 1 == check.lines.size()) std::printf("%s\n", line.c_str());
  }
  return ok ? kExitOk : kExitError;
}

const bool kRegistered = RegisterCommand(
    {"check", "pre-flight check of a dataset folder (numbers, problems, warnings)", &RunCheck});

}  // namespace
}  // namespace vsn
