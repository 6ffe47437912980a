// Camera models: stateless structs of static templated functions over
// `const T* params`, usable with doubles and Ceres jets alike. Every solver,
// cost function and the simulator use these; nothing else projects points.
//
// Conventions: camera frame x right, y down, z along the optical axis; pixel
// (0,0) is the centre of the top-left pixel.
#pragma once

#include <array>
#include <cmath>
#include <optional>

#include <Eigen/Core>

#include <ceres/jet.h>

namespace vsn {

// Kannala-Brandt generic model, exactly OpenCV's `fisheye`:
//   theta = atan2(r, z), theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8)
//   u = fx theta_d x / r + cx,  v = fy theta_d y / r + cy.
// The paper's 9 parameters (k1, k2, mu, mv, u0, v0, k3, k4, k5) map to it by
// fx = mu k1, fy = mv k1, cx = u0, cy = v0, fisheye k1..k4 = k2/k1, k3/k1, k4/k1, k5/k1
// (see PaperToFisheye). Points with theta >= pi/2 (z <= 0) are rejected.
struct FisheyeModel {
  static constexpr int kNumParams = 8;
  static constexpr const char* kName = "fisheye";
  static constexpr int kNumDistortion = 4;
  enum Param { kFx = 0, kFy, kCx, kCy, kK1, kK2, kK3, kK4 };

  template <typename T>
  static bool ImgFromCam(const T* params, const T* p_cam, T* uv) {
    using std::atan2;
    using std::sqrt;
    const T& x = p_cam[0];
    const T& y = p_cam[1];
    const T& z = p_cam[2];
    if (!(z > T(0))) return false;
    const T r2 = x * x + y * y;
    T scale;  // theta_d / r
    if (r2 < T(1e-24) * z * z) {
      // theta ~ r / z near the axis: theta_d / r -> 1 / z (avoids sqrt(0) jets).
      scale = T(1) / z;
    } else {
      const T r = sqrt(r2);
      const T theta = atan2(r, z);
      const T t2 = theta * theta;
      const T theta_d =
          theta *
          (T(1) + t2 * (params[kK1] + t2 * (params[kK2] + t2 * (params[kK3] + t2 * params[kK4]))));
      scale = theta_d / r;
    }
    uv[0] = params[kFx] * scale * x + params[kCx];
    uv[1] = params[kFy] * scale * y + params[kCy];
    return true;
  }

  // Unit bearing of a pixel: Newton on theta with an iteration cap; rejects
  // theta >= pi/2 and a non-monotonic (sign-flipped) distortion polynomial.
  static std::optional<Eigen::Vector3d> CamFromImg(const double* params,
                                                   const Eigen::Vector2d& uv) {
    const double mx = (uv.x() - params[kCx]) / params[kFx];
    const double my = (uv.y() - params[kCy]) / params[kFy];
    const double theta_d = std::sqrt(mx * mx + my * my);
    if (!std::isfinite(theta_d)) return std::nullopt;
    if (theta_d < 1e-15) return Eigen::Vector3d(0, 0, 1);
    const double k1 = params[kK1], k2 = params[kK2], k3 = params[kK3], k4 = params[kK4];
    double theta = theta_d;
    bool converged = false;
    for (int it = 0; it < 30; ++it) {
      const double t2 = theta * theta;
      const double f = theta * (1 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4)))) - theta_d;
      const double df = 1 + t2 * (3 * k1 + t2 * (5 * k2 + t2 * (7 * k3 + t2 * 9 * k4)));
      if (!(df > 0)) return std::nullopt;  // the polynomial folds over: no unique inverse
      const double step = f / df;
      theta -= step;
      if (std::abs(step) < 1e-15 * (1 + theta)) {
        converged = true;
        break;
      }
    }
    if (!converged || !(theta > 0) || theta >= M_PI / 2) return std::nullopt;
    const double s = std::sin(theta) / theta_d;
    return Eigen::Vector3d(mx * s, my * s, std::cos(theta));
  }
};

// Pinhole with radial-tangential distortion, OpenCV's `plumb_bob`
// (k1, k2, p1, p2, k3), parameters fx, fy, cx, cy, k1, k2, p1, p2, k3.
struct PinholeRadTanModel {
  static constexpr int kNumParams = 9;
  static constexpr const char* kName = "plumb_bob";
  static constexpr int kNumDistortion = 5;
  enum Param { kFx = 0, kFy, kCx, kCy, kK1, kK2, kP1, kP2, kK3 };

  template <typename T>
  static void Distort(const T* params, const T& x, const T& y, T* xd, T* yd) {
    const T x2 = x * x, y2 = y * y, xy = x * y;
    const T r2 = x2 + y2;
    const T radial = T(1) + r2 * (params[kK1] + r2 * (params[kK2] + r2 * params[kK3]));
    *xd = x * radial + T(2) * params[kP1] * xy + params[kP2] * (r2 + T(2) * x2);
    *yd = y * radial + params[kP1] * (r2 + T(2) * y2) + T(2) * params[kP2] * xy;
  }

