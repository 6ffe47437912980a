// The drift filter of the continuous refinement; see drift_filter.h.
#include "host/lib/track/drift_filter.h"

#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

namespace vsn {

namespace {

constexpr double kDegToRad = M_PI / 180;

Eigen::MatrixXd Symmetric(const Eigen::MatrixXd& m) {
  return 0.5 * (m + m.transpose());
}

}  // namespace

Eigen::Matrix<double, 6, 6> DriftFilter::TangentCovariance(const Rigid3d& pose, double sd_rot,
                                                           double sd_pos) {
  // (w, dC) -> (w, dt): t = -R C, so dt = [w]x t - R dC = -[t]x w - R dC.
  const Eigen::Vector3d t = pose.translation;
  Eigen::Matrix3d tx;
  tx << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
  Eigen::Matrix<double, 6, 6> J = Eigen::Matrix<double, 6, 6>::Zero();
  J.topLeftCorner<3, 3>().setIdentity();
  J.bottomLeftCorner<3, 3>() = -tx;
  J.bottomRightCorner<3, 3>() = -pose.R();
  Eigen::Matrix<double, 6, 1> var;
  var << Eigen::Vector3d::Constant(sd_rot * sd_rot), Eigen::Vector3d::Constant(sd_pos * sd_pos);
  return J * var.asDiagonal() * J.transpose();
}

Eigen::Matrix<double, 6, 6> DriftFilter::RateCovariance(int c) const {
  return TangentCovariance(poses_[c], model_.rate_deg_per_min * kDegToRad / 60,
                           model_.rate_mm_per_min * 1e-3 / 60);
}

void DriftFilter::Init(const std::vector<Rigid3d>& poses, const Eigen::MatrixXd& pose_cov,
                       double t_s, const DriftModel& model) {
  poses_ = poses;
  model_ = model;
  t_s_ = t_s;
  const int M = n();
  v_ = Eigen::VectorXd::Zero(6 * M);
  P_ = Eigen::MatrixXd::Zero(12 * M, 12 * M);
  P_.topLeftCorner(6 * M, 6 * M) = pose_cov;
  for (int c = 0; c < M; ++c) P_.block<6, 6>(6 * M + 6 * c, 6 * M + 6 * c) = RateCovariance(c);
}

void DriftFilter::Predict(double t_s) {
  const double dt = t_s - t_s_;
  if (!(dt > 0)) return;
  const int M = n();
  for (int c = 0; c < M; ++c) poses_[c] = PoseStep(poses_[c], dt * v_.segment<6>(6 * c));
  // F = [I dt I; 0 I].
  const Eigen::MatrixXd Pxx = P_.topLeftCorner(6 * M, 6 * M);
  const Eigen::MatrixXd Pxv = P_.topRightCorner(6 * M, 6 * M);
  const Eigen::MatrixXd Pvv = P_.bottomRightCorner(6 * M, 6 * M);
  P_.topLeftCorner(6 * M, 6 * M) = Pxx + dt * (Pxv + Pxv.transpose()) + dt * dt * Pvv;
  P_.topRightCorner(6 * M, 6 * M) = Pxv + dt * Pvv;
  P_.bottomLeftCorner(6 * M, 6 * M) = P_.topRightCorner(6 * M, 6 * M).transpose();
  const double rate_rot = model_.rate_deg_per_min * kDegToRad / 60;
  const double rate_pos = model_.rate_mm_per_min * 1e-3 / 60;
  const double w = model_.walk_fraction;
  for (int c = 0; c < M; ++c) {
    P_.block<6, 6>(6 * c, 6 * c) += dt * TangentCovariance(poses_[c], w * rate_rot, w * rate_pos);
    P_.block<6, 6>(6 * M + 6 * c, 6 * M + 6 * c) += dt / 60 * RateCovariance(c);
  }
  P_ = Symmetric(P_);
  t_s_ = t_s;
}

DriftFilter DriftFilter::PredictedAt(double t_s) const {
  DriftFilter f = *this;
  f.Predict(t_s);
  return f;
}

bool DriftFilter::Update(const std::vector<char>& active, const std::vector<Rigid3d>& posterior,
                         const Eigen::MatrixXd& posterior_cov) {
  const int M = n();
  std::vector<int> a, u;  // state indices: the window's cameras' poses, the rest
  for (int c = 0; c < M; ++c)
    for (int k = 0; k < 6; ++k) (active[c] ? a : u).push_back(6 * c + k);
  for (int k = 6 * M; k < 12 * M; ++k) u.push_back(k);
  if (a.empty()) return false;
  const Eigen::MatrixXd Paa = P_(a, a);
  const Eigen::MatrixXd Pua = P_(u, a);
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(Paa);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0)) return false;
  const Eigen::MatrixXd K = ldlt.solve(Pua.transpose()).transpose();  // P_ua P_aa^-1
  Eigen::VectorXd da(a.size());
  int row = 0;
  for (int c = 0; c < M; ++c) {
    if (!active[c]) continue;
    da.segment<6>(row) = PoseTangent(poses_[c], posterior[c]);
    row += 6;
  }
  const Eigen::MatrixXd Paa_post = Symmetric(posterior_cov(a, a));
  const Eigen::VectorXd du = K * da;
  const Eigen::MatrixXd Puu = P_(u, u) - K * Pua.transpose() + K * Paa_post * K.transpose();
  const Eigen::MatrixXd Pua_post = K * Paa_post;
  P_(a, a) = Paa_post;
  P_(u, u) = Puu;
  P_(u, a) = Pua_post;
  P_(a, u) = Pua_post.transpose();
  P_ = Symmetric(P_);
  // The state: the window's poses as solved; the others' poses and every
  // velocity moved by the gain.
  for (int c = 0; c < M; ++c)
    if (active[c]) poses_[c] = posterior[c];
  for (size_t i = 0; i < u.size();) {
    const int k = u[i];
    if (k < 6 * M) {  // an inactive camera's pose: 6 consecutive entries
      poses_[k / 6] = PoseStep(poses_[k / 6], du.segment<6>(static_cast<int>(i)));
      i += 6;
    } else {
      v_[k - 6 * M] += du[static_cast<int>(i)];
      i += 1;
    }
  }
  return true;
}

void DriftFilter::Reset(int c, const Rigid3d& pose, const Eigen::Matrix<double, 6, 6>& cov) {
  const int M = n();
  if (c < 0 || c >= M) return;
  poses_[c] = pose;
  v_.segment<6>(6 * c).setZero();
  for (const int k : {6 * c, 6 * M + 6 * c}) {
    P_.middleRows(k, 6).setZero();
    P_.middleCols(k, 6).setZero();
  }
  P_.block<6, 6>(6 * c, 6 * c) = cov;
  P_.block<6, 6>(6 * M + 6 * c, 6 * M + 6 * c) = RateCovariance(c);
}

}  // namespace vsn
