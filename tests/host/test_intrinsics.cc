// vsncal intrinsics and vsncal convert, end to end: checkerboard images
// rendered through known fisheye and pinhole cameras (inverse mapping of every
// pixel onto the board plane, 4x4 supersampling, blur, noise) are written as
// PNG / PGM files into a temporary folder and calibrated by the real vsncal
// binary; the result must give back the camera (fx, fy within 0.1 %,
// principal point within 0.5 px) and equal or beat OpenCV's own
// cv::fisheye::calibrate / cv::calibrateCamera RMS on the same corners. Also:
// rejection of an outlier view, derivatives of the residual, bad input
// (no board, wrong board size, one image, unreadable files), convert round trip.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <ceres/manifold.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include "host/lib/camera/camera.h"
#include "host/lib/calib/intrinsics.h"

#include "tests/cmocka_cxx.h"  // last

using vsn::BoardSpec;
using vsn::Camera;
using vsn::CameraModelId;
using vsn::Rigid3d;

namespace {

constexpr int kWidth = 640, kHeight = 480;
constexpr int kNumViews = 16;
// 12x9 inner corners of 2 cm: more corners nearer the image edges than a 9x6
// board, which the plumb_bob principal point needs (its standard deviation
// is ~0.3 px here against ~0.45 px with 9x6 and 14 views).
const std::string kBoardArgs = " --board 12x9 --square 0.02 ";

Camera FisheyeTruth() {
  Camera c;
  c.model = CameraModelId::kFisheye;
  c.width = kWidth;
  c.height = kHeight;
  c.params = {262.4, 261.7, 322.3, 236.9, -0.012, 0.018, -0.0085, 0.0012};
  return c;
}

Camera PinholeTruth() {
  Camera c;
  c.model = CameraModelId::kPlumbBob;
  c.width = kWidth;
  c.height = kHeight;
  c.params = {520.5, 518.9, 318.2, 243.6, -0.27, 0.085, 0.0007, -0.0004, -0.011};
  return c;
}

BoardSpec Board() {
  BoardSpec b;
  b.cols = 12;
  b.rows = 9;
  b.square = 0.02;
  return b;
}

// ---- scene ---------------------------------------------------------------------
// Board poses spread over the image (a 4x3 grid of aim points, cycled), the
// board turned towards the camera and tilted 35-60 degrees, whole board and
// half its white margin inside the image.
std::vector<Rigid3d> MakePoses(const Camera& cam, const BoardSpec& b, int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u01(0, 1);
  const double s = b.square;
  const Eigen::Vector3d centre((b.cols - 1) * s / 2, (b.rows - 1) * s / 2, 0);
  std::vector<Eigen::Vector3d> check = vsn::BoardPoints(b);
  const double lo = -1.6 * s, hix = (b.cols + 0.6) * s, hiy = (b.rows + 0.6) * s;
  for (double x : {lo, hix})
    for (double y : {lo, hiy}) check.emplace_back(x, y, 0);
  const double board_w = (b.cols + 1) * s;
  std::vector<Rigid3d> poses;
  for (int tries = 0; static_cast<int>(poses.size()) < n && tries < 200000; ++tries) {
    const int cell = static_cast<int>(poses.size()) % 12;
    const Eigen::Vector2d uv(kWidth * ((cell % 4) + 0.2 + 0.6 * u01(rng)) / 4.0,
                             kHeight * ((cell / 4) + 0.2 + 0.6 * u01(rng)) / 3.0);
    const auto ray = cam.CamFromImg(uv);
    if (!ray) continue;
    const double px = 200 + 120 * u01(rng);
    const double d = cam.MeanFocal() * board_w / px;
    const Eigen::Vector3d c = *ray * d;
    const Eigen::Quaterniond face =
        Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), *ray);
    const double phi = 2 * M_PI * u01(rng);
    const double tilt = (35 + 25 * u01(rng)) * M_PI / 180;
    const double spin = (-25 + 50 * u01(rng)) * M_PI / 180;
    const Eigen::Matrix3d R =
        face.toRotationMatrix() *
        Eigen::AngleAxisd(tilt, Eigen::Vector3d(std::cos(phi), std::sin(phi), 0))
            .toRotationMatrix() *
        Eigen::AngleAxisd(spin, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const Rigid3d pose(R, c - R * centre);
    bool ok = true;
    std::vector<Eigen::Vector2d> proj;
    for (const auto& p : check) {
      Eigen::Vector2d q;
      if (!cam.ImgFromCam(pose * p, &q) || q.x() < 8 || q.y() < 8 || q.x() > kWidth - 9 ||
          q.y() > kHeight - 9) {
        ok = false;
        break;
      }
      proj.push_back(q);
    }
    if (!ok) continue;
    for (int j = 0; j < b.rows && ok; ++j)
      for (int i = 0; i + 1 < b.cols && ok; ++i)
        ok = (proj[j * b.cols + i] - proj[j * b.cols + i + 1]).norm() > 12;
    if (ok) poses.push_back(pose);
  }
  assert_int_equal(static_cast<int>(poses.size()), n);
  return poses;
}

