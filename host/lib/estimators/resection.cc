#include "host/lib/estimators/resection.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

namespace vsn {

bool ResectCamera(const Camera& camera, const std::vector<Eigen::Vector3d>& X,
                  const std::vector<Eigen::Vector2d>& uv, const ResectionOptions& options,
                  Rigid3d* cam_from_points, std::vector<int>* inliers) {
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  std::vector<int> index;  // into X / uv
  for (size_t i = 0; i < X.size() && i < uv.size(); ++i) {
    const auto ray = camera.CamFromImg(uv[i]);
    if (!ray || !(ray->z() > 0.05)) continue;
    obj.emplace_back(X[i].x(), X[i].y(), X[i].z());
    img.emplace_back(ray->x() / ray->z(), ray->y() / ray->z());
    index.push_back(static_cast<int>(i));
  }
  const int need = std::max(6, options.min_inliers);
  if (static_cast<int>(obj.size()) < need) return false;
  cv::Mat rvec, tvec, in;
  const double thr = options.threshold_px / camera.MeanFocal();
  try {
    if (!cv::solvePnPRansac(obj, img, cv::Mat::eye(3, 3, CV_64F), cv::noArray(), rvec, tvec, false,
                            options.max_trials, thr, 0.999, in, cv::SOLVEPNP_EPNP) ||
        in.rows < need)
      return false;
    if (options.refine) {
      std::vector<cv::Point3d> obj_in;
      std::vector<cv::Point2d> img_in;
      for (int r = 0; r < in.rows; ++r) {
        obj_in.push_back(obj[in.at<int>(r)]);
        img_in.push_back(img[in.at<int>(r)]);
      }
      try {
        cv::solvePnPRefineLM(obj_in, img_in, cv::Mat::eye(3, 3, CV_64F), cv::noArray(), rvec, tvec);
      } catch (const cv::Exception&) {
        // RANSAC's pose stands
      }
    }
  } catch (const cv::Exception&) {
    return false;
  }
  cv::Mat Rm;
  cv::Rodrigues(rvec, Rm);
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  for (int i = 0; i < 3; ++i) {
    t[i] = tvec.at<double>(i);
    for (int j = 0; j < 3; ++j) R(i, j) = Rm.at<double>(i, j);
  }
  if (!R.allFinite() || !t.allFinite()) return false;
  *cam_from_points = Rigid3d(Eigen::Quaterniond(R).normalized(), t);
  if (inliers) {
    inliers->clear();
    for (int r = 0; r < in.rows; ++r) inliers->push_back(index[in.at<int>(r)]);
  }
  return true;
}

bool PoseJacobian(const Camera& camera, const Rigid3d& cam_from_world, const Eigen::Vector3d& X,
                  Eigen::Vector2d* uv, Eigen::Matrix<double, 2, 6>* J) {
  const Eigen::Vector3d p = cam_from_world * X;
  if (!(p.z() > 0.05)) return false;
  Eigen::Matrix<double, 2, 3> d;
  if (!camera.ImgFromCam(p, uv, &d)) return false;
  Eigen::Matrix3d px;  // d(w x p)/dw = -[p]x
  px << 0, p.z(), -p.y(), -p.z(), 0, p.x(), p.y(), -p.x(), 0;
  J->leftCols<3>() = d * px;
  J->rightCols<3>() = d;
  return uv->allFinite() && J->allFinite();
}

Eigen::Matrix<double, 6, 1> PoseDifference(const Rigid3d& a, const Rigid3d& b) {
  const Eigen::AngleAxisd aa(b.rotation * a.rotation.conjugate());
  Eigen::Matrix<double, 6, 1> d;
  d.head<3>() = aa.angle() * aa.axis();
  d.tail<3>() = b.translation - (b.rotation * a.rotation.conjugate()) * a.translation;
  return d;
}

bool RefineCameraPose(const Camera& camera, const std::vector<Eigen::Vector3d>& X,
                      const std::vector<Eigen::Vector2d>& uv,
                      const std::vector<Eigen::Matrix2d>* info, Rigid3d* cam_from_world,
                      Eigen::Matrix<double, 6, 6>* cov_per_px2, double* rms_px) {
  const size_t n = std::min(X.size(), uv.size());
  if (n < 6 || (info && info->size() < n)) return false;
  Rigid3d pose = *cam_from_world;
  constexpr int kIterations = 10;
  Eigen::Matrix<double, 6, 6> H;
  double sum2 = 0;
  for (int it = 0; it <= kIterations; ++it) {
    H.setZero();
    Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
    sum2 = 0;
    int used = 0;
    for (size_t i = 0; i < n; ++i) {
      Eigen::Vector2d p;
      Eigen::Matrix<double, 2, 6> J;
      if (!PoseJacobian(camera, pose, X[i], &p, &J)) continue;
      const Eigen::Vector2d r = p - uv[i];
      const Eigen::Matrix2d W = info ? (*info)[i] : Eigen::Matrix2d::Identity();
      H += J.transpose() * W * J;
      g += J.transpose() * W * r;
      sum2 += r.squaredNorm();
      used++;
    }
    if (used < 6) return false;
    if (rms_px) *rms_px = std::sqrt(sum2 / used);
    if (it == kIterations) break;
    const Eigen::Matrix<double, 6, 1> step = -H.ldlt().solve(g);
    if (!step.allFinite()) return false;
    const Eigen::Vector3d w = step.head<3>();
    const Eigen::Quaterniond dq(Eigen::AngleAxisd(
        w.norm(), w.norm() > 0 ? Eigen::Vector3d(w.normalized()) : Eigen::Vector3d::UnitX()));
    pose = Rigid3d(dq * pose.rotation, dq * pose.translation + step.tail<3>());
    if (step.norm() < 1e-12) it = kIterations - 1;  // converged: evaluate once more
  }
  Eigen::FullPivLU<Eigen::Matrix<double, 6, 6>> lu(H);
  if (!lu.isInvertible()) return false;
  *cov_per_px2 = lu.inverse();
  *cam_from_world = pose;
  return cov_per_px2->allFinite();
}

}  // namespace vsn
