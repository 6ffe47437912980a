#include "host/lib/io/calibration_io.h"

#include <cmath>
#include <climits>
#include <cstdlib>

#include <opencv2/core.hpp>

#include "host/lib/util/io_util.h"
#include "host/lib/calib/pairwise.h"
#include "host/lib/util/yaml_util.h"

namespace vsn {

namespace {

// A matrix of exactly rows x cols (a negative bound: at most -bound) through
// the bounded reader: a corrupt rows/cols cannot ask for more memory than the
// file holds values.
bool ReadMat(const cv::FileNode& n, int rows, int cols, Eigen::MatrixXd* out,
             std::string* why = nullptr) {
  cv::Mat m;
  std::string w;
  if (!ReadSmallMatrix(n, std::abs(rows), std::abs(cols), &m, &w)) {
    if (why) *why = w;
    return false;
  }
  if ((rows > 0 && m.rows != rows) || (cols > 0 && m.cols != cols)) {
    if (why) *why = "has the wrong size";
    return false;
  }
  out->resize(m.rows, m.cols);
  for (int r = 0; r < m.rows; ++r)
    for (int c = 0; c < m.cols; ++c) (*out)(r, c) = m.at<double>(r, c);
  return true;
}

// A finite number (int or real); false when missing, not a number or not finite.
bool ReadFinite(const cv::FileNode& n, double* x) {
  return ReadNumber(n, x) && std::isfinite(*x);
}

// An int; false when missing or not an int.
bool ReadInt(const cv::FileNode& n, int* x) {
  if (!n.isInt()) return false;
  *x = static_cast<int>(n);
  return true;
}

constexpr int kMaxCameras = 4096;                      // cameras in one calibration.yaml
constexpr int kMaxDistortion = 16;                     // distortion coefficients
constexpr double kMaxExactFrame = 9007199254740992.0;  // 2^53: integers exact in a double

}  // namespace

std::string VerdictOf(const std::vector<std::string>& camera_verdicts, bool usable) {
  int failed = 0, warned = 0;
  for (const std::string& v : camera_verdicts) {
    failed += v == "fail";
    warned += v == "warn";
  }
  if (!usable || camera_verdicts.empty() || 2 * failed >= static_cast<int>(camera_verdicts.size()))
    return "poor";
  return failed + warned > 0 ? "usable" : "good";
}

std::string CalibrationVerdict(const CalibrationResult& r) {
  std::vector<std::string> v(r.num_cameras, "pass");
  for (int c = 0; c < r.num_cameras; ++c) {
    if (c < static_cast<int>(r.verdict.size())) v[c] = r.verdict[c];
    if (c >= static_cast<int>(r.cameras.size()) || !r.cameras[c].calibrated) v[c] = "fail";
  }
  return VerdictOf(v, r.usable);
}

std::string CalibrationToYaml(const CalibrationResult& r, const CalibrationGeneration* gen) {
  cv::FileStorage fs(
      ".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  const int m = r.num_cameras;
  fs << "num_cameras" << m;
  fs << "reference_camera" << r.reference_camera;
  fs << "world_frame" << r.world_frame;
  fs << "reprojection_rms" << r.reprojection_rms;
  fs << "wand_length_rms" << r.wand_length_rms;
  fs << "verdict" << CalibrationVerdict(r);
  for (int c = 0; c < m; ++c) {
    const CameraCalibration& cc = r.cameras[c];
    fs << ("cam" + std::to_string(c)) << "{";
    const bool has = c < static_cast<int>(r.verdict.size());
    fs << "verdict" << (has ? r.verdict[c] : std::string(cc.calibrated ? "pass" : "fail"));
    fs << "next_step"
       << (c < static_cast<int>(r.next_step.size()) ? r.next_step[c]
                                                    : std::string(cc.calibrated ? "" : cc.reason));
    fs << "image_width" << cc.camera.width;
    fs << "image_height" << cc.camera.height;
    fs << "distortion_model" << CameraModelName(cc.camera.model);
    fs << "camera_matrix" << ToCvMat(cc.camera.K());
    fs << "distortion_coefficients" << ToCvMat(cc.camera.Distortion());
    if (cc.calibrated) {
      fs << "R" << ToCvMat(cc.cam_from_world.R());
      fs << "t" << ToCvMat(cc.cam_from_world.translation);
      fs << "reprojection_rms" << cc.rms_px;
      fs << "observations" << cc.observations;
      fs << "position_std" << ToCvMat(cc.position_std);
      if (!cc.init.empty()) fs << "initialization" << cc.init;
      if (cc.has_time) {  // free-running cameras (issue 22): t_ref = (1 + rate) t + offset
        fs << "time_offset_s" << cc.time_offset_s << "time_offset_std_s" << cc.time_offset_std_s;
        if (cc.has_rate)
          fs << "time_rate_ppm" << cc.time_rate * 1e6 << "time_rate_std_ppm"
             << (cc.time_rate_std < 0 ? -1.0 : cc.time_rate_std * 1e6);
      }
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
    fs << "pairwise_rms" << ToCvMat(r.pairwise_rms);
    fs << "common_frames" << ToCvMatInt(r.common_frames);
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
      fs << "skipped_pairs" << ToCvMatInt(sp);
    }
    fs << "}";
  }
  // Frame numbers are 64-bit: the outliers are a double matrix (dt d), whose
  // values are exact integers up to 2^53 (an int matrix would cut them to 32).
  Eigen::MatrixXd out(std::max<size_t>(r.outliers.size(), 1), 2);
  out.setConstant(-1);
  for (size_t i = 0; i < r.outliers.size(); ++i) {
    out(i, 0) = static_cast<double>(r.outliers[i].first);
    out(i, 1) = r.outliers[i].second;
  }
  fs << "num_outliers" << static_cast<int>(r.outliers.size());
  if (!r.outliers.empty()) fs << "outliers" << ToCvMat(out);
  fs << "components"
     << "[";
  for (const auto& comp : r.components) {
    std::string s;
    for (size_t i = 0; i < comp.size(); ++i) s += (i ? " " : "") + std::to_string(comp[i]);
    fs << s;
  }
  fs << "]";
  if (gen) {
    fs << "generation" << gen->generation;
    // A double: board times in µs need more than an int's 32 bits (exact to 2^53).
    fs << "t_realtime_us" << static_cast<double>(gen->t_realtime_us);
    fs << "changed_cameras"
       << "[";
    for (int c : gen->changed_cameras) fs << c;
    fs << "]";
  }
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

bool ReadCalibration(const std::string& path, CalibrationResult* result, std::string* error,
                     std::string* verdict) {
  if (!FileExists(path)) {
    if (error) *error = path + ": no such file";
    return false;
  }
  std::string text;
  if (!ReadStorageFile(path, &text, error)) return false;
  return ParseCalibration(text, path, result, error, verdict);
}

bool ParseCalibration(const std::string& text, const std::string& path, CalibrationResult* result,
                      std::string* error, std::string* verdict) {
  auto fail = [&](const std::string& why) {
    if (error) *error = path + ": " + why;
    return false;
  };
  if (text.empty()) return fail("empty file");
  CalibrationResult r;
  std::string file_verdict;
  try {
    cv::FileStorage fs;
    if (!OpenStorageText(text, path, &fs, error)) return false;
    const cv::FileNode root = fs.root();
    if (!root.isMap()) return fail("not a map of keys");
    if (!ReadInt(fs["num_cameras"], &r.num_cameras))
      return fail("num_cameras: missing or not an integer");
    if (r.num_cameras < 1 || r.num_cameras > kMaxCameras)
      return fail("num_cameras: " + std::to_string(r.num_cameras) + " outside 1.." +
                  std::to_string(kMaxCameras));
    // Every cam<i> map belongs to a camera 0..num_cameras-1.
    for (const auto& key : root.keys()) {
      if (key.size() < 4 || key.compare(0, 3, "cam") != 0 ||
          key.find_first_not_of("0123456789", 3) != std::string::npos)
        continue;
      if (key.size() > 8 || std::atoi(key.c_str() + 3) >= r.num_cameras)
        return fail(key + ": more camera maps than num_cameras (" + std::to_string(r.num_cameras) +
                    ")");
    }
    if (!ReadInt(fs["reference_camera"], &r.reference_camera))
      return fail("reference_camera: missing or not an integer");
    if (r.reference_camera < 0 || r.reference_camera >= r.num_cameras)
      return fail("reference_camera: " + std::to_string(r.reference_camera) + " outside 0.." +
                  std::to_string(r.num_cameras - 1));
    if (!fs["world_frame"].isString()) return fail("world_frame: missing");
    r.world_frame = static_cast<std::string>(fs["world_frame"]);
    if (r.world_frame != "triangle" && r.world_frame != "reference_camera")
      return fail("world_frame: must be triangle or reference_camera");
    if (!ReadFinite(fs["reprojection_rms"], &r.reprojection_rms) || r.reprojection_rms < 0)
      return fail("reprojection_rms: missing, negative or not a finite number");
    r.wand_length_rms = 0;
    if (!fs["wand_length_rms"].empty() &&
        (!ReadFinite(fs["wand_length_rms"], &r.wand_length_rms) || r.wand_length_rms < 0))
      return fail("wand_length_rms: negative or not a finite number");
    const cv::FileNode v = fs["verdict"];
    if (!v.empty()) {
      file_verdict = v.isString() ? static_cast<std::string>(v) : "";
      if (file_verdict != "good" && file_verdict != "usable" && file_verdict != "poor")
        return fail("verdict: must be good, usable or poor");
    }
    r.cameras.resize(r.num_cameras);
    r.verdict.assign(r.num_cameras, "pass");
    r.next_step.assign(r.num_cameras, "");
    for (int c = 0; c < r.num_cameras; ++c) {
      const std::string key = "cam" + std::to_string(c);
      const cv::FileNode n = fs[key];
      if (!n.isMap()) return fail(key + ": missing");
      CameraCalibration& cc = r.cameras[c];
      const cv::FileNode cv_ = n["verdict"], ns = n["next_step"];
      if (!cv_.empty()) {
        r.verdict[c] = cv_.isString() ? static_cast<std::string>(cv_) : "";
        if (r.verdict[c] != "pass" && r.verdict[c] != "warn" && r.verdict[c] != "fail")
          return fail(key + ".verdict: must be pass, warn or fail");
      }
      if (!ns.empty()) {
        if (!ns.isString()) return fail(key + ".next_step: not a string");
        r.next_step[c] = static_cast<std::string>(ns);
      }
      const cv::FileNode dm = n["distortion_model"];
      const auto model = CameraModelFromName(dm.isString() ? static_cast<std::string>(dm) : "");
      if (!model) return fail(key + ".distortion_model: fisheye or plumb_bob");
      Eigen::MatrixXd K, d;
      std::string why;
      if (!ReadMat(n["camera_matrix"], 3, 3, &K, &why)) return fail(key + ".camera_matrix: " + why);
      if (!ReadMat(n["distortion_coefficients"], -kMaxDistortion, -kMaxDistortion, &d, &why) ||
          (d.rows() != 1 && d.cols() != 1))
        return fail(key + ".distortion_coefficients: " + (why.empty() ? "not a vector" : why));
      int width = 0, height = 0;
      if (!ReadInt(n["image_width"], &width) || !ReadInt(n["image_height"], &height))
        return fail(key + ".image_width, image_height: missing or not integers");
      Eigen::VectorXd dist = Eigen::Map<Eigen::VectorXd>(d.data(), d.size());
      if (!Camera::FromOpenCV(*model, width, height, K, dist, &cc.camera, &why))
        return fail(key + ": " + why);
      if (!n["observations"].empty() &&
          (!ReadInt(n["observations"], &cc.observations) || cc.observations < 0))
        return fail(key + ".observations: not a count");
      const cv::FileNode cal = n["calibrated"];
      int flag = 1;
      if (!cal.empty() && !ReadInt(cal, &flag)) return fail(key + ".calibrated: not 0 or 1");
      cc.calibrated = flag != 0;
      if (!cc.calibrated) {
        if (n["reason"].isString()) cc.reason = static_cast<std::string>(n["reason"]);
        continue;
      }
      Eigen::MatrixXd R, t, s;
      if (!ReadMat(n["R"], 3, 3, &R, &why)) return fail(key + ".R: " + why);
      if (!ReadMat(n["t"], 3, 1, &t, &why)) return fail(key + ".t: " + why);
      const Eigen::Matrix3d R3 = R;
      if ((R3.transpose() * R3 - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
          R3.determinant() < 0)
        return fail(key + ".R: not a rotation (orthonormal, determinant +1)");
      cc.cam_from_world = Rigid3d(R3, Eigen::Vector3d(t));
      cc.rms_px = 0;
      if (!n["reprojection_rms"].empty() &&
          (!ReadFinite(n["reprojection_rms"], &cc.rms_px) || cc.rms_px < 0))
        return fail(key + ".reprojection_rms: negative or not a finite number");
      if (!n["position_std"].empty()) {
        if (!ReadMat(n["position_std"], 3, 1, &s, &why)) return fail(key + ".position_std: " + why);
        cc.position_std = s;
      }
      if (!n["time_offset_s"].empty()) {  // free-running cameras (optional)
        double rate_ppm = 0, rate_std_ppm = -1;
        if (!ReadFinite(n["time_offset_s"], &cc.time_offset_s) ||
            (!n["time_offset_std_s"].empty() &&
             !ReadFinite(n["time_offset_std_s"], &cc.time_offset_std_s)) ||
            (!n["time_rate_ppm"].empty() && !ReadFinite(n["time_rate_ppm"], &rate_ppm)) ||
            (!n["time_rate_std_ppm"].empty() && !ReadFinite(n["time_rate_std_ppm"], &rate_std_ppm)))
          return fail(key + ".time_offset_s / time_rate_ppm: not finite numbers");
        cc.has_time = true;
        cc.has_rate = !n["time_rate_ppm"].empty();
        cc.time_rate = rate_ppm * 1e-6;
        cc.time_rate_std = rate_std_ppm < 0 ? -1 : rate_std_ppm * 1e-6;
      }
    }
    const cv::FileNode parents = fs["dijkstra_parent"];
    if (parents.isSeq() && static_cast<int>(parents.size()) == r.num_cameras) {
      for (int c = 0; c < r.num_cameras; ++c) {
        int p = -1;
        if (!ReadInt(parents[c], &p) || p < -1 || p >= r.num_cameras)
          return fail("dijkstra_parent: entry " + std::to_string(c) + " is not a camera or -1");
        r.cameras[c].dijkstra_parent = p;
      }
    }
    const cv::FileNode vg = fs["vision_graph"];
    if (vg.isMap()) {
      Eigen::MatrixXd rms, common;
      if (ReadMat(vg["pairwise_rms"], r.num_cameras, r.num_cameras, &rms)) r.pairwise_rms = rms;
      if (ReadMat(vg["common_frames"], r.num_cameras, r.num_cameras, &common) &&
          common.cwiseAbs().maxCoeff() <= INT_MAX)
        r.common_frames = common.cast<int>();
    }
    Eigen::MatrixXd out;
    std::string why;
    if (!fs["outliers"].empty()) {
      if (!ReadMat(fs["outliers"], -INT_MAX, 2, &out, &why)) return fail("outliers: " + why);
      for (int i = 0; i < out.rows(); ++i) {
        const double f = out(i, 0), cam = out(i, 1);
        if (f < 0 || f > kMaxExactFrame || f != std::floor(f) || cam < 0 || cam >= r.num_cameras ||
            cam != std::floor(cam))
          return fail("outliers: row " + std::to_string(i) + " is not (frame, camera)");
        r.outliers.emplace_back(static_cast<int64_t>(f), static_cast<int>(cam));
      }
    }
    double x = 0;
    if (ReadFinite(fs["reprojection_rms_coord"], &x)) r.reprojection_rms_coord = x;
    if (ReadFinite(fs["sigma_px"], &x)) r.sigma_px = x;
    ReadInt(fs["num_wand_frames"], &r.num_wand_frames);
    ReadInt(fs["num_observations"], &r.num_observations);
    const cv::FileNode te = fs["triangle_errors"];
    if (te.isSeq())
      for (const auto& e : te)
        if (ReadFinite(e, &x)) r.triangle_errors.push_back(x);
    const cv::FileNode tn = fs["triangle_names"];
    if (tn.isSeq())
      for (const auto& e : tn)
        if (e.isString()) r.triangle_names.push_back(static_cast<std::string>(e));
  } catch (const std::exception& e) {
    if (error) *error = StorageError(e, path);
    return false;
  }
  int n_cal = 0;
  for (const auto& c : r.cameras) n_cal += c.calibrated ? 1 : 0;
  r.all_calibrated = n_cal == r.num_cameras;
  r.usable = n_cal >= 2;
  if (verdict) *verdict = file_verdict.empty() ? CalibrationVerdict(r) : file_verdict;
  *result = std::move(r);
  return true;
}

}  // namespace vsn