// Bearings at the pixel corners (u, v) = (i - 0.5, j - 0.5): one inverse
// mapping per camera, shared by every view.
struct RayGrid {
  std::vector<Eigen::Vector3d> rays;
  std::vector<char> ok;
};

RayGrid MakeRayGrid(const Camera& cam) {
  RayGrid g;
  g.rays.resize((kWidth + 1) * (kHeight + 1));
  g.ok.resize(g.rays.size());
  for (int j = 0; j <= kHeight; ++j)
    for (int i = 0; i <= kWidth; ++i) {
      const auto r = cam.CamFromImg(Eigen::Vector2d(i - 0.5, j - 0.5));
      g.ok[j * (kWidth + 1) + i] = r.has_value();
      if (r) g.rays[j * (kWidth + 1) + i] = *r;
    }
  return g;
}

constexpr double kBlack = 40, kWhite = 210, kBackground = 110;

double Shade(const BoardSpec& b, double x, double y) {
  const double s = b.square;
  if (x >= -s && x < b.cols * s && y >= -s && y < b.rows * s) {
    const int ix = static_cast<int>(std::floor(x / s)), iy = static_cast<int>(std::floor(y / s));
    return ((ix + iy) & 1) ? kWhite : kBlack;
  }
  if (x >= -2 * s && x < (b.cols + 1) * s && y >= -2 * s && y < (b.rows + 1) * s) return kWhite;
  return kBackground;
}

// The image of the board: board-plane coordinates at the pixel corners,
// bilinear inside a pixel, 4x4 samples; Gaussian blur (sigma 0.6 px) and
// noise (sigma 1.5 DN).
cv::Mat Render(const RayGrid& g, const BoardSpec& b, const Rigid3d& cam_from_board, unsigned seed) {
  const Rigid3d board_from_cam = cam_from_board.Inverse();
  const Eigen::Matrix3d R = board_from_cam.R();
  const Eigen::Vector3d o = board_from_cam.translation;
  std::vector<Eigen::Vector2d> xy(g.rays.size());
  std::vector<char> hit(g.rays.size(), 0);
  for (size_t k = 0; k < g.rays.size(); ++k) {
    if (!g.ok[k]) continue;
    const Eigen::Vector3d d = R * g.rays[k];
    const double t = -o.z() / d.z();
    if (!(t > 0) || !std::isfinite(t)) continue;
    xy[k] = (o + t * d).head<2>();
    hit[k] = 1;
  }
  cv::Mat img(kHeight, kWidth, CV_32F);
  constexpr int S = 4;
  for (int j = 0; j < kHeight; ++j)
    for (int i = 0; i < kWidth; ++i) {
      const int k00 = j * (kWidth + 1) + i, k10 = k00 + 1, k01 = k00 + kWidth + 1, k11 = k01 + 1;
      if (!(hit[k00] && hit[k10] && hit[k01] && hit[k11])) {
        img.at<float>(j, i) = static_cast<float>(kBackground);
        continue;
      }
      double sum = 0;
      for (int sy = 0; sy < S; ++sy)
        for (int sx = 0; sx < S; ++sx) {
          const double a = (sx + 0.5) / S, c = (sy + 0.5) / S;
          const Eigen::Vector2d p =
              (1 - c) * ((1 - a) * xy[k00] + a * xy[k10]) + c * ((1 - a) * xy[k01] + a * xy[k11]);
          sum += Shade(b, p.x(), p.y());
        }
      img.at<float>(j, i) = static_cast<float>(sum / (S * S));
    }
  cv::GaussianBlur(img, img, cv::Size(0, 0), 0.6);
  cv::Mat noise(img.size(), CV_32F);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.5);
  img += noise;
  return img;
}

// ---- helpers -------------------------------------------------------------------
std::string g_tmp;  // per-run temporary folder

std::string VsncalPath() {
  if (const char* bin = std::getenv("VSN_BIN")) return std::string(bin) + "/vsncal";
  // build/<mode>/tests/host/test_intrinsics -> build/<mode>/bin/vsncal
  const auto exe = std::filesystem::read_symlink("/proc/self/exe");
  return (exe.parent_path().parent_path().parent_path() / "bin" / "vsncal").string();
}

struct RunResult {
  int code = -1;
  std::string out, err;
};

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

RunResult Vsncal(const std::string& args) {
  static int n = 0;
  const std::string out = g_tmp + "/run" + std::to_string(n) + ".out";
  const std::string err = g_tmp + "/run" + std::to_string(n++) + ".err";
  const std::string cmd = "'" + VsncalPath() + "' " + args + " >'" + out + "' 2>'" + err + "'";
  const int status = std::system(cmd.c_str());
  RunResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = Slurp(out);
  r.err = Slurp(err);
  std::printf("$ vsncal %s -> %d\n%s%s", args.c_str(), r.code, r.out.c_str(), r.err.c_str());
  return r;
}

