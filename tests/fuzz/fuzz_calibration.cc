// Fuzzes the calibration.yaml reader (ParseCalibration): it must return true
// or false with an error naming the input, never crash or allocate without
// bound. What parses must satisfy the checks the reader promises.
#include <cmath>
#include <cstdint>
#include <string>

#include "host/lib/io/calibration_io.h"
#include "tests/fuzz/fuzz_require.h"

using vsn_fuzz::Require;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > 1 << 16) return 0;
  const std::string text(reinterpret_cast<const char*>(data), size);
  vsn::CalibrationResult r;
  std::string error;
  if (!vsn::ParseCalibration(text, "calibration.yaml", &r, &error)) {
    Require(error.rfind("calibration.yaml", 0) == 0);
    return 0;
  }
  Require(r.num_cameras >= 1 && static_cast<int>(r.cameras.size()) == r.num_cameras);
  Require(r.reference_camera >= 0 && r.reference_camera < r.num_cameras);
  Require(std::isfinite(r.reprojection_rms) && r.reprojection_rms >= 0);
  for (const auto& c : r.cameras) {
    Require(c.dijkstra_parent >= -1 && c.dijkstra_parent < r.num_cameras);
    if (!c.calibrated) continue;
    const Eigen::Matrix3d R = c.cam_from_world.R();
    Require(R.allFinite() && c.cam_from_world.translation.allFinite());
    Require((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-5);
  }
  for (const auto& o : r.outliers)
    Require(o.first >= 0 && o.second >= 0 && o.second < r.num_cameras);
  return 0;
}
