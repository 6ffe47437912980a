// vsncal export's formats checked against their own definitions, through
// the calibration.yaml writer and reader: the DLT coefficients reproject
// every point like the calibration (pinhole, no distortion: 1e-6 px, both
// DLTdv origins, metres and millimetres), fisheye and uncalibrated cameras
// are refused for dlt with nothing written, and the opencv-stereo file goes
// through cv::stereoRectify (rectified rows agree, x2' F x1 = 0).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "host/lib/io/calibration_io.h"
#include "host/lib/io/export_formats.h"
#include "host/lib/util/io_util.h"
#include "tests/cmocka_cxx.h"  // last

namespace {

struct TempDir {
  std::string dir;
  TempDir() {
    char tmpl[] = "/tmp/vsn_export_XXXXXX";
    assert_non_null(mkdtemp(tmpl));
    dir = tmpl;
  }
  ~TempDir() { std::system(("rm -rf '" + dir + "'").c_str()); }
};

// A camera at `centre` looking at `target` (image x right, y down).
vsn::Rigid3d LookAt(const Eigen::Vector3d& centre, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - centre).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R;
  R.row(0) = x;
  R.row(1) = y;
  R.row(2) = z;
  return vsn::Rigid3d(R, -R * centre);
}

vsn::Camera Pinhole(double f, double cx, double cy, int w, int h) {
  vsn::Camera c;
  c.model = vsn::CameraModelId::kPlumbBob;
  c.width = w;
  c.height = h;
  c.params = {f, f * 1.001, cx, cy, 0, 0, 0, 0, 0};
  return c;
}

// Three pinhole cameras around a 2 m box, world origin on the floor in it,
// written by the calibration writer and read back by its reader.
vsn::CalibrationResult ThreeCameras(const std::string& dir) {
  vsn::CalibrationResult r;
  r.usable = true;
  r.num_cameras = 3;
  r.world_frame = "triangle";
  const Eigen::Vector3d centres[3] = {{4, 0, 2.5}, {-2, 3.5, 2.4}, {-2, -3.5, 2.6}};
  for (int i = 0; i < 3; ++i) {
    vsn::CameraCalibration c;
    c.calibrated = true;
    c.camera = Pinhole(700 + 50 * i, 320.5 - 3 * i, 240.25 + 2 * i, 640 + 160 * (i == 2),
                       480 + 120 * (i == 2));
    c.cam_from_world = LookAt(centres[i], {0, 0, 1});
    c.observations = 100;
    r.cameras.push_back(c);
  }
  std::string error;
  const std::string path = dir + "/calibration.yaml";
  if (!vsn::WriteCalibration(path, r, &error)) std::printf("%s\n", error.c_str());
  vsn::CalibrationResult back;
  if (!vsn::ReadCalibration(path, &back, &error)) std::printf("%s\n", error.c_str());
  assert_int_equal(back.cameras.size(), 3);
  return back;
}

std::vector<Eigen::Vector3d> Points(int n) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> xy(-1, 1), z(0, 2);
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i < n; ++i) out.emplace_back(xy(rng), xy(rng), z(rng));
  return out;
}

// Reads the dlt CSV: 11 rows, one column per camera.
std::vector<Eigen::Matrix<double, 11, 1>> ReadDltCsv(const std::string& path, int cameras) {
  std::ifstream in(path);
  std::vector<Eigen::Matrix<double, 11, 1>> L(cameras);
  std::string line;
  int row = 0;
  while (std::getline(in, line)) {
    std::stringstream s(line);
    std::string cell;
    int c = 0;
    while (std::getline(s, cell, ',')) {
      assert_true(c < cameras && row < 11);
      L[c][row] = std::strtod(cell.c_str(), nullptr);
      ++c;
    }
    assert_int_equal(c, cameras);
    ++row;
  }
  assert_int_equal(row, 11);
  return L;
}

