// Rendered IR frames: dark background with read noise, markers as blurred
// Gaussian spots integrated over each pixel's area.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "host/lib/util/io_util.h"
#include "tools/vsnsim/rng.h"
#include "tools/vsnsim/sim.h"

namespace vsn {
namespace sim {

namespace {

double Phi(double x) {
  return 0.5 * std::erfc(-x / std::sqrt(2.0));
}

// Adds a spot centred at (u, v) (pixel centres at integers) of standard
// deviation sigma whose pixel-integrated peak is about `peak`.
void AddSpot(double u, double v, double sigma, double peak, int w, int h, std::vector<float>* acc) {
  const int rad = static_cast<int>(std::ceil(4 * sigma)) + 1;
  const int x0 = std::max(0, static_cast<int>(std::floor(u)) - rad);
  const int x1 = std::min(w - 1, static_cast<int>(std::floor(u)) + rad + 1);
  const int y0 = std::max(0, static_cast<int>(std::floor(v)) - rad);
  const int y1 = std::min(h - 1, static_cast<int>(std::floor(v)) + rad + 1);
  if (x0 > x1 || y0 > y1) return;
  const double e0 = 2 * Phi(0.5 / sigma) - 1;  // a centred pixel's share along one axis
  const double scale = peak / (e0 * e0);
  std::vector<double> ex(static_cast<size_t>(x1 - x0 + 1)), ey(static_cast<size_t>(y1 - y0 + 1));
  for (int x = x0; x <= x1; ++x)
    ex[x - x0] = Phi((x + 0.5 - u) / sigma) - Phi((x - 0.5 - u) / sigma);
  for (int y = y0; y <= y1; ++y)
    ey[y - y0] = Phi((y + 0.5 - v) / sigma) - Phi((y - 0.5 - v) / sigma);
  for (int y = y0; y <= y1; ++y) {
    float* row = acc->data() + static_cast<size_t>(y) * w;
    const double sy = scale * ey[y - y0];
    for (int x = x0; x <= x1; ++x) row[x] += static_cast<float>(sy * ex[x - x0]);
  }
}

}  // namespace

void RenderFrame(const Scene& scene, const SimResult& result, int camera, int64_t frame,
                 const RenderOptions& opt, std::vector<uint8_t>* image) {
  const Camera& cam = scene.cameras[camera].camera;
  const int w = cam.width, h = cam.height;
  std::vector<float> acc(static_cast<size_t>(w) * h, 0.0f);
  const auto& blobs = result.truth.blobs;
  auto it = std::lower_bound(blobs.begin(), blobs.end(), std::make_pair(frame, camera),
                             [](const Truth::LabelledBlob& b, const std::pair<int64_t, int>& k) {
                               return b.frame != k.first ? b.frame < k.first : b.camera < k.second;
                             });
  for (; it != blobs.end() && it->frame == frame && it->camera == camera; ++it) {
    const double r = it->radius_px;
    const double sigma =
        std::max(opt.min_sigma_px, std::sqrt(0.25 * r * r + opt.blur_px * opt.blur_px));
    AddSpot(it->uv_true.x(), it->uv_true.y(), sigma, opt.peak_dn, w, h, &acc);
  }
  Rng rng(
      Hash(scene.seed, kStreamRender, static_cast<uint64_t>(frame), static_cast<uint64_t>(camera)));
  image->resize(acc.size());
  for (size_t i = 0; i < acc.size(); ++i) {
    double x = opt.background_dn + acc[i];
    if (opt.noise_dn > 0) x += opt.noise_dn * rng.Gaussian();
    (*image)[i] = static_cast<uint8_t>(std::clamp(std::lround(x), 0L, 255L));
  }
}

bool RenderFrames(const std::string& dir, const Scene& scene, const SimResult& result,
                  const RenderOptions& opt, std::string* error) {
  const int M = static_cast<int>(scene.cameras.size());
  const int64_t first = std::max<int64_t>(0, opt.first_frame);
  const int64_t end = opt.num_frames < 0
                          ? scene.num_frames
                          : std::min<int64_t>(scene.num_frames, first + opt.num_frames);
  std::vector<uint8_t> image;
  for (int c = 0; c < M; ++c) {
    const std::string cdir = dir + "/cam" + std::to_string(c);
    if (!MakeDirs(cdir, error)) return false;
    const Camera& cam = scene.cameras[c].camera;
    char header[64];
    const int hl = std::snprintf(header, sizeof header, "P5\n%d %d\n255\n", cam.width, cam.height);
    for (int64_t f = first; f < end; ++f) {
      if (scene.imperfections.frame_drop_rate > 0 && TimingOf(scene, c, f).dropped) continue;
      RenderFrame(scene, result, c, f, opt, &image);
      std::string data(header, static_cast<size_t>(hl));
      data.append(reinterpret_cast<const char*>(image.data()), image.size());
      char name[64];
      std::snprintf(name, sizeof name, "/frame_%07lld.pgm", static_cast<long long>(f));
      if (!AtomicWriteFile(cdir + name, data, error)) return false;
    }
  }
  return true;
}

}  // namespace sim
}  // namespace vsn
