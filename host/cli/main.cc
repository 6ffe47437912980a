// vsncal: calibration of visual sensor networks. `vsncal COMMAND --help`.
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <exception>

#include <glog/logging.h>

#include "host/cli/command.h"

namespace vsn {

namespace {
std::vector<Command>& Registry() {
  static std::vector<Command> commands;
  return commands;
}
}  // namespace

bool RegisterCommand(const Command& command) {
  Registry().push_back(command);
  return true;
}

const std::vector<Command>& Commands() {
  auto& r = Registry();
  std::sort(r.begin(), r.end(),
            [](const Command& a, const Command& b) { return std::strcmp(a.name, b.name) < 0; });
  return r;
}

}  // namespace vsn

static void PrintUsage(FILE* out) {
  std::fprintf(out,
               "usage: vsncal COMMAND [options]   (vsncal COMMAND --help for its options)\n\n"
               "Calibration of networks of synchronized IR cameras from a wand.\n\ncommands:\n");
  for (const auto& c : vsn::Commands()) std::fprintf(out, "  %-12s %s\n", c.name, c.summary);
}

int main(int argc, char** argv) {
  // Ceres logs a failed solve through glog at ERROR level; every caller
  // reports its solver's failures itself, so only fatal messages remain.
  FLAGS_minloglevel = google::GLOG_FATAL;
  google::InitGoogleLogging(argv[0]);
  if (argc < 2) {
    PrintUsage(stderr);
    return 2;
  }
  if (!std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h") ||
      !std::strcmp(argv[1], "help")) {
    PrintUsage(stdout);
    return 0;
  }
  for (const auto& c : vsn::Commands()) {
    if (!std::strcmp(argv[1], c.name)) {
      try {
        return c.run(argc - 1, argv + 1);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "vsncal %s: error: %s\n", c.name, e.what());
        return 1;
      }
    }
  }
  std::fprintf(stderr, "vsncal: unknown command '%s'\n", argv[1]);
  PrintUsage(stderr);
  return 2;
}
