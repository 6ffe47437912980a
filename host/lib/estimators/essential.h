// Relative pose of two cameras from corresponding unit bearings: the
// essential matrix by the 8-point method on the bearings themselves (unit
// vectors are already well conditioned, and unlike pixels or z = 1 points they
// hold for fisheye rays at any angle), projected onto the essential manifold
// (singular values 1, 1, 0); inside a seeded RANSAC (ransac.h) with the
// tangent-space Sampson error on the sphere (radians); decomposed into the
// four (R, t) of the paper's Theorem 1 and resolved by triangulating every
// inlier, keeping the candidate with the most points in front of both
// cameras.
//
// Convention: x_b = R x_a + t (b_from_a), E = [t]x R, and y^T E x = 0 for a
// bearing x in camera a and y in camera b of the same point.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "host/lib/geometry/geometry.h"
#include "host/lib/estimators/ransac.h"

namespace vsn {

struct EssentialEstimator {
  using X_t = Eigen::Vector3d;  // unit bearing in camera a
  using Y_t = Eigen::Vector3d;  // unit bearing in camera b
  using M_t = Eigen::Matrix3d;  // E (unit Frobenius norm / sqrt 2: singular values 1, 1, 0)
  static constexpr int kMinNumSamples = 8;

  // Linear least squares on >= 8 pairs, projected onto the manifold; empty
  // when degenerate.
  static std::vector<M_t> Estimate(const std::vector<X_t>& x, const std::vector<Y_t>& y);
  // Tangent-space Sampson error, radians: |y^T E x| / sqrt(|P_x E^T y|^2 + |P_y E x|^2)
  // with P_v = I - v v^T, the first-order total angular displacement of the
  // two bearings that puts them on an epipolar plane.
  static void Residuals(const std::vector<X_t>& x, const std::vector<Y_t>& y, const M_t& E,
                        std::vector<double>* residuals);
};

// [t]x R of a pose.
Eigen::Matrix3d EssentialFromPose(const Rigid3d& b_from_a);

// The four (R, t) with unit t of an essential matrix (Theorem 1): (R1, t),
// (R1, -t), (R2, t), (R2, -t).
std::array<Rigid3d, 4> DecomposeEssential(const Eigen::Matrix3d& E);

// Mid-point triangulation of two bearings: the point in camera a's frame and
// the depths along each bearing (negative = behind). False when the rays are
// parallel.
bool TriangulateBearings(const Rigid3d& b_from_a, const Eigen::Vector3d& x_a,
                         const Eigen::Vector3d& x_b, Eigen::Vector3d* point_in_a, double* depth_a,
                         double* depth_b);

// The candidate of DecomposeEssential with the most pairs (of those with mask
// set; all when mask is empty) triangulated in front of both cameras.
// Returns that count (0 when none).
int PoseFromEssential(const Eigen::Matrix3d& E, const std::vector<Eigen::Vector3d>& x_a,
                      const std::vector<Eigen::Vector3d>& x_b, const std::vector<char>& mask,
                      Rigid3d* b_from_a);

struct RelativePoseResult {
  bool ok = false;
  std::string why;  // when !ok
  Eigen::Matrix3d E = Eigen::Matrix3d::Zero();
  Rigid3d b_from_a;           // |t| = 1
  std::vector<char> inliers;  // per pair: RANSAC inlier and in front of both cameras
  int num_inliers = 0;
  int num_trials = 0;
};

// RANSAC essential matrix (opt.max_error in radians, e.g. 3 sigma_px / focal)
// and the pose in front of the cameras. Needs >= 8 pairs and >= 8 inliers.
RelativePoseResult EstimateRelativePose(const std::vector<Eigen::Vector3d>& x_a,
                                        const std::vector<Eigen::Vector3d>& x_b,
                                        const RansacOptions& opt);

}  // namespace vsn
