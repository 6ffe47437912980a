#include "host/lib/calibration_io.h"

#include <cmath>

#include <opencv2/core.hpp>

#include "host/lib/io_util.h"
#include "host/lib/pairwise.h"

namespace vsn {

namespace {

cv::Mat ToMat(const Eigen::MatrixXd& m) {
  cv::Mat out(static_cast<int>(m.rows()), static_cast<int>(m.cols()), CV_64F);
  for (int r = 0; r < m.rows(); ++r)
    for (int c = 0; c < m.cols(); ++c) out.at<double>(r, c) = m(r, c);
  return out;
}

cv::Mat ToMatI(const Eigen::MatrixXi& m) {
  cv::Mat out(static_cast<int>(m.rows()), static_cast<int>(m.cols()), CV_32S);
  for (int r = 0; r < m.rows(); ++r)
    for (int c = 0; c < m.cols(); ++c) out.at<int>(r, c) = m(r, c);
  return out;
}

bool ReadMat(const cv::FileNode& n, int rows, int cols, Eigen::MatrixXd* out) {
  if (n.empty()) return false;
  cv::Mat m;
  try {
    n >> m;
  } catch (const std::exception&) {
    return false;
  }
  if (m.empty()) return false;
  if (rows > 0 && m.rows != rows) return false;
  if (cols > 0 && m.cols != cols) return false;
  cv::Mat d;
  m.convertTo(d, CV_64F);
  out->resize(d.rows, d.cols);
  for (int r = 0; r < d.rows; ++r)
    for (int c = 0; c < d.cols; ++c) (*out)(r, c) = d.at<double>(r, c);
  return out->allFinite();
}

}  // namespace

std::string CalibrationToYaml(const CalibrationResult& r) {
  cv::FileStorage fs(
      ".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  const int m = r.num_cameras;
  fs << "num_cameras" << m;
  fs << "reference_camera" << r.reference_camera;
  fs << "world_frame" << r.world_frame;
  fs << "reprojection_rms" << r.reprojection_rms;
  fs << "wand_length_rms" << r.wand_length_rms;
  for (int c = 0; c < m; ++c) {
    const CameraCalibration& cc = r.cameras[c];
    fs << ("cam" + std::to_string(c)) << "{";
    fs << "image_width" << cc.camera.width;
    fs << "image_height" << cc.camera.height;
    fs << "distortion_model" << CameraModelName(cc.camera.model);
    fs << "camera_matrix" << ToMat(cc.camera.K());
    fs << "distortion_coefficients" << ToMat(cc.camera.Distortion());
    if (cc.calibrated) {
      fs << "R" << ToMat(cc.cam_from_world.R());
      fs << "t" << ToMat(cc.cam_from_world.translation);
      fs << "reprojection_rms" << cc.rms_px;
      fs << "observations" << cc.observations;
      fs << "position_std" << ToMat(cc.position_std);
      if (!cc.init.empty()) fs << "initialization" << cc.init;
    } else {
      fs << "observations" << cc.observations;
      fs << "calibrated" << 0;
      fs << "reason" << cc.reason;
    }
    fs << "}";
  }
  // ---- extra keys (README "## calibration.yaml") ----
  fs << "reprojection_rms_coord" << r.reprojection_rms_coord;
  fs << "sigma_px" << r.sigma_px;
  fs << "num_wand_frames" << r.num_wand_frames;
  fs << "num_observations" << r.num_observations;
  fs << "num_partial_observations" << r.num_partial_observations;
  fs << "wand_length_frames" << r.wand_length_frames;
  if (!r.triangle_errors.empty()) {
    fs << "triangle_names"
       << "[";
    for (const auto& n : r.triangle_names) fs << n;
    fs << "]";
    fs << "triangle_errors"
       << "[";
    for (double e : r.triangle_errors) fs << e;
    fs << "]";
    fs << "triangle_rms_px" << r.triangle_rms_px;
  }
  fs << "dijkstra_parent"
     << "[";
  for (int c = 0; c < m; ++c) fs << r.cameras[c].dijkstra_parent;
  fs << "]";
  if (r.pairwise_rms.rows() == m && m > 0) {
    fs << "vision_graph"
       << "{";
    fs << "pairwise_rms" << ToMat(r.pairwise_rms);
    fs << "common_frames" << ToMatI(r.common_frames);
    // Pairs the partner limit skipped (by design, not failures): (a, b), a < b.
    std::vector<std::pair<int, int>> skipped;
    const std::string skip = kSkippedPairWhy;
    if (static_cast<int>(r.pair_why.size()) == m * m)
      for (int a = 0; a < m; ++a)
        for (int b = a + 1; b < m; ++b)
          if (r.pair_why[a * m + b].rfind(skip, 0) == 0) skipped.emplace_back(a, b);
    if (!skipped.empty()) {
      Eigen::MatrixXi sp(skipped.size(), 2);
      for (size_t i = 0; i < skipped.size(); ++i) sp.row(i) << skipped[i].first, skipped[i].second;
      fs << "skipped_pairs" << ToMatI(sp);
    }
    fs << "}";
  }
  Eigen::MatrixXi out(std::max<size_t>(r.outliers.size(), 1), 2);
  out.setConstant(-1);
  for (size_t i = 0; i < r.outliers.size(); ++i) {
    out(i, 0) = static_cast<int>(r.outliers[i].first);
    out(i, 1) = r.outliers[i].second;
  }
  fs << "num_outliers" << static_cast<int>(r.outliers.size());
  if (!r.outliers.empty()) fs << "outliers" << ToMatI(out);
  fs << "components"
     << "[";
  for (const auto& comp : r.components) {
    std::string s;
    for (size_t i = 0; i < comp.size(); ++i) s += (i ? " " : "") + std::to_string(comp[i]);
    fs << s;
  }
  fs << "]";
  return fs.releaseAndGetString();
}

bool WriteCalibration(const std::string& path, const CalibrationResult& result,
                      std::string* error) {
  std::string text;
  try {
    text = CalibrationToYaml(result);
  } catch (const std::exception& e) {
    if (error) *error = path + ": " + e.what();
    return false;
  }
  return AtomicWriteFile(path, text, error);
}

bool ReadCalibration(const std::string& path, CalibrationResult* result, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = path + ": " + why;
    return false;
  };
  if (!FileExists(path)) return fail("no such file");
  std::string text;
  if (!ReadWholeFile(path, &text, error)) return false;
  if (text.empty()) return fail("empty file");
  CalibrationResult r;
  try {
    cv::FileStorage fs(
        text, cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    if (!fs.isOpened()) return fail("cannot open as OpenCV FileStorage YAML");
    if (!fs["num_cameras"].isInt()) return fail("num_cameras: missing or not an integer");
    r.num_cameras = static_cast<int>(fs["num_cameras"]);
    if (r.num_cameras < 1 || r.num_cameras > 100000) return fail("num_cameras: out of range");
    if (!fs["reference_camera"].isInt()) return fail("reference_camera: missing");
    r.reference_camera = static_cast<int>(fs["reference_camera"]);
    if (!fs["world_frame"].isString()) return fail("world_frame: missing");
    r.world_frame = static_cast<std::string>(fs["world_frame"]);
    if (r.world_frame != "triangle" && r.world_frame != "reference_camera")
      return fail("world_frame: must be triangle or reference_camera");
    if (!fs["reprojection_rms"].isReal() && !fs["reprojection_rms"].isInt())
      return fail("reprojection_rms: missing");
    r.reprojection_rms = static_cast<double>(fs["reprojection_rms"]);
    r.wand_length_rms = static_cast<double>(fs["wand_length_rms"]);
    r.cameras.resize(r.num_cameras);
    for (int c = 0; c < r.num_cameras; ++c) {
      const std::string key = "cam" + std::to_string(c);
      const cv::FileNode n = fs[key];
      if (!n.isMap()) return fail(key + ": missing");
      CameraCalibration& cc = r.cameras[c];
      const auto model = CameraModelFromName(static_cast<std::string>(n["distortion_model"]));
      if (!model) return fail(key + ".distortion_model: fisheye or plumb_bob");
      Eigen::MatrixXd K, d;
      if (!ReadMat(n["camera_matrix"], 3, 3, &K)) return fail(key + ".camera_matrix: not 3x3");
      if (!ReadMat(n["distortion_coefficients"], -1, -1, &d))
        return fail(key + ".distortion_coefficients: missing");
      Eigen::VectorXd dist = Eigen::Map<Eigen::VectorXd>(d.data(), d.size());
      std::string why;
      if (!Camera::FromOpenCV(*model, static_cast<int>(n["image_width"]),
                              static_cast<int>(n["image_height"]), K, dist, &cc.camera, &why))
        return fail(key + ": " + why);
      cc.observations = static_cast<int>(n["observations"]);
      const cv::FileNode cal = n["calibrated"];
      cc.calibrated = cal.empty() || static_cast<int>(cal) != 0;
      if (!cc.calibrated) {
        cc.reason = static_cast<std::string>(n["reason"]);
        continue;
      }
      Eigen::MatrixXd R, t, s;
      if (!ReadMat(n["R"], 3, 3, &R)) return fail(key + ".R: not a 3x3 matrix");
      if (!ReadMat(n["t"], 3, 1, &t)) return fail(key + ".t: not a 3x1 matrix");
      if (std::abs(R.determinant() - 1) > 1e-6) return fail(key + ".R: not a rotation");
      cc.cam_from_world = Rigid3d(Eigen::Matrix3d(R), Eigen::Vector3d(t));
      cc.rms_px = static_cast<double>(n["reprojection_rms"]);
      if (ReadMat(n["position_std"], 3, 1, &s)) cc.position_std = s;
    }
    const cv::FileNode parents = fs["dijkstra_parent"];
    if (parents.isSeq() && static_cast<int>(parents.size()) == r.num_cameras) {
      for (int c = 0; c < r.num_cameras; ++c)
        r.cameras[c].dijkstra_parent = static_cast<int>(parents[c]);
    }
    const cv::FileNode vg = fs["vision_graph"];
    if (vg.isMap()) {
      Eigen::MatrixXd rms, common;
      if (ReadMat(vg["pairwise_rms"], r.num_cameras, r.num_cameras, &rms)) r.pairwise_rms = rms;
      if (ReadMat(vg["common_frames"], r.num_cameras, r.num_cameras, &common))
        r.common_frames = common.cast<int>();
    }
    Eigen::MatrixXd out;
    if (ReadMat(fs["outliers"], -1, 2, &out)) {
      for (int i = 0; i < out.rows(); ++i)
        r.outliers.emplace_back(static_cast<int64_t>(out(i, 0)), static_cast<int>(out(i, 1)));
    }
    r.reprojection_rms_coord = static_cast<double>(fs["reprojection_rms_coord"]);
    r.sigma_px = static_cast<double>(fs["sigma_px"]);
    r.num_wand_frames = static_cast<int>(fs["num_wand_frames"]);
    r.num_observations = static_cast<int>(fs["num_observations"]);
    const cv::FileNode te = fs["triangle_errors"];
    if (te.isSeq())
      for (const auto& e : te) r.triangle_errors.push_back(static_cast<double>(e));
    const cv::FileNode tn = fs["triangle_names"];
    if (tn.isSeq())
      for (const auto& e : tn) r.triangle_names.push_back(static_cast<std::string>(e));
  } catch (const std::exception& e) {
    return fail(std::string("malformed YAML: ") + e.what());
  }
  int n_cal = 0;
  for (const auto& c : r.cameras) n_cal += c.calibrated ? 1 : 0;
  r.all_calibrated = n_cal == r.num_cameras;
  r.usable = n_cal >= 2;
  *result = std::move(r);
  return true;
}

}  // namespace vsn
