#include "host/lib/resection.h"

#include <algorithm>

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

}  // namespace vsn