bool Contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

// Renders the views of `truth` into folder `dir`; format "png", "pgm" or
// "pgm16" (16-bit PGM holding 10-bit values, as vsn-edge saves frames).
void RenderFolder(const Camera& truth, const std::string& dir, const std::string& format,
                  unsigned seed, std::vector<Rigid3d>* poses_out) {
  std::filesystem::create_directories(dir);
  const BoardSpec b = Board();
  const RayGrid g = MakeRayGrid(truth);
  const auto poses = MakePoses(truth, b, kNumViews, seed);
  for (int v = 0; v < kNumViews; ++v) {
    const cv::Mat img = Render(g, b, poses[v], seed * 100 + v);
    char name[64];
    cv::Mat out;
    // One 16-bit frame in every folder: the vsn-edge --save-frames path.
    if (format == "pgm16" || v == 3) {
      img.convertTo(out, CV_16U, 4.0);
      std::snprintf(name, sizeof name, "/view%02d.pgm", v);
    } else {
      img.convertTo(out, CV_8U);
      std::snprintf(name, sizeof name, "/view%02d.%s", v, format.c_str());
    }
    assert_true(cv::imwrite(dir + name, out));
  }
  if (poses_out) *poses_out = poses;
}

struct Corners {
  std::vector<std::vector<cv::Point3d>> obj;
  std::vector<std::vector<cv::Point2d>> img;
};

// The corners the command found, by the same library function, for OpenCV.
Corners DetectFolder(const std::string& dir) {
  Corners c;
  const BoardSpec b = Board();
  const auto pts = vsn::BoardPoints(b);
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const std::string ext = e.path().extension().string();
    if (ext == ".png" || ext == ".pgm") files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  for (const auto& f : files) {
    cv::Mat gray;
    std::string error;
    assert_true(vsn::LoadGrayImage(f, &gray, &error));
    std::vector<Eigen::Vector2d> corners;
    if (!vsn::DetectBoardCorners(gray, b, &corners)) continue;
    c.obj.emplace_back();
    c.img.emplace_back();
    for (size_t k = 0; k < corners.size(); ++k) {
      c.obj.back().emplace_back(pts[k].x(), pts[k].y(), 0);
      c.img.back().emplace_back(corners[k].x(), corners[k].y());
    }
  }
  return c;
}

double Rms(const std::vector<std::vector<cv::Point2d>>& img,
           const std::vector<std::vector<cv::Point2d>>& proj) {
  double sum = 0;
  int n = 0;
  for (size_t v = 0; v < img.size(); ++v)
    for (size_t k = 0; k < img[v].size(); ++k) {
      const cv::Point2d d = img[v][k] - proj[v][k];
      sum += d.dot(d);
      ++n;
    }
  return std::sqrt(sum / n);
}

// cv::fisheye::calibrate's RMS on the corners: its own initialization, and
// (kinder to it) from a guess f = 0.4 width at the image centre; the better.
double OpenCvFisheyeRms(const Corners& c) {
  double best = HUGE_VAL;
  for (int guess = 0; guess < 2; ++guess) {
    try {
      cv::Matx33d K(0.4 * kWidth, 0, 0.5 * (kWidth - 1), 0, 0.4 * kWidth, 0.5 * (kHeight - 1), 0, 0,
                    1);
      cv::Vec4d D(0, 0, 0, 0);
      std::vector<cv::Mat> rvecs, tvecs;
      int flags = cv::fisheye::CALIB_RECOMPUTE_EXTRINSIC | cv::fisheye::CALIB_FIX_SKEW;
      if (guess) flags |= cv::fisheye::CALIB_USE_INTRINSIC_GUESS;
      cv::fisheye::calibrate(
          c.obj, c.img, cv::Size(kWidth, kHeight), K, D, rvecs, tvecs, flags,
          cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 200, 1e-12));
      std::vector<std::vector<cv::Point2d>> proj(c.obj.size());
      for (size_t v = 0; v < c.obj.size(); ++v)
        cv::fisheye::projectPoints(c.obj[v], proj[v], rvecs[v], tvecs[v], K, D);
      const double rms = Rms(c.img, proj);
      std::printf("OpenCV fisheye (%s): fx %.4f fy %.4f cx %.4f cy %.4f, RMS %.6f px\n",
                  guess ? "from a guess" : "own init", K(0, 0), K(1, 1), K(0, 2), K(1, 2), rms);
      best = std::min(best, rms);
    } catch (const cv::Exception& e) {
      std::printf("cv::fisheye::calibrate failed: %s\n", e.what());
    }
  }
  return best;
}

