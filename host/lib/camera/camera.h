// A camera: its model, image size and intrinsic parameters, and the
// interchange format's camera file (OpenCV FileStorage YAML).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "host/lib/camera/camera_models.h"

namespace cv {
class FileStorage;
}

namespace vsn {

enum class CameraModelId { kFisheye, kPlumbBob };

// Name in files ("fisheye", "plumb_bob") <-> id.
const char* CameraModelName(CameraModelId id);
std::optional<CameraModelId> CameraModelFromName(const std::string& name);
int CameraModelNumParams(CameraModelId id);

// Calls fn(Model{}) with the model struct of `id`: the one place that turns
// the run-time model id into a compile-time type (cost functions are built
// per model, never switch inside a functor).
template <typename Fn>
decltype(auto) VisitCameraModel(CameraModelId id, Fn&& fn) {
  switch (id) {
    case CameraModelId::kFisheye:
      return fn(FisheyeModel{});
    case CameraModelId::kPlumbBob:
    default:
      return fn(PinholeRadTanModel{});
  }
}

struct Camera {
  CameraModelId model = CameraModelId::kFisheye;
  int width = 0;   // pixels
  int height = 0;  // pixels
  // Model parameters in the model's order: fx, fy, cx, cy, then distortion
  // (fisheye k1..k4; plumb_bob k1, k2, p1, p2, k3).
  std::vector<double> params;

  // Projects a point in the camera frame; false when the model rejects it
  // (behind the camera). Does not check the image bounds (see InImage).
  bool ImgFromCam(const Eigen::Vector3d& p_cam, Eigen::Vector2d* uv) const;
  // The same with the 2x3 Jacobian d(uv)/d(p_cam) (automatic differentiation
  // through the model).
  bool ImgFromCam(const Eigen::Vector3d& p_cam, Eigen::Vector2d* uv,
                  Eigen::Matrix<double, 2, 3>* d_uv_d_p) const;
  // Unit bearing of a pixel, or nullopt where the model has no inverse.
  std::optional<Eigen::Vector3d> CamFromImg(const Eigen::Vector2d& uv) const;
  // Inside the image: -0.5 <= u < width - 0.5 (pixel centres at integers).
  bool InImage(const Eigen::Vector2d& uv) const;

  Eigen::Matrix3d K() const;
  Eigen::VectorXd Distortion() const;
  // Builds params from an OpenCV camera matrix and distortion vector.
  static bool FromOpenCV(CameraModelId model, int width, int height, const Eigen::Matrix3d& K,
                         const Eigen::VectorXd& dist, Camera* camera, std::string* error);
  double MeanFocal() const { return 0.5 * (params[0] + params[1]); }
};

// Reads a camera file of the interchange format (`%YAML:1.0`; image_width,
// image_height, distortion_model, camera_matrix, distortion_coefficients).
// On failure returns false with an error that names the file and the key.
bool ReadCameraFile(const std::string& path, Camera* camera, std::string* error);
// The same on text in memory; `path` only names it in errors.
bool ParseCameraYaml(const std::string& text, const std::string& path, Camera* camera,
                     std::string* error);
// Writes one (atomically: temporary file, then rename).
bool WriteCameraFile(const std::string& path, const Camera& camera, std::string* error);
// The interchange keys of a camera (image_width, image_height,
// distortion_model, camera_matrix, distortion_coefficients) into an open
// FileStorage: WriteCameraFile's content, shared by files that add their own
// keys (the intrinsics calibration's). May throw cv::Exception.
void WriteCameraKeys(const Camera& camera, cv::FileStorage* fs);

}  // namespace vsn