void test_dlt_reprojects_like_the_calibration(void**) {
  TempDir t;
  const vsn::CalibrationResult calib = ThreeCameras(t.dir);
  const auto points = Points(500);
  double worst = 0;
  int checked = 0;
  for (auto origin : {vsn::DltdvOrigin::kTopLeft, vsn::DltdvOrigin::kBottomLeft}) {
    for (double units : {1.0, 1000.0}) {
      vsn::ExportOptions o;
      o.format = vsn::ExportFormat::kDlt;
      o.origin = origin;
      o.units_per_metre = units;
      std::vector<std::string> notes;
      std::string error;
      const std::string out = t.dir + "/dlt.csv";
      if (!vsn::ExportCalibration(calib, o, out, &notes, &error))
        std::printf("%s\n", error.c_str());
      assert_true(notes.empty());  // no distortion to leave out
      const auto L = ReadDltCsv(out, 3);
      for (int c = 0; c < 3; ++c) {
        const auto& cc = calib.cameras[c];
        for (const auto& X : points) {
          Eigen::Vector2d uv;
          assert_true(cc.camera.ImgFromCam(cc.cam_from_world * X, &uv));
          const Eigen::Vector2d want = vsn::OpenCVToDltdv(uv, cc.camera.height, origin);
          const Eigen::Vector2d got = vsn::DltProject(L[c], units * X);
          worst = std::max(worst, (got - want).cwiseAbs().maxCoeff());
          ++checked;
        }
      }
    }
  }
  std::printf("dlt: %d projections, worst |DLT - calibration| %.3g px\n", checked, worst);
  assert_true(worst < 1e-6);
}

void test_dlt_refuses_fisheye_and_uncalibrated(void**) {
  TempDir t;
  vsn::CalibrationResult calib = ThreeCameras(t.dir);
  vsn::ExportOptions o;
  o.format = vsn::ExportFormat::kDlt;
  std::string error;
  const std::string out = t.dir + "/dlt.csv";
  calib.cameras[1].camera.model = vsn::CameraModelId::kFisheye;
  calib.cameras[1].camera.params.resize(8);
  assert_false(vsn::ExportCalibration(calib, o, out, nullptr, &error));
  std::printf("%s\n", error.c_str());
  assert_true(error.find("cam1 is a fisheye") == 0);
  assert_false(vsn::FileExists(out));
  calib = ThreeCameras(t.dir);
  calib.cameras[2].calibrated = false;
  calib.cameras[2].reason = "too few observations";
  assert_false(vsn::ExportCalibration(calib, o, out, nullptr, &error));
  assert_true(error.find("cam2 was not calibrated") == 0);
  assert_false(vsn::FileExists(out));
  // A world origin at a camera centre (a reference-camera world).
  calib = ThreeCameras(t.dir);
  o.world_origin = -(calib.cameras[0].cam_from_world.R().transpose() *
                     calib.cameras[0].cam_from_world.translation);
  assert_false(vsn::ExportCalibration(calib, o, out, nullptr, &error));
  assert_true(error.find("cam0: the world origin lies in the camera's focal plane") == 0);
  assert_false(vsn::FileExists(out));
}

cv::Mat Read(const cv::FileStorage& fs, const char* key) {
  cv::Mat m;
  fs[key] >> m;
  assert_false(m.empty());
  return m;
}