double OpenCvPinholeRms(const Corners& c) {
  cv::Mat K, D;
  std::vector<cv::Mat> rvecs, tvecs;
  std::vector<std::vector<cv::Point3f>> obj(c.obj.size());
  std::vector<std::vector<cv::Point2f>> img(c.img.size());
  for (size_t v = 0; v < c.obj.size(); ++v) {
    for (const auto& p : c.obj[v]) obj[v].emplace_back(p);
    for (const auto& p : c.img[v]) img[v].emplace_back(p);
  }
  cv::calibrateCamera(
      obj, img, cv::Size(kWidth, kHeight), K, D, rvecs, tvecs, 0,
      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 200, 1e-12));
  std::vector<std::vector<cv::Point2d>> proj(c.obj.size());
  for (size_t v = 0; v < c.obj.size(); ++v) {
    cv::projectPoints(c.obj[v], rvecs[v], tvecs[v], K, D, proj[v]);
  }
  std::printf("OpenCV pinhole: fx %.4f fy %.4f cx %.4f cy %.4f\n", K.at<double>(0, 0),
              K.at<double>(1, 1), K.at<double>(0, 2), K.at<double>(1, 2));
  return Rms(c.img, proj);
}

// Runs vsncal intrinsics on a rendered folder and checks truth and OpenCV.
void CheckRecovery(const Camera& truth, const std::string& dir, const char* model) {
  const std::string out = dir + "/cam.yaml";
  const RunResult r = Vsncal("intrinsics " + kBoardArgs + "--model " + std::string(model) + " '" +
                             dir + "' -o '" + out + "'");
  assert_int_equal(r.code, 0);
  assert_true(Contains(r.out, "coverage"));
  Camera cam;
  std::string error;
  assert_true(vsn::ReadCameraFile(out, &cam, &error));
  assert_true(cam.model == truth.model);
  assert_int_equal(cam.width, kWidth);
  assert_int_equal(cam.height, kHeight);
  cv::FileStorage fs(out, cv::FileStorage::READ);
  const double rms = static_cast<double>(fs["reprojection_rms"]);
  const int num_views = static_cast<int>(fs["num_views"]);
  assert_int_equal(static_cast<int>(fs["view_errors"].size()), kNumViews);
  assert_true(fs["parameter_stddev"].isSeq() || fs["parameter_stddev"].isMap());
  std::printf(
      "%s: fx %.4f (truth %.4f, %.4f %%) fy %.4f (%.4f %%) cx %.3f (%+.3f px) cy %.3f "
      "(%+.3f px), RMS %.4f px, %d views\n",
      model, cam.params[0], truth.params[0], 100 * (cam.params[0] / truth.params[0] - 1),
      cam.params[1], 100 * (cam.params[1] / truth.params[1] - 1), cam.params[2],
      cam.params[2] - truth.params[2], cam.params[3], cam.params[3] - truth.params[3], rms,
      num_views);
  assert_int_equal(num_views, kNumViews);  // clean images: nothing rejected
  assert_true(std::abs(cam.params[0] / truth.params[0] - 1) < 1e-3);
  assert_true(std::abs(cam.params[1] / truth.params[1] - 1) < 1e-3);
  assert_true(std::abs(cam.params[2] - truth.params[2]) < 0.5);
  assert_true(std::abs(cam.params[3] - truth.params[3]) < 0.5);
  assert_true(rms > 0 && rms < 0.3);

  // OpenCV on the very same corners.
  const Corners corners = DetectFolder(dir);
  assert_int_equal(static_cast<int>(corners.obj.size()), kNumViews);
  const double cv_rms = truth.model == CameraModelId::kFisheye ? OpenCvFisheyeRms(corners)
                                                               : OpenCvPinholeRms(corners);
  std::printf("%s: vsncal RMS %.6f px, OpenCV RMS %.6f px\n", model, rms, cv_rms);
  assert_true(rms <= cv_rms + 1e-5);
}

// ---- tests ---------------------------------------------------------------------
int SetupGroup(void**) {
  char tmpl[] = "/tmp/vsn_intrinsics_XXXXXX";
  if (!mkdtemp(tmpl)) return -1;
  g_tmp = tmpl;
  return 0;
}

int TeardownGroup(void**) {
  if (std::getenv("VSN_KEEP_TMP")) {  // for looking at the rendered images
    std::printf("kept %s\n", g_tmp.c_str());
    return 0;
  }
  std::error_code ec;
  std::filesystem::remove_all(g_tmp, ec);
  return 0;
}

void TestFisheyeRecovery(void**) {
  RenderFolder(FisheyeTruth(), g_tmp + "/fisheye", "png", 7, nullptr);
  CheckRecovery(FisheyeTruth(), g_tmp + "/fisheye", "fisheye");
}

void TestPinholeRecovery(void**) {
  RenderFolder(PinholeTruth(), g_tmp + "/pinhole", "pgm", 11, nullptr);
  CheckRecovery(PinholeTruth(), g_tmp + "/pinhole", "plumb_bob");
}

