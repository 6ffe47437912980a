// Fuzzes the interchange-format readers: blobs.csv (ParseBlobsCsv), camera
// files and wand files (OpenCV FileStorage YAML from memory). The first byte
// picks the reader; a reader must return true or false with an error naming
// the input, never crash. What parses must satisfy the documented checks.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "host/lib/camera/camera.h"
#include "host/lib/dataset/dataset.h"
#include "tests/fuzz/fuzz_require.h"

using vsn_fuzz::Require;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1 || size > 1 << 16) return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  std::string error;
  switch (data[0] % 3) {
    case 0: {
      vsn::Camera cam;
      cam.model = vsn::CameraModelId::kPlumbBob;
      cam.width = 640;
      cam.height = 480;
      cam.params = {500, 500, 320, 240, 0, 0, 0, 0, 0};
      std::vector<vsn::BlobObservation> blobs;
      if (vsn::ParseBlobsCsv(text, "blobs.csv", {cam, cam}, &blobs, &error)) {
        for (const auto& b : blobs) {
          Require(b.camera >= 0 && b.camera < 2 && b.frame >= 0);
          Require(std::isfinite(b.uv.x()) && std::isfinite(b.uv.y()) && cam.InImage(b.uv));
        }
      } else {
        Require(error.rfind("blobs.csv", 0) == 0);
      }
      break;
    }
    case 1: {
      vsn::Camera cam;
      if (vsn::ParseCameraYaml(text, "cam0.yaml", &cam, &error)) {
        Require(cam.width > 0 && cam.height > 0);
        Require(static_cast<int>(cam.params.size()) == vsn::CameraModelNumParams(cam.model));
        Eigen::Vector2d uv(cam.width / 2.0, cam.height / 2.0);
        (void)cam.CamFromImg(uv);  // must not crash whatever the parameters
      } else {
        Require(error.rfind("cam0.yaml", 0) == 0);
      }
      break;
    }
    default: {
      vsn::WandSpec wand;
      if (vsn::ParseWandYaml(text, "wand.yaml", &wand, &error)) {
        Require(wand.markers == 2 || wand.markers == 3);
        Require(wand.L_AB > 0 && std::isfinite(wand.L_AB));
      } else {
        Require(error.rfind("wand.yaml", 0) == 0);
      }
      break;
    }
  }
  return 0;
}
