// One harness for every camera model: pixel -> ray -> pixel, projection
// against OpenCV (cv::fisheye::projectPoints, cv::projectPoints) and by hand,
// autodiff Jacobians against finite differences, cheirality, the paper's
// 9-parameter conversion, and the camera file round trip and its errors.
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include <ceres/ceres.h>
#include <opencv2/calib3d.hpp>

#include "host/lib/camera/camera.h"
#include "host/lib/dataset/dataset.h"
#include "host/lib/util/io_util.h"

#include "tests/cmocka_cxx.h"  // last

using vsn::Camera;
using vsn::CameraModelId;

namespace {

// The paper's intrinsics (k1, k2, mu, mv, u0, v0, k3, k4, k5).
Camera PaperCamera() {
  Eigen::Matrix<double, 9, 1> p;
  p << 3.992, 1.530, 189.406, 189.345, 320.642, 240.745, -3.82091, 25.2191, -31.1443;
  const auto f = vsn::PaperToFisheye(p);
  Camera c;
  c.model = CameraModelId::kFisheye;
  c.width = 640;
  c.height = 480;
  c.params.assign(f.data(), f.data() + 8);
  return c;
}

Camera PinholeCamera() {
  Camera c;
  c.model = CameraModelId::kPlumbBob;
  c.width = 1280;
  c.height = 1024;
  c.params = {900.0, 905.0, 642.3, 511.7, -0.21, 0.08, 0.0012, -0.0007, -0.015};
  return c;
}

// Random points in front of the camera that project inside the image.
std::vector<Eigen::Vector3d> VisiblePoints(const Camera& cam, int n, std::mt19937* rng) {
  std::uniform_real_distribution<double> uu(0, cam.width - 1), vv(0, cam.height - 1), dd(0.5, 20.0);
  std::vector<Eigen::Vector3d> pts;
  while (static_cast<int>(pts.size()) < n) {
    const Eigen::Vector2d uv(uu(*rng), vv(*rng));
    const auto ray = cam.CamFromImg(uv);
    assert_true(ray.has_value());
    pts.push_back(*ray * dd(*rng));
  }
  return pts;
}

void CheckRoundTrip(const Camera& cam) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> uu(0, cam.width - 1), vv(0, cam.height - 1);
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector2d uv(uu(rng), vv(rng));
    const auto ray = cam.CamFromImg(uv);
    assert_true(ray.has_value());
    assert_true(std::abs(ray->norm() - 1.0) < 1e-12);
    Eigen::Vector2d back;
    assert_true(cam.ImgFromCam(*ray * 3.7, &back));
    assert_true((back - uv).norm() < 1e-9);
  }
  // the principal point maps to the optical axis and back
  const auto axis = cam.CamFromImg(Eigen::Vector2d(cam.params[2], cam.params[3]));
  assert_true(axis.has_value() && (*axis - Eigen::Vector3d(0, 0, 1)).norm() < 1e-12);
  Eigen::Vector2d c;
  assert_true(cam.ImgFromCam(Eigen::Vector3d(0, 0, 2), &c));
  assert_true(std::abs(c.x() - cam.params[2]) < 1e-12 && std::abs(c.y() - cam.params[3]) < 1e-12);
}

void CheckCheirality(const Camera& cam) {
  Eigen::Vector2d uv;
  assert_false(cam.ImgFromCam(Eigen::Vector3d(0.1, 0.2, -1.0), &uv));
  assert_false(cam.ImgFromCam(Eigen::Vector3d(0.1, 0.2, 0.0), &uv));
}

void CheckAgainstOpenCV(const Camera& cam) {
  std::mt19937 rng(2);
  const auto pts = VisiblePoints(cam, 500, &rng);
  std::vector<cv::Point3d> obj;
  for (const auto& p : pts) obj.emplace_back(p.x(), p.y(), p.z());
  cv::Mat K = (cv::Mat_<double>(3, 3) << cam.params[0], 0, cam.params[2], 0, cam.params[1],
               cam.params[3], 0, 0, 1);
  cv::Mat D(static_cast<int>(cam.params.size()) - 4, 1, CV_64F);
  for (int i = 0; i < D.rows; ++i) D.at<double>(i) = cam.params[4 + i];
  std::vector<cv::Point2d> img;
  const cv::Vec3d rvec(0, 0, 0), tvec(0, 0, 0);
  if (cam.model == CameraModelId::kFisheye) {
    cv::fisheye::projectPoints(obj, img, rvec, tvec, K, D);
  } else {
    cv::projectPoints(obj, rvec, tvec, K, D, img);
  }
  double worst = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    Eigen::Vector2d uv;
    assert_true(cam.ImgFromCam(pts[i], &uv));
    worst = std::max(worst, (uv - Eigen::Vector2d(img[i].x, img[i].y)).norm());
  }
  std::printf("  %s: max |ours - OpenCV| = %.3g px over %zu points\n",
              vsn::CameraModelName(cam.model), worst, pts.size());
  assert_true(worst < 1e-9);
}