// Corners projected exactly (plus 0.1 px noise); one view shaken by 4 px
// is rejected by name and the rest still give back the camera.
void TestRejectsOutlierView(void**) {
  const Camera truth = FisheyeTruth();
  const BoardSpec b = Board();
  const auto pts = vsn::BoardPoints(b);
  const auto poses = MakePoses(truth, b, 12, 3);
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, 0.05);
  std::vector<vsn::BoardView> views;
  for (int v = 0; v < 12; ++v) {
    vsn::BoardView view;
    view.name = "v" + std::to_string(v) + ".png";
    for (const auto& p : pts) {
      Eigen::Vector2d uv;
      assert_true(truth.ImgFromCam(poses[v] * p, &uv));
      const double scale = v == 5 ? 80.0 : 1.0;  // view 5: 4 px
      view.corners.push_back(uv + scale * Eigen::Vector2d(noise(rng), noise(rng)));
    }
    views.push_back(view);
  }
  vsn::IntrinsicsOptions options;
  const auto s = vsn::CalibrateIntrinsics(b, kWidth, kHeight, views, options);
  assert_true(s.usable);
  assert_int_equal(s.num_views, 11);
  for (int v = 0; v < 12; ++v) assert_int_equal(s.views[v].rejected, v == 5);
  assert_true(s.views[5].rms_px > 2.0);
  assert_true(s.rms_px < 0.08);  // 2-D distances: sqrt(2) x 0.05 px
  assert_int_equal(static_cast<int>(s.param_stddev.size()), 8);
  for (double sd : s.param_stddev) assert_true(sd > 0 && std::isfinite(sd));
  // The errors are within 4 of their standard deviations, and small.
  for (int i = 0; i < 4; ++i) {
    std::printf("param %d: %.4f truth %.4f sd %.4f\n", i, s.camera.params[i], truth.params[i],
                s.param_stddev[i]);
    assert_true(std::abs(s.camera.params[i] - truth.params[i]) < 4 * s.param_stddev[i]);
  }
  assert_true(std::abs(s.camera.params[0] / truth.params[0] - 1) < 2e-3);
  const std::string cov = vsn::FormatCoverage(s);
  std::printf("%s", cov.c_str());
  assert_true(Contains(cov, "8x6"));

  // Too few views is a failure with a reason, not a camera.
  std::vector<vsn::BoardView> two(views.begin(), views.begin() + 2);
  const auto f = vsn::CalibrateIntrinsics(b, kWidth, kHeight, two, options);
  assert_false(f.usable);
  assert_true(Contains(f.message, "at least 3"));
}

// Autodiff Jacobians (times the manifold's PlusJacobian for the quaternion)
// against central differences through Manifold::Plus. (ceres::GradientChecker
// cannot be used under ASan: its ProbeResults holds Eigen matrices allocated
// inside libceres and freed by Eigen's own aligned free in our build.)
template <typename Model>
void CheckGradient(const Camera& cam) {
  // A board 0.5 m ahead, tilted, off-axis (well inside both fields of view).
  const Rigid3d pose(
      Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 0.5).normalized()).toRotationMatrix(),
      Eigen::Vector3d(-0.1, -0.05, 0.5));
  const Eigen::Vector3d p(0.06, 0.09, 0);
  Eigen::Vector2d uv;
  assert_true(cam.ImgFromCam(pose * p, &uv));
  std::unique_ptr<ceres::CostFunction> cost(
      vsn::BoardCornerReprojection<Model>::Create(uv + Eigen::Vector2d(0.3, -0.2), p));
  std::vector<double> intr = cam.params;
  const Eigen::Quaterniond q = pose.rotation;
  double qv[4] = {q.w(), q.x(), q.y(), q.z()};
  double tv[3] = {pose.translation.x(), pose.translation.y(), pose.translation.z()};
  ceres::QuaternionManifold qm;
  const std::vector<const ceres::Manifold*> m = {nullptr, &qm, nullptr};
  std::vector<double*> blocks = {intr.data(), qv, tv};
  const int sizes[3] = {Model::kNumParams, 4, 3};
  std::vector<std::vector<double>> jac(3);
  std::vector<double*> jptr;
  for (int i = 0; i < 3; ++i) {
    jac[i].resize(2 * sizes[i]);
    jptr.push_back(jac[i].data());
  }
  double r0[2], rp[2], rm[2];
  assert_true(cost->Evaluate(blocks.data(), r0, jptr.data()));
  assert_true(std::abs(r0[0] + 0.3) < 1e-9 &&
              std::abs(r0[1] - 0.2) < 1e-9);  // predicted - observed
  for (int i = 0; i < 3; ++i) {
    const int amb = sizes[i];
    const int tan = m[i] ? m[i]->TangentSize() : amb;
    std::vector<double> plus_j(amb * tan, 0.0);  // row-major amb x tan
    if (m[i])
      assert_true(m[i]->PlusJacobian(blocks[i], plus_j.data()));
    else
      for (int k = 0; k < amb; ++k) plus_j[k * tan + k] = 1.0;
    const std::vector<double> x0(blocks[i], blocks[i] + amb);
    for (int k = 0; k < tan; ++k) {
      const double h = 1e-6 * std::max(1.0, std::abs(x0[std::min(k, amb - 1)]));
      std::vector<double> delta(tan, 0.0), xp = x0, xm = x0;
      if (m[i]) {
        delta[k] = h;
        assert_true(m[i]->Plus(x0.data(), delta.data(), xp.data()));
        delta[k] = -h;
        assert_true(m[i]->Plus(x0.data(), delta.data(), xm.data()));
      } else {
        xp[k] += h;
        xm[k] -= h;
      }
      std::copy(xp.begin(), xp.end(), blocks[i]);
      assert_true(cost->Evaluate(blocks.data(), rp, nullptr));
      std::copy(xm.begin(), xm.end(), blocks[i]);
      assert_true(cost->Evaluate(blocks.data(), rm, nullptr));
      std::copy(x0.begin(), x0.end(), blocks[i]);
      for (int r = 0; r < 2; ++r) {
        double analytic = 0.0;
        for (int a = 0; a < amb; ++a) analytic += jac[i][r * amb + a] * plus_j[a * tan + k];
        const double numeric = (rp[r] - rm[r]) / (2 * h);
        if (!(std::abs(analytic - numeric) <= 1e-5 * std::max(1.0, std::abs(analytic)))) {
          std::printf("%s block %d tangent %d residual %d: autodiff %.9g, numeric %.9g\n",
                      Model::kName, i, k, r, analytic, numeric);
          fail();
        }
      }
    }
  }
}

