// Fuzzes wand and triangle identification on random blob sets in a fisheye
// (the paper's) and a pinhole camera: it must never crash, and whatever it
// labels must be distinct blobs that satisfy the geometric tests.
#include <array>
#include <cstdint>
#include <vector>

#include "host/lib/camera/camera.h"
#include "host/lib/calib/wand_id.h"
#include "tests/fuzz/fuzz_require.h"

using vsn_fuzz::Require;

namespace {

vsn::Camera MakeCamera(bool fisheye) {
  vsn::Camera c;
  c.width = 640;
  c.height = 480;
  if (fisheye) {
    Eigen::Matrix<double, 9, 1> p;
    p << 3.992, 1.530, 189.406, 189.345, 320.642, 240.745, -3.82091, 25.2191, -31.1443;
    const auto f = vsn::PaperToFisheye(p);
    c.model = vsn::CameraModelId::kFisheye;
    c.params.assign(f.data(), f.data() + 8);
  } else {
    c.model = vsn::CameraModelId::kPlumbBob;
    c.params = {500, 500, 320, 240, -0.1, 0.01, 0, 0, 0};
  }
  return c;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 2) return 0;
  static const vsn::Camera cams[2] = {MakeCamera(true), MakeCamera(false)};
  const vsn::Camera& cam = cams[data[0] & 1];
  vsn::WandSpec wand;
  wand.markers = (data[0] & 2) ? 2 : 3;
  wand.L_AB = 0.1 + (data[1] % 16) * 0.05;
  wand.L_BC = 0.1 + (data[1] / 16) * 0.05;
  data += 2;
  size -= 2;
  std::vector<Eigen::Vector2d> blobs;
  for (size_t i = 0; i + 4 <= size && blobs.size() < 40; i += 4) {
    const double u = ((data[i] << 8) | data[i + 1]) / 65535.0 * 700.0 - 30.0;
    const double v = ((data[i + 2] << 8) | data[i + 3]) / 65535.0 * 540.0 - 30.0;
    blobs.emplace_back(u, v);
  }
  const vsn::WandIdOptions opt;
  std::array<int, 3> idx;
  vsn::WandIdReason why;
  if (vsn::IdentifyWandInView(cam, blobs, wand, opt, &idx, &why)) {
    const int n = wand.markers;
    for (int k = 0; k < n; ++k) Require(idx[k] >= 0 && idx[k] < static_cast<int>(blobs.size()));
    Require(idx[0] != idx[1]);
    if (n == 3) {
      Require(idx[2] != idx[0] && idx[2] != idx[1]);
      Require(vsn::PixelsCollinear(cam, blobs[idx[0]], blobs[idx[1]], blobs[idx[2]], opt));
    } else {
      Require(idx[2] == -1);
    }
  }
  vsn::TriangleSpec tri;
  tri.markers << 0, 0, 0, 0.3, 0, 0, 0.9, 0, 0, 0.4, 0.5, 0;
  std::array<int, 4> t;
  if (vsn::IdentifyTriangleInView(cam, blobs, tri, opt, &t, &why)) {
    for (int k = 0; k < 4; ++k) {
      Require(t[k] >= 0 && t[k] < static_cast<int>(blobs.size()));
      for (int j = 0; j < k; ++j) Require(t[j] != t[k]);
    }
  }
  return 0;
}
