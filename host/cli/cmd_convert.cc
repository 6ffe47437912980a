// vsncal convert: the paper's 9 Kannala-Brandt parameters (k1, k2, mu, mv, u0,
// v0, k3, k4, k5) <-> an OpenCV fisheye camera file, both ways and exact
// (camera_models.h: PaperToFisheye, FisheyeToPaper).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "host/cli/command.h"
#include "host/lib/util/args.h"
#include "host/lib/camera/camera.h"

namespace vsn {
namespace {

void PrintHelp(FILE* out) {
  std::fprintf(out,
               "usage: vsncal convert --from-paper k1,k2,mu,mv,u0,v0,k3,k4,k5 --size WxH -o FILE\n"
               "       vsncal convert FILE --to-paper [--paper-k1 K]\n\n"
               "Converts between the paper's 9-parameter Kannala-Brandt notation and an OpenCV\n"
               "fisheye camera file (fx = mu k1, fy = mv k1, cx = u0, cy = v0, fisheye\n"
               "k1..k4 = k2/k1, k3/k1, k4/k1, k5/k1).\n"
               "  --from-paper LIST  the 9 values, comma-separated, in the paper's order\n"
               "  --size WxH         image size in pixels (for --from-paper)\n"
               "  -o FILE            camera file to write (for --from-paper)\n"
               "  --to-paper         print FILE's parameters as the 9 values, comma-separated\n"
               "  --paper-k1 K       the paper's k1 is a free scale (traded against mu, mv);\n"
               "                     --to-paper uses K (default 1, so that mu = fx)\n");
}

// The shortest of %.15g..%.17g that reads back as the same double.
std::string Exact(double v) {
  char buf[40];
  for (int digits = 15; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

bool ParseList(const std::string& text, std::vector<double>* values) {
  size_t start = 0;
  while (true) {
    const size_t comma = text.find(',', start);
    double v;
    if (!ParseFiniteDouble(text.substr(start, comma == std::string::npos ? comma : comma - start),
                           &v))
      return false;
    values->push_back(v);
    if (comma == std::string::npos) return true;
    start = comma + 1;
  }
}

int RunConvert(int argc, char** argv) {
  std::string from_paper, size, output, input;
  bool to_paper = false;
  double paper_k1 = 1.0;
  ArgParser args("vsncal convert", argc, argv);
  auto usage = [&](const std::string& msg) { return args.Usage(msg); };
  while (args.Next()) {
    if (args.Is("--help", "-h")) {
      PrintHelp(stdout);
      return kExitOk;
    } else if (args.Is("--from-paper")) {
      if (!args.Value(&from_paper, "k1,k2,mu,mv,u0,v0,k3,k4,k5")) return kExitUsage;
    } else if (args.Is("--size")) {
      if (!args.Value(&size, "WxH")) return kExitUsage;
    } else if (args.Is("-o", "--output")) {
      if (!args.Value(&output, "a file")) return kExitUsage;
    } else if (args.Is("--to-paper")) {
      to_paper = true;
    } else if (args.Is("--paper-k1")) {
      if (!args.Double(&paper_k1, -ArgParser::kInf, ArgParser::kInf, "a non-zero number"))
        return kExitUsage;
      if (paper_k1 == 0) return usage("--paper-k1 needs a non-zero number");
    } else if (args.Positional() && input.empty()) {
      input = args.arg();
    } else if (args.Positional()) {
      return usage("more than one camera file given");
    } else {
      return args.Unknown();
    }
  }
  if (args.failed()) return kExitUsage;
  if (from_paper.empty() == !to_paper)
    return usage("give either --from-paper LIST or FILE --to-paper");

  std::string error;
  if (to_paper) {
    if (input.empty()) return usage("--to-paper needs a camera FILE");
    Camera camera;
    if (!ReadCameraFile(input, &camera, &error)) {
      std::fprintf(stderr, "vsncal convert: %s\n", error.c_str());
      return 1;
    }
    if (camera.model != CameraModelId::kFisheye) {
      std::fprintf(stderr,
                   "vsncal convert: %s: distortion_model is %s; the paper's notation is the "
                   "fisheye (Kannala-Brandt) model\n",
                   input.c_str(), CameraModelName(camera.model));
      return 1;
    }
    const Eigen::Matrix<double, 8, 1> f(camera.params.data());
    const Eigen::Matrix<double, 9, 1> p = FisheyeToPaper(f, paper_k1);
    for (int i = 0; i < 9; ++i) std::printf("%s%s", i ? "," : "", Exact(p[i]).c_str());
    std::printf("\n");
    return 0;
  }

  if (!input.empty()) return usage("--from-paper takes no input file");
  std::vector<double> values;
  if (!ParseList(from_paper, &values) || values.size() != 9)
    return usage("--from-paper '" + from_paper +
                 "' must be 9 comma-separated numbers k1,k2,mu,mv,u0,v0,k3,k4,k5");
  if (values[0] == 0) return usage("--from-paper: the paper's k1 must be non-zero");
  int width = 0, height = 0, used = 0;
  char x = 0;
  if (size.empty() || std::sscanf(size.c_str(), "%d%c%d%n", &width, &x, &height, &used) != 3 ||
      used != static_cast<int>(size.size()) || (x != 'x' && x != 'X'))
    return usage("--size WxH (image size in pixels) is required with --from-paper");
  if (output.empty()) return usage("-o FILE is required with --from-paper");
  const Eigen::Matrix<double, 9, 1> p(values.data());
  const Eigen::Matrix<double, 8, 1> f = PaperToFisheye(p);
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  K(0, 0) = f[0];
  K(1, 1) = f[1];
  K(0, 2) = f[2];
  K(1, 2) = f[3];
  Camera camera;
  if (!Camera::FromOpenCV(CameraModelId::kFisheye, width, height, K, f.tail<4>(), &camera,
                          &error)) {
    std::fprintf(stderr, "vsncal convert: --from-paper: %s\n", error.c_str());
    return 1;
  }
  if (!WriteCameraFile(output, camera, &error)) {
    std::fprintf(stderr, "vsncal convert: %s\n", error.c_str());
    return 1;
  }
  std::printf("wrote %s: fx %s fy %s cx %s cy %s k1..k4 %s %s %s %s\n", output.c_str(),
              Exact(f[0]).c_str(), Exact(f[1]).c_str(), Exact(f[2]).c_str(), Exact(f[3]).c_str(),
              Exact(f[4]).c_str(), Exact(f[5]).c_str(), Exact(f[6]).c_str(), Exact(f[7]).c_str());
  return 0;
}

const bool kRegistered = RegisterCommand(
    {"convert", "paper 9-parameter notation <-> OpenCV fisheye camera file", &RunConvert});

}  // namespace
}  // namespace vsn