void TestResidualDerivatives(void**) {
  CheckGradient<vsn::FisheyeModel>(FisheyeTruth());
  CheckGradient<vsn::PinholeRadTanModel>(PinholeTruth());
}

void TestBoardSizeParsing(void**) {
  BoardSpec b;
  std::string error;
  assert_true(vsn::ParseBoardSize("9x6", &b, &error));
  assert_int_equal(b.cols, 9);
  assert_int_equal(b.rows, 6);
  for (const char* bad : {"9", "9x", "x6", "9x6x", "1x6", "9 x 6", "-9x6", "9,6"})
    assert_false(vsn::ParseBoardSize(bad, &b, &error));
  assert_true(Contains(error, "COLSxROWS"));
}

// A frame of another camera (the fisheye) among the pinhole's: the command
// rejects it by name and still calibrates from the rest.
void TestCommandRejectsForeignView(void**) {
  const std::string pinhole = g_tmp + "/pinhole", fisheye = g_tmp + "/fisheye";
  if (!std::filesystem::exists(pinhole)) RenderFolder(PinholeTruth(), pinhole, "pgm", 11, nullptr);
  if (!std::filesystem::exists(fisheye)) RenderFolder(FisheyeTruth(), fisheye, "png", 7, nullptr);
  const std::string out = g_tmp + "/mixed.yaml";
  const RunResult r = Vsncal("intrinsics" + kBoardArgs + "--model plumb_bob '" + pinhole + "' '" +
                             fisheye + "/view05.png' -o '" + out + "'");
  assert_int_equal(r.code, 0);
  assert_true(Contains(r.out, "rejected 1 view (error far above the rest): view05.png"));
  cv::FileStorage fs(out, cv::FileStorage::READ);
  assert_int_equal(static_cast<int>(fs["num_views"]), kNumViews);
  const cv::FileNode errors = fs["view_errors"];
  assert_int_equal(static_cast<int>(errors.size()), kNumViews + 1);
  const cv::FileNode last = errors[kNumViews];
  assert_true(static_cast<std::string>(last["file"]) == "view05.png");
  assert_int_equal(static_cast<int>(last["rejected"]), 1);
  assert_true(static_cast<double>(last["rms"]) > 1.0);
  assert_true(static_cast<double>(fs["reprojection_rms"]) < 0.1);
  Camera cam;
  std::string error;
  assert_true(vsn::ReadCameraFile(out, &cam, &error));
  assert_true(std::abs(cam.params[0] / PinholeTruth().params[0] - 1) < 1e-3);
}

// The standard keys of the intrinsics file are WriteCameraFile's, byte for byte.
void TestFileKeepsInterchangeKeys(void**) {
  vsn::IntrinsicsSummary s;
  s.camera = FisheyeTruth();
  s.rms_px = 0.1;
  s.num_views = 1;
  s.param_stddev.assign(8, 0.01);
  vsn::ViewResult v;
  v.name = "a b.png";
  s.views.push_back(v);
  const std::string a = g_tmp + "/plain.yaml", b = g_tmp + "/intr.yaml";
  std::string error;
  assert_true(vsn::WriteCameraFile(a, s.camera, &error));
  assert_true(vsn::WriteIntrinsicsFile(b, Board(), s, &error));
  const std::string plain = Slurp(a), intr = Slurp(b);
  assert_true(intr.size() > plain.size());
  assert_true(intr.compare(0, plain.size(), plain) == 0);
  Camera back;
  assert_true(vsn::ReadCameraFile(b, &back, &error));
  assert_true(back.params == s.camera.params);
  // Nothing is written into a folder that does not exist.
  assert_false(vsn::WriteIntrinsicsFile(g_tmp + "/no/such/dir/x.yaml", Board(), s, &error));
}