void test_opencv_stereo_rectifies(void**) {
  TempDir t;
  const vsn::CalibrationResult calib = ThreeCameras(t.dir);
  for (const auto& pair : {std::pair<int, int>{0, 1}, {2, 0}}) {
    vsn::ExportOptions o;
    o.format = vsn::ExportFormat::kOpenCVStereo;
    o.pair_first = pair.first;
    o.pair_second = pair.second;
    std::string error;
    const std::string out = t.dir + "/stereo.yaml";
    assert_true(vsn::ExportCalibration(calib, o, out, nullptr, &error));
    cv::FileStorage fs(out, cv::FileStorage::READ);
    assert_true(fs.isOpened());
    const cv::Mat M1 = Read(fs, "M1"), D1 = Read(fs, "D1"), M2 = Read(fs, "M2"),
                  D2 = Read(fs, "D2"), R = Read(fs, "R"), T = Read(fs, "T"), F = Read(fs, "F");
    cv::Size size1, size2;
    fs["image_size_1"] >> size1;
    fs["image_size_2"] >> size2;
    const auto& c1 = calib.cameras[pair.first];
    const auto& c2 = calib.cameras[pair.second];
    assert_true(size1.width == c1.camera.width && size2.height == c2.camera.height);
    cv::Mat R1, R2, P1, P2, Q;
    cv::stereoRectify(M1, D1, M2, D2, size1, R, T, R1, R2, P1, P2, Q, 0);
    std::vector<cv::Point2d> x1, x2;
    for (const auto& X : Points(200)) {
      Eigen::Vector2d a, b;
      assert_true(c1.camera.ImgFromCam(c1.cam_from_world * X, &a));
      assert_true(c2.camera.ImgFromCam(c2.cam_from_world * X, &b));
      x1.emplace_back(a.x(), a.y());
      x2.emplace_back(b.x(), b.y());
    }
    std::vector<cv::Point2d> r1, r2;
    cv::undistortPoints(x1, r1, M1, D1, R1, P1);
    cv::undistortPoints(x2, r2, M2, D2, R2, P2);
    double worst_row = 0, worst_epipolar = 0;
    for (size_t k = 0; k < x1.size(); ++k) {
      worst_row = std::max(worst_row, std::abs(r1[k].y - r2[k].y));
      const cv::Mat p1 = (cv::Mat_<double>(3, 1) << x1[k].x, x1[k].y, 1);
      const cv::Mat p2 = (cv::Mat_<double>(3, 1) << x2[k].x, x2[k].y, 1);
      const cv::Mat l = F * p1;  // epipolar line in image 2
      const double d = std::abs(p2.dot(l)) / std::hypot(l.at<double>(0), l.at<double>(1));
      worst_epipolar = std::max(worst_epipolar, d);
    }
    std::printf("stereo %d-%d: rectified rows differ by <= %.3g px, epipolar distance <= %.3g px\n",
                pair.first, pair.second, worst_row, worst_epipolar);
    assert_true(worst_row < 1e-6);
    assert_true(worst_epipolar < 1e-6);
  }
}

void test_toml_and_ros_files(void**) {
  TempDir t;
  vsn::CalibrationResult calib = ThreeCameras(t.dir);
  calib.cameras[1].calibrated = false;
  calib.cameras[1].reason = "not seen";
  std::string error;
  std::vector<std::string> notes;
  vsn::ExportOptions o;
  o.format = vsn::ExportFormat::kAnipose;
  assert_true(vsn::ExportCalibration(calib, o, t.dir + "/calibration.toml", &notes, &error));
  assert_int_equal(notes.size(), 1);
  assert_true(notes[0].find("cam1 left out") == 0);
  std::string text;
  assert_true(vsn::ReadWholeFile(t.dir + "/calibration.toml", &text, &error));
  assert_true(text.find("[cam_0]") != std::string::npos &&
              text.find("[cam_2]") != std::string::npos &&
              text.find("[cam_1]") == std::string::npos);
  o.format = vsn::ExportFormat::kRos;
  assert_true(vsn::ExportCalibration(calib, o, t.dir + "/ros", &notes, &error));
  assert_true(vsn::FileExists(t.dir + "/ros/cam0.yaml") &&
              vsn::FileExists(t.dir + "/ros/cam2.yaml") &&
              !vsn::FileExists(t.dir + "/ros/cam1.yaml") &&
              vsn::FileExists(t.dir + "/ros/extrinsics.yaml"));
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_dlt_reprojects_like_the_calibration),
      cmocka_unit_test(test_dlt_refuses_fisheye_and_uncalibrated),
      cmocka_unit_test(test_opencv_stereo_rectifies),
      cmocka_unit_test(test_toml_and_ros_files),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
