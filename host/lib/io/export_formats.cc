#include "host/lib/io/export_formats.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "host/lib/util/io_util.h"
#include "host/lib/util/yaml_util.h"

namespace vsn {

std::optional<ExportFormat> ExportFormatFromName(const std::string& name) {
  if (name == "dlt") return ExportFormat::kDlt;
  if (name == "anipose") return ExportFormat::kAnipose;
  if (name == "pose2sim") return ExportFormat::kPose2Sim;
  if (name == "ros") return ExportFormat::kRos;
  if (name == "opencv-stereo") return ExportFormat::kOpenCVStereo;
  return std::nullopt;
}

const char* ExportFormatNames() {
  return "dlt, anipose, pose2sim, ros, opencv-stereo";
}

bool DltCoefficients(const Camera& camera, const Rigid3d& cam_from_world, double units_per_metre,
                     DltdvOrigin origin, Eigen::Matrix<double, 11, 1>* L, std::string* why) {
  // DLTdv pixel = A * OpenCV pixel (homogeneous), see OpenCVToDltdv.
  Eigen::Matrix3d A = Eigen::Matrix3d::Identity();
  A(0, 2) = 1.0;
  if (origin == DltdvOrigin::kBottomLeft) {
    A(1, 1) = -1.0;
    A(1, 2) = camera.height;
  } else {
    A(1, 2) = 1.0;
  }
  // World coordinates in output units X' = s X: R X + t ~ R X' + s t.
  Eigen::Matrix<double, 3, 4> Rt;
  Rt.leftCols<3>() = cam_from_world.R();
  Rt.col(3) = units_per_metre * cam_from_world.translation;
  const Eigen::Matrix<double, 3, 4> P = A * camera.K() * Rt;
  const double scale = P(2, 3);
  if (!(std::abs(scale) > 1e-12 * P.row(2).head<3>().norm() * units_per_metre)) {
    if (why)
      *why =
          "the world origin lies in the camera's focal plane (DLT's L12 = 1 is impossible; "
          "a reference-camera world has its origin there): give --world-origin X,Y,Z "
          "(metres, a point in front of the cameras) or calibrate with a floor triangle";
    return false;
  }
  const Eigen::Matrix<double, 3, 4> N = P / scale;
  *L << N(0, 0), N(0, 1), N(0, 2), N(0, 3), N(1, 0), N(1, 1), N(1, 2), N(1, 3), N(2, 0), N(2, 1),
      N(2, 2);
  return true;
}

Eigen::Vector2d DltProject(const Eigen::Matrix<double, 11, 1>& L, const Eigen::Vector3d& X) {
  const double w = L[8] * X.x() + L[9] * X.y() + L[10] * X.z() + 1.0;
  return {(L[0] * X.x() + L[1] * X.y() + L[2] * X.z() + L[3]) / w,
          (L[4] * X.x() + L[5] * X.y() + L[6] * X.z() + L[7]) / w};
}

StereoExtrinsics StereoFromPoses(const Camera& cam1, const Rigid3d& cam1_from_world,
                                 const Camera& cam2, const Rigid3d& cam2_from_world,
                                 double units_per_metre) {
  StereoExtrinsics s;
  const Eigen::Matrix3d R1 = cam1_from_world.R(), R2 = cam2_from_world.R();
  s.R = R2 * R1.transpose();
  s.T = units_per_metre * (cam2_from_world.translation - s.R * cam1_from_world.translation);
  Eigen::Matrix3d Tx;
  Tx << 0, -s.T.z(), s.T.y(), s.T.z(), 0, -s.T.x(), -s.T.y(), s.T.x(), 0;
  s.E = Tx * s.R;
  s.F = cam2.K().inverse().transpose() * s.E * cam1.K().inverse();
  if (std::abs(s.F(2, 2)) > 0) s.F /= s.F(2, 2);
  return s;
}

namespace {

// The shortest of %.15g..%.17g that reads back as the same double.
std::string Num(double v) {
  char buf[40];
  for (int digits = 15; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

// A TOML float token (never an integer: python's toml wants homogeneous arrays).
std::string TomlFloat(double v) {
  std::string s = Num(v);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

std::string TomlArray(const std::vector<double>& v) {
  std::string s = "[ ";
  for (size_t i = 0; i < v.size(); ++i) s += TomlFloat(v[i]) + (i + 1 < v.size() ? ", " : "");
  return s + "]";
}

std::string YamlList(const std::vector<double>& v) {
  std::string s = "[";
  for (size_t i = 0; i < v.size(); ++i) s += Num(v[i]) + (i + 1 < v.size() ? ", " : "");
  return s + "]";
}

std::vector<double> Row(const Eigen::Matrix3d& M, int r) {
  return {M(r, 0), M(r, 1), M(r, 2)};
}

Eigen::Vector3d Rodrigues(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

std::vector<double> Dist(const Camera& c) {
  const Eigen::VectorXd d = c.Distortion();
  return std::vector<double>(d.data(), d.data() + d.size());
}

// The calibrated cameras, with a note for each one left out.
std::vector<int> CalibratedCameras(const CalibrationResult& calib,
                                   std::vector<std::string>* notes) {
  std::vector<int> out;
  for (size_t i = 0; i < calib.cameras.size(); ++i) {
    if (calib.cameras[i].calibrated)
      out.push_back(static_cast<int>(i));
    else if (notes)
      notes->push_back("cam" + std::to_string(i) + " left out: not calibrated (" +
                       calib.cameras[i].reason + ")");
  }
  return out;
}

bool ExportDlt(const CalibrationResult& calib, const ExportOptions& o, const std::string& out,
               std::vector<std::string>* notes, std::string* error) {
  const int M = static_cast<int>(calib.cameras.size());
  std::vector<Eigen::Matrix<double, 11, 1>> L(M);
  for (int i = 0; i < M; ++i) {
    const CameraCalibration& c = calib.cameras[i];
    const std::string name = "cam" + std::to_string(i);
    if (!c.calibrated) {
      *error = name + " was not calibrated (" + c.reason +
               "): DLT columns are positional (camera k = column k), so every camera needs one";
      return false;
    }
    if (c.camera.model == CameraModelId::kFisheye) {
      *error = name +
               " is a fisheye (Kannala-Brandt) camera: DLT coefficients are a linear pinhole "
               "projection, and DLTdv/easyWand undistort only Bouguet's plumb_bob model, so no "
               "DLT file can represent it";
      return false;
    }
    std::string why;
    if (!DltCoefficients(c.camera, c.cam_from_world, o.units_per_metre, o.origin, &L[i], &why)) {
      *error = name + ": " + why;
      return false;
    }
    if (Dist(c.camera) != std::vector<double>(5, 0.0) && notes)
      notes->push_back(name +
                       ": its plumb_bob distortion is not in the DLT coefficients (they are the "
                       "pinhole part; undistort the points first, as DLTdv does with a profile)");
  }
  std::string text;
  for (int r = 0; r < 11; ++r) {
    for (int i = 0; i < M; ++i) text += (i ? "," : "") + Num(L[i][r]);
    text += "\n";
  }
  return AtomicWriteFile(out, text, error);
}

// anipose and Pose2Sim share the layout of one camera's table.
std::string TomlCamera(const std::string& key, const std::string& name, const Camera& cam,
                       const Rigid3d& cam_from_world, double units, bool four_distortions,
                       bool always_fisheye_key) {
  const Eigen::Matrix3d K = cam.K();
  std::vector<double> dist = Dist(cam);
  if (four_distortions && cam.model == CameraModelId::kPlumbBob && dist[4] == 0) dist.resize(4);
  const Eigen::Vector3d r = Rodrigues(cam_from_world.R());
  const Eigen::Vector3d t = units * cam_from_world.translation;
  const bool fisheye = cam.model == CameraModelId::kFisheye;
  std::string s = "[" + key + "]\n";
  s += "name = \"" + name + "\"\n";
  s += "size = " + TomlArray({double(cam.width), double(cam.height)}) + "\n";
  s += "matrix = [ " + TomlArray(Row(K, 0)) + ", " + TomlArray(Row(K, 1)) + ", " +
       TomlArray(Row(K, 2)) + "]\n";
  s += "distortions = " + TomlArray(dist) + "\n";
  s += "rotation = " + TomlArray({r.x(), r.y(), r.z()}) + "\n";
  s += "translation = " + TomlArray({t.x(), t.y(), t.z()}) + "\n";
  if (fisheye || always_fisheye_key)
    s += std::string("fisheye = ") + (fisheye ? "true" : "false") + "\n";
  return s + "\n";
}

bool ExportToml(const CalibrationResult& calib, const ExportOptions& o, bool pose2sim,
                const std::string& out, std::vector<std::string>* notes, std::string* error) {
  const std::vector<int> cams = CalibratedCameras(calib, notes);
  if (cams.empty()) {
    *error = "no calibrated camera";
    return false;
  }
  // aniposelib sorts the table names as strings: pad the numbers alike.
  const int width = static_cast<int>(std::to_string(calib.cameras.size()).size());
  std::string text =
      pose2sim ? "# Pose2Sim Calib.toml written by vsncal export (units: see docs/interop.md)\n\n"
               : "# aniposelib calibration.toml written by vsncal export\n\n";
  for (int i : cams) {
    const Camera& cam = calib.cameras[i].camera;
    char key[32];
    if (pose2sim)
      std::snprintf(key, sizeof key, "cam_%02d", i + 1);
    else
      std::snprintf(key, sizeof key, "cam_%0*d", width, i);
    if (pose2sim && cam.model == CameraModelId::kPlumbBob && Dist(cam)[4] != 0 && notes)
      notes->push_back("cam" + std::to_string(i) +
                       ": k3 != 0, so 5 distortion values are written (Pose2Sim's own files have "
                       "4; OpenCV reads both)");
    text += TomlCamera(key, pose2sim ? key : "cam" + std::to_string(i), cam,
                       calib.cameras[i].cam_from_world, o.units_per_metre, pose2sim, pose2sim);
  }
  text += "[metadata]\nadjusted = false\nerror = " + TomlFloat(calib.reprojection_rms_coord) + "\n";
  return AtomicWriteFile(out, text, error);
}

std::string RosMatrix(const char* key, int rows, int cols, const std::vector<double>& data) {
  return std::string(key) + ":\n  rows: " + std::to_string(rows) +
         "\n  cols: " + std::to_string(cols) + "\n  data: " + YamlList(data) + "\n";
}

bool ExportRos(const CalibrationResult& calib, const ExportOptions& o, const std::string& out,
               std::vector<std::string>* notes, std::string* error) {
  const std::vector<int> cams = CalibratedCameras(calib, notes);
  if (cams.empty()) {
    *error = "no calibrated camera";
    return false;
  }
  if (o.units_per_metre != 1.0 && notes)
    notes->push_back("ros: lengths are always metres (REP 103); --units ignored");
  if (!MakeDirs(out, error)) return false;
  DeferredRenames whole;
  std::string tf =
      "# world -> camera optical frames (REP 103: x right, y down, z forward), as a\n"
      "# tf2_msgs/TFMessage for /tf_static: translation = the camera centre in the world\n"
      "# (metres), rotation = the camera's orientation in the world (quaternion x y z w).\n"
      "transforms:\n";
  for (int i : cams) {
    const Camera& cam = calib.cameras[i].camera;
    const Rigid3d& T = calib.cameras[i].cam_from_world;
    const std::string name = "cam" + std::to_string(i);
    const Eigen::Matrix3d K = cam.K();
    std::string s = "image_width: " + std::to_string(cam.width) + "\n";
    s += "image_height: " + std::to_string(cam.height) + "\n";
    s += "camera_name: " + name + "\n";
    s += RosMatrix(
        "camera_matrix", 3, 3,
        {K(0, 0), K(0, 1), K(0, 2), K(1, 0), K(1, 1), K(1, 2), K(2, 0), K(2, 1), K(2, 2)});
    const std::vector<double> d = Dist(cam);
    s += std::string("distortion_model: ") +
         (cam.model == CameraModelId::kFisheye ? "equidistant" : "plumb_bob") + "\n";
    s += RosMatrix("distortion_coefficients", 1, static_cast<int>(d.size()), d);
    s += RosMatrix("rectification_matrix", 3, 3, {1, 0, 0, 0, 1, 0, 0, 0, 1});
    s += RosMatrix("projection_matrix", 3, 4,
                   {K(0, 0), 0, K(0, 2), 0, 0, K(1, 1), K(1, 2), 0, 0, 0, 1, 0});
    if (!AtomicWriteFile(out + "/" + name + ".yaml", s, error)) return false;
    const Eigen::Vector3d centre = -(T.R().transpose() * T.translation);
    const Eigen::Quaterniond q(T.R().transpose());
    tf += "  - header:\n      frame_id: world\n    child_frame_id: " + name +
          "_optical_frame\n    transform:\n      translation: {x: " + Num(centre.x()) +
          ", y: " + Num(centre.y()) + ", z: " + Num(centre.z()) +
          "}\n      rotation: {x: " + Num(q.x()) + ", y: " + Num(q.y()) + ", z: " + Num(q.z()) +
          ", w: " + Num(q.w()) + "}\n";
  }
  if (!AtomicWriteFile(out + "/extrinsics.yaml", tf, error)) return false;
  return whole.Publish(error);
}

bool ExportStereo(const CalibrationResult& calib, const ExportOptions& o, const std::string& out,
                  std::string* error) {
  const int M = static_cast<int>(calib.cameras.size());
  const int a = o.pair_first, b = o.pair_second;
  if (a < 0 || b < 0 || a >= M || b >= M || a == b) {
    *error = "opencv-stereo needs --pair I,J: two different cameras of 0.." + std::to_string(M - 1);
    return false;
  }
  for (int i : {a, b})
    if (!calib.cameras[i].calibrated) {
      *error = "cam" + std::to_string(i) + " was not calibrated (" + calib.cameras[i].reason + ")";
      return false;
    }
  const CameraCalibration &c1 = calib.cameras[a], &c2 = calib.cameras[b];
  if (c1.camera.model != c2.camera.model) {
    *error = "cam" + std::to_string(a) + " is " + CameraModelName(c1.camera.model) + " and cam" +
             std::to_string(b) + " " + CameraModelName(c2.camera.model) +
             ": cv::stereoCalibrate (and cv::fisheye::stereoCalibrate) take one model";
    return false;
  }
  const StereoExtrinsics s = StereoFromPoses(c1.camera, c1.cam_from_world, c2.camera,
                                             c2.cam_from_world, o.units_per_metre);
  try {
    cv::FileStorage fs(
        ".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    fs << "camera_1" << a << "camera_2" << b;
    fs << "distortion_model" << CameraModelName(c1.camera.model);
    fs << "image_size_1" << cv::Size(c1.camera.width, c1.camera.height);
    fs << "image_size_2" << cv::Size(c2.camera.width, c2.camera.height);
    fs << "M1" << ToCvMat(c1.camera.K()) << "D1" << ToCvMat(c1.camera.Distortion());
    fs << "M2" << ToCvMat(c2.camera.K()) << "D2" << ToCvMat(c2.camera.Distortion());
    fs << "R" << ToCvMat(s.R) << "T" << ToCvMat(s.T) << "E" << ToCvMat(s.E) << "F" << ToCvMat(s.F);
    fs << "units_per_metre" << o.units_per_metre;
    return AtomicWriteFile(out, fs.releaseAndGetString(), error);
  } catch (const std::exception& e) {
    *error = std::string("cannot write the FileStorage: ") + e.what();
    return false;
  }
}

}  // namespace

bool ExportCalibration(const CalibrationResult& calibration, const ExportOptions& options,
                       const std::string& out, std::vector<std::string>* notes,
                       std::string* error) {
  std::string why;
  bool ok = false;
  // X_world = X_out + o, so x_cam = R X_out + (t + R o).
  CalibrationResult moved = calibration;
  for (auto& c : moved.cameras)
    c.cam_from_world.translation += c.cam_from_world.R() * options.world_origin;
  const CalibrationResult& calib = moved;
  switch (options.format) {
    case ExportFormat::kDlt:
      ok = ExportDlt(calib, options, out, notes, &why);
      break;
    case ExportFormat::kAnipose:
      ok = ExportToml(calib, options, false, out, notes, &why);
      break;
    case ExportFormat::kPose2Sim:
      ok = ExportToml(calib, options, true, out, notes, &why);
      break;
    case ExportFormat::kRos:
      ok = ExportRos(calib, options, out, notes, &why);
      break;
    case ExportFormat::kOpenCVStereo:
      ok = ExportStereo(calib, options, out, &why);
      break;
  }
  if (!ok && error) *error = why;
  return ok;
}

}  // namespace vsn