// Bad input: each a clear one-line error, exit 1, no output file.
void TestBadInput(void**) {
  const std::string dir = g_tmp + "/bad";
  std::filesystem::create_directories(dir + "/noboard");
  std::filesystem::create_directories(dir + "/one");
  const std::string out = dir + "/cam.yaml";
  // A folder without a board: noise images.
  for (int i = 0; i < 3; ++i) {
    cv::Mat img(kHeight, kWidth, CV_8U);
    cv::RNG rng(i);
    rng.fill(img, cv::RNG::UNIFORM, 0, 255);
    assert_true(cv::imwrite(dir + "/noboard/n" + std::to_string(i) + ".png", img));
  }
  RunResult r = Vsncal("intrinsics " + kBoardArgs + "'" + dir + "/noboard' -o '" + out + "'");
  assert_int_equal(r.code, 1);
  assert_true(Contains(r.err, "no image shows a whole 12x9 board"));
  assert_false(std::filesystem::exists(out));

  // A wrong board size, on the rendered pinhole views (rendered by an earlier test).
  const std::string pinhole = g_tmp + "/pinhole";
  if (!std::filesystem::exists(pinhole)) RenderFolder(PinholeTruth(), pinhole, "pgm", 11, nullptr);
  std::string four;  // a few images: a failed search takes ~0.5 s each
  for (int v = 0; v < 4; ++v) four += " '" + pinhole + "/view0" + std::to_string(v) + ".pgm'";
  r = Vsncal("intrinsics --board 13x10 --square 0.03 --model plumb_bob" + four + " -o '" + out +
             "'");
  assert_int_equal(r.code, 1);
  assert_true(Contains(r.err, "13x10") && Contains(r.err, "check --board"));
  assert_false(std::filesystem::exists(out));

  // A single image.
  std::filesystem::copy_file(pinhole + "/view00.pgm", dir + "/one/view00.pgm");
  r = Vsncal("intrinsics " + kBoardArgs + "'" + dir + "/one' -o '" + out + "'");
  assert_int_equal(r.code, 1);
  assert_true(Contains(r.err, "found in 1 image;") && Contains(r.err, "at least 3"));
  assert_false(std::filesystem::exists(out));

  // An unreadable file among good ones, and a missing one.
  {
    std::ofstream bad(dir + "/broken.png");
    bad << "this is not a PNG\n";
  }
  r = Vsncal("intrinsics " + kBoardArgs + "'" + pinhole + "/view00.pgm' '" + dir +
             "/broken.png' -o '" + out + "'");
  assert_int_equal(r.code, 1);
  assert_true(Contains(r.err, "broken.png: cannot read as an image"));
  r = Vsncal("intrinsics " + kBoardArgs + "'" + dir + "/missing.png' -o '" + out + "'");
  assert_int_equal(r.code, 1);
  assert_true(Contains(r.err, "missing.png: no such file"));
  assert_false(std::filesystem::exists(out));

  // Usage errors.
  r = Vsncal("intrinsics --board 9by6 --square 0.03 '" + pinhole + "' -o '" + out + "'");
  assert_int_equal(r.code, 2);
  assert_true(Contains(r.err, "COLSxROWS"));
  r = Vsncal("intrinsics --board 9x6 '" + pinhole + "' -o '" + out + "'");
  assert_int_equal(r.code, 2);
  assert_true(Contains(r.err, "--square"));
  r = Vsncal("intrinsics " + kBoardArgs + "--model kb8 '" + pinhole + "' -o '" + out + "'");
  assert_int_equal(r.code, 2);
  assert_true(Contains(r.err, "unknown model"));
  assert_false(std::filesystem::exists(out));
}

// Images of the 12x9 board with --board 9x6: the detector finds a 9x6 part of
// it in most views and the fit is poor (RMS ~1 px against ~0.05 px corner
// noise): refused, exit 1, nothing written; the 12x9 board passes (above).
void TestWrongBoardRefused(void**) {
  const std::string pinhole = g_tmp + "/pinhole";
  if (!std::filesystem::exists(pinhole)) RenderFolder(PinholeTruth(), pinhole, "pgm", 11, nullptr);
  std::string views;  // a failed search takes ~0.5 s each: six images
  for (int v : {0, 1, 3, 4, 5, 6}) views += " '" + pinhole + "/view0" + std::to_string(v) + ".pgm'";
  const std::string out = g_tmp + "/wrong_board.yaml";
  const RunResult r = Vsncal("intrinsics --board 9x6 --square 0.02" + views + " -o '" + out + "'");
  assert_int_equal(r.code, 1);
  assert_true(Contains(r.err, "refused, nothing written"));
  assert_true(Contains(r.err, "x the corner noise"));
  assert_true(Contains(r.err, "check --board (it counts inner corners)"));
  assert_false(std::filesystem::exists(out));
}