// Autodiff Jacobians (through the Jet path, incl. the on-axis branch) against
// central differences, with respect to both the point and the parameters.
template <typename Model>
struct ProjectFunctor {
  template <typename T>
  bool operator()(const T* params, const T* point, T* uv) const {
    return Model::ImgFromCam(params, point, uv);
  }
};

template <typename Model>
void CheckJacobians(const Camera& cam) {
  std::mt19937 rng(3);
  auto pts = VisiblePoints(cam, 50, &rng);
  pts.push_back(Eigen::Vector3d(0, 0, 3));  // exactly on the axis
  pts.push_back(Eigen::Vector3d(1e-9, -1e-9, 3));
  auto* cost = new ceres::AutoDiffCostFunction<ProjectFunctor<Model>, 2, Model::kNumParams, 3>(
      new ProjectFunctor<Model>);
  std::unique_ptr<ceres::CostFunction> owner(cost);
  for (const auto& p : pts) {
    std::vector<double> params = cam.params;
    double point[3] = {p.x(), p.y(), p.z()};
    const double* blocks[2] = {params.data(), point};
    double uv[2], jp[2 * Model::kNumParams], jx[6];
    double* jac[2] = {jp, jx};
    assert_true(cost->Evaluate(blocks, uv, jac));
    for (int b = 0; b < 2; ++b) {
      const int n = b == 0 ? Model::kNumParams : 3;
      double* x = b == 0 ? params.data() : point;
      for (int k = 0; k < n; ++k) {
        const double h = 1e-6 * std::max(1.0, std::abs(x[k]));
        const double x0 = x[k];
        double up[2], um[2];
        x[k] = x0 + h;
        Model::ImgFromCam(params.data(), point, up);
        x[k] = x0 - h;
        Model::ImgFromCam(params.data(), point, um);
        x[k] = x0;
        for (int r = 0; r < 2; ++r) {
          const double fd = (up[r] - um[r]) / (2 * h);
          const double ad = jac[b][r * n + k];
          if (std::abs(fd - ad) > 1e-4 * std::max(1.0, std::abs(fd))) {
            std::printf("jacobian mismatch block %d k %d r %d: ad %g fd %g at (%g %g %g)\n", b, k,
                        r, ad, fd, p.x(), p.y(), p.z());
            fail();
          }
        }
      }
    }
  }
}

void test_fisheye_model(void**) {
  const Camera cam = PaperCamera();
  CheckRoundTrip(cam);
  CheckCheirality(cam);
  CheckAgainstOpenCV(cam);
  CheckJacobians<vsn::FisheyeModel>(cam);
}

void test_pinhole_model(void**) {
  const Camera cam = PinholeCamera();
  CheckRoundTrip(cam);
  CheckCheirality(cam);
  CheckAgainstOpenCV(cam);
  CheckJacobians<vsn::PinholeRadTanModel>(cam);
}

void test_hand_computed(void**) {
  // fisheye: point (1, 0, 1): theta = pi/4, theta_d = theta (1 + k1 theta^2 + ...)
  Camera f;
  f.model = CameraModelId::kFisheye;
  f.width = 640;
  f.height = 480;
  f.params = {500, 400, 320, 240, 0.1, 0, 0, 0};
  Eigen::Vector2d uv;
  assert_true(f.ImgFromCam(Eigen::Vector3d(1, 0, 1), &uv));
  const double th = M_PI / 4, thd = th * (1 + 0.1 * th * th);
  assert_true(std::abs(uv.x() - (500 * thd + 320)) < 1e-12);
  assert_true(std::abs(uv.y() - 240) < 1e-12);
  // plumb_bob: (0.1, 0.2, 1) with k1 only: radial 1 + k1 r^2
  Camera p;
  p.model = CameraModelId::kPlumbBob;
  p.width = 640;
  p.height = 480;
  p.params = {500, 400, 320, 240, -0.2, 0, 0, 0, 0};
  assert_true(p.ImgFromCam(Eigen::Vector3d(0.1, 0.2, 1), &uv));
  const double rad = 1 - 0.2 * 0.05;
  assert_true(std::abs(uv.x() - (500 * 0.1 * rad + 320)) < 1e-12);
  assert_true(std::abs(uv.y() - (400 * 0.2 * rad + 240)) < 1e-12);
}

void test_paper_conversion(void**) {
  Eigen::Matrix<double, 9, 1> p;
  p << 3.992, 1.530, 189.406, 189.345, 320.642, 240.745, -3.82091, 25.2191, -31.1443;
  const auto f = vsn::PaperToFisheye(p);
  assert_true(std::abs(f[0] - 3.992 * 189.406) < 1e-9);
  assert_true(std::abs(f[4] - 1.530 / 3.992) < 1e-12);
  const auto back = vsn::FisheyeToPaper(f, p[0]);
  assert_true((back - p).norm() < 1e-9);
}

