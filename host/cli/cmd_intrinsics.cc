// vsncal intrinsics: intrinsic calibration of one camera from checkerboard
// images (see host/lib/calib/intrinsics.h).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include <dirent.h>
#include <sys/stat.h>

#include "host/cli/command.h"
#include "host/lib/util/args.h"
#include "host/lib/calib/intrinsics.h"

namespace vsn {
namespace {

void PrintHelp(FILE* out) {
  std::fprintf(
      out,
      "usage: vsncal intrinsics --board COLSxROWS --square METRES [--model fisheye|plumb_bob]\n"
      "                         [--reject-ratio R] [--coverage CxR] IMAGES... -o cam<i>.yaml\n\n"
      "Calibrates one camera's intrinsics from checkerboard images (PGM 8/16-bit, PNG, JPEG;\n"
      "a folder stands for the images inside it). COLSxROWS counts inner corners, as OpenCV.\n"
      "  --board COLSxROWS  inner corners per row x per column (e.g. 9x6)\n"
      "  --square METRES    side of one square\n"
      "  --model NAME       fisheye (OpenCV Kannala-Brandt, default) or plumb_bob\n"
      "  --reject-ratio R   reject views with RMS above R x the median (default 3)\n"
      "  --coverage CxR     coverage grid size (default 8x6)\n"
      "  -o FILE            output camera file (interchange YAML + calibration record)\n");
}

bool HasImageExtension(const std::string& name) {
  const auto dot = name.rfind('.');
  if (dot == std::string::npos) return false;
  std::string ext = name.substr(dot + 1);
  for (auto& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return ext == "pgm" || ext == "png" || ext == "jpg" || ext == "jpeg" || ext == "pnm" ||
         ext == "ppm" || ext == "bmp" || ext == "tif" || ext == "tiff";
}

// A folder expands to its image files, sorted; a file stays itself.
bool ExpandInputs(const std::vector<std::string>& args, std::vector<std::string>* files,
                  std::string* error) {
  for (const auto& a : args) {
    struct stat st;
    if (stat(a.c_str(), &st) != 0) {
      *error = a + ": no such file or folder";
      return false;
    }
    if (!S_ISDIR(st.st_mode)) {
      files->push_back(a);
      continue;
    }
    const std::unique_ptr<DIR, int (*)(DIR*)> dir(opendir(a.c_str()), &closedir);
    if (!dir) {
      *error = a + ": cannot open folder";
      return false;
    }
    std::vector<std::string> names;
    while (const dirent* e = readdir(dir.get())) {
      const std::string n = e->d_name;
      if (n[0] != '.' && HasImageExtension(n))
        names.push_back(a + (a.back() == '/' ? "" : "/") + n);
    }
    std::sort(names.begin(), names.end());
    if (names.empty()) {
      *error = a + ": folder holds no images (.pgm, .png, .jpg)";
      return false;
    }
    files->insert(files->end(), names.begin(), names.end());
  }
  return true;
}

std::string BaseName(const std::string& path) {
  const auto slash = path.rfind('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

int RunIntrinsics(int argc, char** argv) {
  BoardSpec board;
  bool have_board = false;
  IntrinsicsOptions options;
  std::string output;
  std::vector<std::string> inputs;
  std::string error;
  ArgParser args("vsncal intrinsics", argc, argv);
  auto usage = [&](const std::string& msg) { return args.Usage(msg); };
  while (args.Next()) {
    std::string v;
    if (args.Is("--help", "-h")) {
      PrintHelp(stdout);
      return kExitOk;
    } else if (args.Is("--board")) {
      if (!args.Value(&v, "COLSxROWS")) return kExitUsage;
      const double square = board.square;
      if (!ParseBoardSize(v, &board, &error)) return usage(error);
      board.square = square;
      have_board = true;
    } else if (args.Is("--square")) {
      if (!args.Value(&v, "METRES")) return kExitUsage;
      if (!ParseFiniteDouble(v, &board.square) || !(board.square > 0))
        return usage("--square '" + v + "' must be a positive length in metres");
    } else if (args.Is("--model")) {
      if (!args.Value(&v, "fisheye or plumb_bob")) return kExitUsage;
      const auto m = CameraModelFromName(v);
      if (!m) return usage("unknown model '" + v + "' (fisheye or plumb_bob)");
      options.model = *m;
    } else if (args.Is("--reject-ratio")) {
      if (!args.Double(&options.reject_ratio, 1, ArgParser::kInf, "a number > 1"))
        return kExitUsage;
      if (!(options.reject_ratio > 1)) return usage("--reject-ratio must be > 1");
    } else if (args.Is("--coverage")) {
      if (!args.Value(&v, "CxR")) return kExitUsage;
      BoardSpec g;
      if (!ParseBoardSize(v, &g, &error) || g.cols > 64 || g.rows > 64)
        return usage("--coverage '" + v + "' must be CxR, 2..64 each");
      options.coverage_cols = g.cols;
      options.coverage_rows = g.rows;
    } else if (args.Is("-o", "--output")) {
      if (!args.Value(&output, "a file")) return kExitUsage;
    } else if (args.Positional()) {
      inputs.push_back(args.arg());
    } else {
      return args.Unknown();
    }
  }
  if (args.failed()) return kExitUsage;
  if (!have_board) return usage("--board COLSxROWS is required");
  if (!(board.square > 0)) return usage("--square METRES is required");
  if (output.empty()) return usage("-o FILE is required");
  if (inputs.empty()) return usage("no images given");

  std::vector<std::string> files;
  if (!ExpandInputs(inputs, &files, &error)) {
    std::fprintf(stderr, "vsncal intrinsics: %s\n", error.c_str());
    return 1;
  }

  // ---- corners -----------------------------------------------------------------
  std::vector<BoardView> views;
  std::vector<std::string> no_board;
  int width = 0, height = 0;
  for (const auto& f : files) {
    cv::Mat gray;
    if (!LoadGrayImage(f, &gray, &error)) {
      std::fprintf(stderr, "vsncal intrinsics: %s\n", error.c_str());
      return 1;
    }
    if (width == 0) {
      width = gray.cols;
      height = gray.rows;
    } else if (gray.cols != width || gray.rows != height) {
      std::fprintf(stderr, "vsncal intrinsics: %s: image is %dx%d, the first was %dx%d\n",
                   f.c_str(), gray.cols, gray.rows, width, height);
      return 1;
    }
    BoardView view;
    view.name = BaseName(f);
    if (DetectBoardCorners(gray, board, &view.corners))
      views.push_back(std::move(view));
    else
      no_board.push_back(view.name);
  }
  std::printf("%zu images (%dx%d), board %dx%d found in %zu\n", files.size(), width, height,
              board.cols, board.rows, views.size());
  if (!no_board.empty()) {
    std::printf("no board found in:");
    for (const auto& n : no_board) std::printf(" %s", n.c_str());
    std::printf("\n");
  }
  if (views.empty()) {
    std::fprintf(stderr,
                 "vsncal intrinsics: no image shows a whole %dx%d board (inner corners, as OpenCV "
                 "counts them); check --board\n",
                 board.cols, board.rows);
    return 1;
  }
  if (static_cast<int>(views.size()) < options.min_views) {
    std::fprintf(stderr,
                 "vsncal intrinsics: the board was found in %zu image%s; need at least %d views "
                 "(add images of the board in different poses)\n",
                 views.size(), views.size() == 1 ? "" : "s", options.min_views);
    return 1;
  }

  // ---- calibration -------------------------------------------------------------
  const IntrinsicsSummary s = CalibrateIntrinsics(board, width, height, views, options);
  if (!s.views.empty()) {
    std::printf("%-32s %10s\n", "view", "rms (px)");
    for (const auto& v : s.views)
      std::printf("%-32s %10.4f%s\n", v.name.c_str(), v.rms_px, v.rejected ? "  REJECTED" : "");
  }
  if (!s.usable && !s.implausible) {
    std::fprintf(stderr, "vsncal intrinsics: calibration failed: %s\n", s.message.c_str());
    return 1;
  }
  std::vector<std::string> rejected;
  for (const auto& v : s.views)
    if (v.rejected) rejected.push_back(v.name);
  if (!rejected.empty()) {
    std::printf("rejected %zu view%s (error far above the rest):", rejected.size(),
                rejected.size() == 1 ? "" : "s");
    for (const auto& n : rejected) std::printf(" %s", n.c_str());
    std::printf("\n");
  }
  std::printf("model %s, %d views, %d corners, reprojection RMS %.4f px (corner noise %.3f px)\n",
              CameraModelName(s.camera.model), s.num_views, s.num_corners, s.rms_px,
              s.corner_noise_px);
  static const char* kFisheyeNames[] = {"fx", "fy", "cx", "cy", "k1", "k2", "k3", "k4"};
  static const char* kPlumbNames[] = {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"};
  const char* const* names =
      s.camera.model == CameraModelId::kFisheye ? kFisheyeNames : kPlumbNames;
  for (size_t i = 0; i < s.camera.params.size(); ++i) {
    if (s.param_stddev.empty())
      std::printf("  %-3s %14.6g\n", names[i], s.camera.params[i]);
    else
      std::printf("  %-3s %14.6g  +- %.3g\n", names[i], s.camera.params[i], s.param_stddev[i]);
  }
  if (s.implausible) {
    std::fprintf(stderr, "vsncal intrinsics: refused, nothing written: %s\n", s.message.c_str());
    return 1;
  }
  if (!s.message.empty()) std::printf("note: %s\n", s.message.c_str());
  std::printf("%s", FormatCoverage(s).c_str());
  if (!WriteIntrinsicsFile(output, board, s, &error)) {
    std::fprintf(stderr, "vsncal intrinsics: %s\n", error.c_str());
    return 1;
  }
  std::printf("wrote %s\n", output.c_str());
  return 0;
}

const bool kRegistered = RegisterCommand(
    {"intrinsics", "calibrate one camera's intrinsics from checkerboard images", &RunIntrinsics});

}  // namespace
}  // namespace vsn