// The corner-noise estimate: the noise added to exact grid corners is found
// (a perspective grid's curvature does not enter).
void TestCornerNoiseEstimate(void**) {
  const BoardSpec b = Board();
  const Camera cam = PinholeTruth();
  const auto poses = MakePoses(cam, b, 4, 3);
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.1);
  std::vector<vsn::BoardView> views(poses.size());
  for (size_t v = 0; v < poses.size(); ++v)
    for (const auto& p : vsn::BoardPoints(b)) {
      Eigen::Vector2d uv;
      assert_true(cam.ImgFromCam(poses[v] * p, &uv));
      views[v].corners.push_back(uv + Eigen::Vector2d(noise(rng), noise(rng)));
    }
  const double est = vsn::CornerNoisePx(b, views);
  std::printf("corner noise 0.1 px estimated as %.4f px\n", est);
  assert_true(est > 0.08 && est < 0.12);
}

void TestConvertRoundTrip(void**) {
  // The paper's intrinsics (k1, k2, mu, mv, u0, v0, k3, k4, k5).
  const std::string paper = "3.992,1.530,189.406,189.345,320.642,240.745,-3.82091,25.2191,-31.1443";
  const std::string out = g_tmp + "/paper.yaml";
  RunResult r = Vsncal("convert --from-paper " + paper + " --size 640x480 -o '" + out + "'");
  assert_int_equal(r.code, 0);
  Camera cam;
  std::string error;
  assert_true(vsn::ReadCameraFile(out, &cam, &error));
  assert_true(cam.model == CameraModelId::kFisheye);
  const double expect[8] = {189.406 * 3.992, 189.345 * 3.992,  320.642,         240.745,
                            1.530 / 3.992,   -3.82091 / 3.992, 25.2191 / 3.992, -31.1443 / 3.992};
  for (int i = 0; i < 8; ++i) assert_true(cam.params[i] == expect[i]);

  // Back, with the paper's k1: the same nine numbers.
  r = Vsncal("convert '" + out + "' --to-paper --paper-k1 3.992");
  assert_int_equal(r.code, 0);
  std::vector<double> back;
  std::stringstream ss(r.out);
  std::string item;
  while (std::getline(ss, item, ',')) back.push_back(std::stod(item));
  assert_int_equal(static_cast<int>(back.size()), 9);
  const double orig[9] = {3.992,   1.530,    189.406, 189.345, 320.642,
                          240.745, -3.82091, 25.2191, -31.1443};
  for (int i = 0; i < 9; ++i) assert_true(std::abs(back[i] - orig[i]) <= 1e-13 * std::abs(orig[i]));

  // Default k1 = 1: mu = fx, and converting that back gives the same file.
  r = Vsncal("convert '" + out + "' --to-paper");
  assert_int_equal(r.code, 0);
  const std::string line = r.out.substr(0, r.out.find('\n'));
  const std::string out2 = g_tmp + "/paper2.yaml";
  r = Vsncal("convert --from-paper " + line + " --size 640x480 -o '" + out2 + "'");
  assert_int_equal(r.code, 0);
  Camera cam2;
  assert_true(vsn::ReadCameraFile(out2, &cam2, &error));
  for (int i = 0; i < 8; ++i) assert_true(cam2.params[i] == cam.params[i]);

  // Errors.
  r = Vsncal("convert --from-paper 1,2,3 --size 640x480 -o '" + out2 + "'");
  assert_int_equal(r.code, 2);
  assert_true(Contains(r.err, "9 comma-separated"));
  r = Vsncal("convert --from-paper " + paper + " -o '" + out2 + "'");
  assert_int_equal(r.code, 2);
  assert_true(Contains(r.err, "--size"));
  Camera pin = PinholeTruth();
  const std::string pin_path = g_tmp + "/pin.yaml";
  assert_true(vsn::WriteCameraFile(pin_path, pin, &error));
  r = Vsncal("convert '" + pin_path + "' --to-paper");
  assert_int_equal(r.code, 1);
  assert_true(Contains(r.err, "plumb_bob"));
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(TestBoardSizeParsing),
      cmocka_unit_test(TestResidualDerivatives),
      cmocka_unit_test(TestRejectsOutlierView),
      cmocka_unit_test(TestConvertRoundTrip),
      cmocka_unit_test(TestFisheyeRecovery),
      cmocka_unit_test(TestPinholeRecovery),
      cmocka_unit_test(TestCommandRejectsForeignView),
      cmocka_unit_test(TestFileKeepsInterchangeKeys),
      cmocka_unit_test(TestBadInput),
      cmocka_unit_test(TestCornerNoiseEstimate),
      cmocka_unit_test(TestWrongBoardRefused),
  };
  return cmocka_run_group_tests(tests, SetupGroup, TeardownGroup);
}
