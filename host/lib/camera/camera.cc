#include "host/lib/camera/camera.h"

#include <cmath>

#include <opencv2/core.hpp>

#include "host/lib/util/io_util.h"
#include "host/lib/util/yaml_util.h"

namespace vsn {

const char* CameraModelName(CameraModelId id) {
  return VisitCameraModel(id, [](auto m) { return decltype(m)::kName; });
}

std::optional<CameraModelId> CameraModelFromName(const std::string& name) {
  if (name == FisheyeModel::kName) return CameraModelId::kFisheye;
  if (name == PinholeRadTanModel::kName) return CameraModelId::kPlumbBob;
  return std::nullopt;
}

int CameraModelNumParams(CameraModelId id) {
  return VisitCameraModel(id, [](auto m) { return decltype(m)::kNumParams; });
}

bool Camera::ImgFromCam(const Eigen::Vector3d& p_cam, Eigen::Vector2d* uv) const {
  return VisitCameraModel(model, [&](auto m) {
    return decltype(m)::ImgFromCam(params.data(), p_cam.data(), uv->data());
  });
}

bool Camera::ImgFromCam(const Eigen::Vector3d& p_cam, Eigen::Vector2d* uv,
                        Eigen::Matrix<double, 2, 3>* d_uv_d_p) const {
  return VisitCameraModel(model, [&](auto m) {
    return ImgFromCamJacobian<decltype(m)>(params.data(), p_cam, uv, d_uv_d_p);
  });
}

std::optional<Eigen::Vector3d> Camera::CamFromImg(const Eigen::Vector2d& uv) const {
  return VisitCameraModel(model,
                          [&](auto m) { return decltype(m)::CamFromImg(params.data(), uv); });
}

bool Camera::InImage(const Eigen::Vector2d& uv) const {
  return uv.x() >= -0.5 && uv.y() >= -0.5 && uv.x() < width - 0.5 && uv.y() < height - 0.5;
}

Eigen::Matrix3d Camera::K() const {
  Eigen::Matrix3d k = Eigen::Matrix3d::Identity();
  k(0, 0) = params[0];
  k(1, 1) = params[1];
  k(0, 2) = params[2];
  k(1, 2) = params[3];
  return k;
}

Eigen::VectorXd Camera::Distortion() const {
  Eigen::VectorXd d(static_cast<int>(params.size()) - 4);
  for (int i = 4; i < static_cast<int>(params.size()); ++i) d[i - 4] = params[i];
  return d;
}

bool Camera::FromOpenCV(CameraModelId model, int width, int height, const Eigen::Matrix3d& K,
                        const Eigen::VectorXd& dist, Camera* camera, std::string* error) {
  const int nd = CameraModelNumParams(model) - 4;
  if (dist.size() != nd) {
    if (error)
      *error = std::string("distortion_coefficients of a ") + CameraModelName(model) +
               " camera must have " + std::to_string(nd) + " values, not " +
               std::to_string(dist.size());
    return false;
  }
  if (!(K(0, 0) > 0) || !(K(1, 1) > 0) || !std::isfinite(K(0, 2)) || !std::isfinite(K(1, 2))) {
    if (error) *error = "camera_matrix needs positive finite focal lengths";
    return false;
  }
  if (width <= 0 || height <= 0 || width > 32767 || height > 32767) {
    if (error) *error = "image_width and image_height must be in 1..32767";
    return false;
  }
  Camera c;
  c.model = model;
  c.width = width;
  c.height = height;
  c.params = {K(0, 0), K(1, 1), K(0, 2), K(1, 2)};
  for (int i = 0; i < nd; ++i) {
    if (!std::isfinite(dist[i])) {
      if (error) *error = "distortion_coefficients are not finite";
      return false;
    }
    c.params.push_back(dist[i]);
  }
  *camera = c;
  return true;
}

bool ReadCameraFile(const std::string& path, Camera* camera, std::string* error) {
  if (!FileExists(path)) {
    if (error) *error = path + ": no such file";
    return false;
  }
  std::string text;
  if (!ReadStorageFile(path, &text, error)) return false;
  return ParseCameraYaml(text, path, camera, error);
}

bool ParseCameraYaml(const std::string& text, const std::string& path, Camera* camera,
                     std::string* error) {
  auto fail = [&](const std::string& what) {
    if (error) *error = path + ": " + what;
    return false;
  };
  if (text.empty()) return fail("empty file");
  try {
    cv::FileStorage fs;
    if (!OpenStorageText(text, path, &fs, error)) return false;
    const cv::FileNode w = fs["image_width"], h = fs["image_height"];
    if (!w.isInt() || !h.isInt()) return fail("image_width and image_height must be integers");
    const cv::FileNode dm = fs["distortion_model"];
    if (!dm.isString()) return fail("missing distortion_model (fisheye or plumb_bob)");
    const auto model = CameraModelFromName(static_cast<std::string>(dm));
    if (!model)
      return fail("unknown distortion_model '" + static_cast<std::string>(dm) +
                  "' (fisheye or plumb_bob)");
    cv::Mat k, d;
    std::string why;
    if (!ReadSmallMatrix(fs["camera_matrix"], 3, 3, &k, &why) || k.rows != 3 || k.cols != 3)
      return fail("camera_matrix must be a 3x3 !!opencv-matrix");
    const int nd = CameraModelNumParams(*model) - 4;
    if (!ReadSmallMatrix(fs["distortion_coefficients"], nd, nd, &d, &why) ||
        static_cast<int>(d.total()) != nd)
      return fail("distortion_coefficients must be " + std::to_string(nd) + "x1 for " +
                  CameraModelName(*model));
    Eigen::Matrix3d K;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) K(r, c) = k.at<double>(r * 3 + c);
    Eigen::VectorXd dist(nd);
    for (int i = 0; i < nd; ++i) dist[i] = d.at<double>(i);
    if (!Camera::FromOpenCV(*model, static_cast<int>(w), static_cast<int>(h), K, dist, camera,
                            &why))
      return fail(why);
    return true;
  } catch (const std::exception& e) {
    if (error) *error = StorageError(e, path);
    return false;
  }
}

void WriteCameraKeys(const Camera& camera, cv::FileStorage* fs) {
  *fs << "image_width" << camera.width;
  *fs << "image_height" << camera.height;
  *fs << "distortion_model" << CameraModelName(camera.model);
  cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  K.at<double>(0, 0) = camera.params[0];
  K.at<double>(1, 1) = camera.params[1];
  K.at<double>(0, 2) = camera.params[2];
  K.at<double>(1, 2) = camera.params[3];
  *fs << "camera_matrix" << K;
  cv::Mat d(static_cast<int>(camera.params.size()) - 4, 1, CV_64F);
  for (int i = 0; i < d.rows; ++i) d.at<double>(i) = camera.params[4 + i];
  *fs << "distortion_coefficients" << d;
}

bool WriteCameraFile(const std::string& path, const Camera& camera, std::string* error) {
  try {
    cv::FileStorage fs(
        ".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    WriteCameraKeys(camera, &fs);
    return AtomicWriteFile(path, fs.releaseAndGetString(), error);
  } catch (const std::exception& e) {
    if (error) *error = path + ": " + e.what();
    return false;
  }
}

}  // namespace vsn