void test_camera_file_round_trip_and_errors(void**) {
  char tmpl[] = "/tmp/vsn_cam_XXXXXX";
  assert_non_null(mkdtemp(tmpl));
  const std::string dir = tmpl;
  std::string err;
  for (const Camera& cam : {PaperCamera(), PinholeCamera()}) {
    const std::string path = dir + "/cam0.yaml";
    assert_true(vsn::WriteCameraFile(path, cam, &err));
    std::string text;
    assert_true(vsn::ReadWholeFile(path, &text, &err));
    assert_true(text.rfind("%YAML:1.0", 0) == 0);
    Camera back;
    assert_true(vsn::ReadCameraFile(path, &back, &err));
    assert_true(back.model == cam.model && back.width == cam.width && back.height == cam.height);
    for (size_t i = 0; i < cam.params.size(); ++i) assert_true(back.params[i] == cam.params[i]);
  }
  // errors name the file and the problem
  Camera c;
  assert_false(vsn::ReadCameraFile(dir + "/missing.yaml", &c, &err));
  assert_non_null(strstr(err.c_str(), "missing.yaml"));
  assert_true(vsn::AtomicWriteFile(dir + "/bad.yaml",
                                   "%YAML:1.0\nimage_width: 640\nimage_height: 480\n"
                                   "distortion_model: kb\n",
                                   &err));
  assert_false(vsn::ReadCameraFile(dir + "/bad.yaml", &c, &err));
  assert_non_null(strstr(err.c_str(), "distortion_model"));
  assert_true(vsn::AtomicWriteFile(dir + "/garbage.yaml", "%YAML:1.0\n: : [\n", &err));
  assert_false(vsn::ReadCameraFile(dir + "/garbage.yaml", &c, &err));
  assert_non_null(strstr(err.c_str(), "garbage.yaml"));
  std::string cmd = "rm -rf " + dir;
  assert_int_equal(system(cmd.c_str()), 0);
}

void test_dataset_round_trip_and_errors(void**) {
  char tmpl[] = "/tmp/vsn_ds_XXXXXX";
  assert_non_null(mkdtemp(tmpl));
  const std::string dir = tmpl;
  vsn::Dataset d;
  d.cameras = {PaperCamera(), PinholeCamera()};
  d.wand.L_AB = 0.2;
  d.wand.L_BC = 0.4;
  d.blobs = {{0, 0, {10.5, 20.25}}, {0, 1, {100.125, 200.0}}, {3, 1, {1.0, 2.0}}};
  d.has_triangle = true;
  d.triangle.markers << 0, 0, 0, 0.3, 0, 0, 0.9, 0, 0, 0, 0.4, 0;
  d.triangle_blobs = {{0, 0, {300, 200}}};
  std::string err;
  assert_true(vsn::WriteDataset(dir, d, &err));
  vsn::Dataset back;
  assert_true(vsn::ReadDataset(dir, &back, &err));
  assert_int_equal(back.cameras.size(), 2);
  assert_int_equal(back.blobs.size(), 3);
  assert_true((back.blobs[1].uv - d.blobs[1].uv).norm() < 1e-6);
  assert_true(back.wand.markers == 3 && back.wand.L_AB == 0.2 && back.wand.L_BC == 0.4);
  assert_true(back.has_triangle && (back.triangle.markers - d.triangle.markers).norm() < 1e-12);
  assert_true(back.triangle.names.size() == 4 && back.triangle.names[3] == "D");

  struct Bad {
    const char* csv;
    const char* expect;
  } bad[] = {
      {"frame,camera,u,v\n0,2,1,1\n", "blobs.csv:2: camera 2 has no camera file"},
      {"frame,camera,u,v\n0,0,nan,1\n", "blobs.csv:2: u or v is not finite"},
      {"frame,camera,u,v\n0,0,1,1\n1,0,700,1\n", "blobs.csv:3: (700, 1) is outside"},
      {"frame,camera,u,v\n0,0,1\n", "blobs.csv:2: expected"},
      {"f,c,u,v\n", "blobs.csv:1: header"},
      {"frame,camera,u,v\nx,0,1,1\n", "blobs.csv:2: frame must be"},
  };
  for (const auto& b : bad) {
    assert_true(vsn::AtomicWriteFile(dir + "/blobs.csv", b.csv, &err));
    assert_false(vsn::ReadDataset(dir, &back, &err));
    if (!strstr(err.c_str(), b.expect)) {
      std::printf("expected '%s' in '%s'\n", b.expect, err.c_str());
      fail();
    }
  }
  assert_true(vsn::AtomicWriteFile(dir + "/blobs.csv", "frame,camera,u,v,area\n0,0,1,1,5\n", &err));
  assert_true(vsn::ReadDataset(dir, &back, &err));
  assert_true(vsn::AtomicWriteFile(dir + "/wand.yaml", "%YAML:1.0\nL_AB: -0.2\nL_BC: 0.4\n", &err));
  assert_false(vsn::ReadDataset(dir, &back, &err));
  assert_non_null(strstr(err.c_str(), "wand.yaml: impossible wand lengths"));
  std::string cmd = "rm -rf " + dir;
  assert_int_equal(system(cmd.c_str()), 0);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_fisheye_model),
      cmocka_unit_test(test_pinhole_model),
      cmocka_unit_test(test_hand_computed),
      cmocka_unit_test(test_paper_conversion),
      cmocka_unit_test(test_camera_file_round_trip_and_errors),
      cmocka_unit_test(test_dataset_round_trip_and_errors),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