  template <typename T>
  static bool ImgFromCam(const T* params, const T* p_cam, T* uv) {
    if (!(p_cam[2] > T(0))) return false;
    const T x = p_cam[0] / p_cam[2];
    const T y = p_cam[1] / p_cam[2];
    T xd, yd;
    Distort(params, x, y, &xd, &yd);
    uv[0] = params[kFx] * xd + params[kCx];
    uv[1] = params[kFy] * yd + params[kCy];
    return true;
  }

  // Undistortion by Newton with the 2x2 Jacobian (an iteration cap; the result
  // is verified by re-distorting it).
  static std::optional<Eigen::Vector3d> CamFromImg(const double* params,
                                                   const Eigen::Vector2d& uv) {
    const double xd = (uv.x() - params[kCx]) / params[kFx];
    const double yd = (uv.y() - params[kCy]) / params[kFy];
    if (!std::isfinite(xd) || !std::isfinite(yd)) return std::nullopt;
    double x = xd, y = yd;
    for (int it = 0; it < 50; ++it) {
      double fx, fy;
      Distort(params, x, y, &fx, &fy);
      const double ex = fx - xd, ey = fy - yd;
      if (std::abs(ex) < 1e-15 && std::abs(ey) < 1e-15) break;
      // Jacobian of Distort by finite-free analytic derivatives.
      const double k1 = params[kK1], k2 = params[kK2], k3 = params[kK3];
      const double p1 = params[kP1], p2 = params[kP2];
      const double r2 = x * x + y * y;
      const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
      const double dradial = k1 + r2 * (2 * k2 + 3 * k3 * r2);  // d radial / d r2
      const double j00 = radial + 2 * x * x * dradial + 2 * p1 * y + 6 * p2 * x;
      const double j01 = 2 * x * y * dradial + 2 * p1 * x + 2 * p2 * y;
      const double j10 = 2 * x * y * dradial + 2 * p1 * x + 2 * p2 * y;
      const double j11 = radial + 2 * y * y * dradial + 6 * p1 * y + 2 * p2 * x;
      const double det = j00 * j11 - j01 * j10;
      if (!(std::abs(det) > 1e-12)) return std::nullopt;
      x -= (j11 * ex - j01 * ey) / det;
      y -= (-j10 * ex + j00 * ey) / det;
      if (!std::isfinite(x) || !std::isfinite(y)) return std::nullopt;
    }
    double fx, fy;
    Distort(params, x, y, &fx, &fy);
    if (std::abs(fx - xd) > 1e-9 || std::abs(fy - yd) > 1e-9) return std::nullopt;
    return Eigen::Vector3d(x, y, 1).normalized();
  }
};

// Converts the paper's 9 Kannala-Brandt parameters (k1, k2, mu, mv, u0, v0,
// k3, k4, k5) to FisheyeModel's 8 and back. Exact both ways (k1 != 0).
inline Eigen::Matrix<double, 8, 1> PaperToFisheye(const Eigen::Matrix<double, 9, 1>& p) {
  Eigen::Matrix<double, 8, 1> f;
  const double k1 = p[0];
  f << p[2] * k1, p[3] * k1, p[4], p[5], p[1] / k1, p[6] / k1, p[7] / k1, p[8] / k1;
  return f;
}

// The paper's scale is not fixed by OpenCV's parameters: k1 (the paper's) is
// free, traded against mu and mv. `paper_k1` picks it (1 gives mu = fx).
inline Eigen::Matrix<double, 9, 1> FisheyeToPaper(const Eigen::Matrix<double, 8, 1>& f,
                                                  double paper_k1 = 1.0) {
  Eigen::Matrix<double, 9, 1> p;
  const double k1 = paper_k1;
  p << k1, f[4] * k1, f[0] / k1, f[1] / k1, f[2], f[3], f[5] * k1, f[6] * k1, f[7] * k1;
  return p;
}

// A model's projection and its 2x3 Jacobian d(uv)/d(p_cam), by automatic
// differentiation (3-dimensional jets) through Model::ImgFromCam. False when
// the model rejects the point or the result is not finite.
template <typename Model>
bool ImgFromCamJacobian(const double* params, const Eigen::Vector3d& p_cam, Eigen::Vector2d* uv,
                        Eigen::Matrix<double, 2, 3>* d_uv_d_p) {
  using Jet = ceres::Jet<double, 3>;
  constexpr int kN = Model::kNumParams;
  Jet jp[3];
  Jet jk[kN];
  Jet juv[2];
  for (int i = 0; i < 3; ++i) {
    jp[i].a = p_cam[i];  // Jet() is zero: d/d(p_cam) is the unit vector i
    jp[i].v[i] = 1.0;
  }
  for (int i = 0; i < kN; ++i) jk[i].a = params[i];
  const bool ok = Model::ImgFromCam(jk, jp, juv);
  if (!ok) return false;
  for (int r = 0; r < 2; ++r) {
    (*uv)[r] = juv[r].a;
    d_uv_d_p->row(r) = juv[r].v.transpose();
  }
  return uv->allFinite() && d_uv_d_p->allFinite();
}

}  // namespace vsn
