#include "host/lib/estimators/essential.h"

#include <cmath>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SVD>

namespace vsn {

namespace {

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

// Closest essential matrix (Frobenius): singular values (1, 1, 0).
Eigen::Matrix3d ProjectToEssential(const Eigen::Matrix3d& F) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(F, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return svd.matrixU() * Eigen::Vector3d(1, 1, 0).asDiagonal() * svd.matrixV().transpose();
}

}  // namespace

namespace {

// Hartley-style conditioning on the sphere: a rotation that takes the mean
// bearing to +z, then x and y scaled to unit RMS (z kept, so bearings at any
// angle stay finite). Returns T with v' = T v.
Eigen::Matrix3d ConditioningTransform(const std::vector<Eigen::Vector3d>& v) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& b : v) mean += b;
  if (!(mean.norm() > 1e-9)) return Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d R =
      Eigen::Quaterniond::FromTwoVectors(mean.normalized(), Eigen::Vector3d::UnitZ())
          .toRotationMatrix();
  double ss = 0;
  for (const auto& b : v) ss += (R * b).head<2>().squaredNorm();
  const double rms = std::sqrt(ss / v.size());
  const double s = rms > 1e-12 ? 1.0 / rms : 1.0;
  return Eigen::Vector3d(s, s, 1.0).asDiagonal() * R;
}

}  // namespace

std::vector<Eigen::Matrix3d> EssentialEstimator::Estimate(const std::vector<X_t>& x,
                                                          const std::vector<Y_t>& y) {
  const int n = static_cast<int>(x.size());
  if (n < kMinNumSamples || y.size() != x.size()) return {};
  // Conditioned pairs x' = Tx x, y' = Ty y; y'^T E' x' = 0 with
  // E = Ty^T E' Tx. Row i: sum_rc y'_r x'_c E'_rc, e = E' row-major.
  const Eigen::Matrix3d Tx = ConditioningTransform(x), Ty = ConditioningTransform(y);
  Eigen::Matrix<double, 9, 1> e;
  auto row = [&](int i) {
    const Eigen::Vector3d xc = Tx * x[i], yc = Ty * y[i];
    Eigen::Matrix<double, 9, 1> a;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) a[3 * r + c] = yc[r] * xc[c];
    return a;
  };
  if (n <= 32) {
    Eigen::Matrix<double, Eigen::Dynamic, 9> A(n, 9);
    for (int i = 0; i < n; ++i) A.row(i) = row(i).transpose();
    Eigen::JacobiSVD<Eigen::Matrix<double, Eigen::Dynamic, 9>> svd(A, Eigen::ComputeFullV);
    e = svd.matrixV().col(8);
  } else {
    // Many pairs: the 9x9 normal matrix (well scaled after conditioning).
    Eigen::Matrix<double, 9, 9> AtA = Eigen::Matrix<double, 9, 9>::Zero();
    for (int i = 0; i < n; ++i) {
      const Eigen::Matrix<double, 9, 1> a = row(i);
      AtA.noalias() += a * a.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 9, 9>> es(AtA);
    e = es.eigenvectors().col(0);
  }
  Eigen::Matrix3d Ec;
  Ec << e[0], e[1], e[2], e[3], e[4], e[5], e[6], e[7], e[8];
  const Eigen::Matrix3d F = Ty.transpose() * Ec * Tx;
  if (!F.allFinite() || !(F.norm() > 0)) return {};
  return {ProjectToEssential(F)};
}

void EssentialEstimator::Residuals(const std::vector<X_t>& x, const std::vector<Y_t>& y,
                                   const M_t& E, std::vector<double>* residuals) {
  residuals->resize(x.size());
  for (size_t i = 0; i < x.size(); ++i) {
    const Eigen::Vector3d Ex = E * x[i];
    const Eigen::Vector3d Ety = E.transpose() * y[i];
    const double alg = y[i].dot(Ex);
    const Eigen::Vector3d gx = Ety - x[i].dot(Ety) * x[i];  // tangent at x
    const Eigen::Vector3d gy = Ex - y[i].dot(Ex) * y[i];    // tangent at y
    const double den = gx.squaredNorm() + gy.squaredNorm();
    (*residuals)[i] = den > 0 ? std::abs(alg) / std::sqrt(den) : std::abs(alg) * 1e12;
  }
}

Eigen::Matrix3d EssentialFromPose(const Rigid3d& b_from_a) {
  return Skew(b_from_a.translation) * b_from_a.R();
}

std::array<Rigid3d, 4> DecomposeEssential(const Eigen::Matrix3d& E) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(E, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d U = svd.matrixU(), V = svd.matrixV();
  if (U.determinant() < 0) U = -U;
  if (V.determinant() < 0) V = -V;
  Eigen::Matrix3d W;
  W << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  const Eigen::Matrix3d R1 = U * W * V.transpose();
  const Eigen::Matrix3d R2 = U * W.transpose() * V.transpose();
  const Eigen::Vector3d t = U.col(2).normalized();
  return {Rigid3d(R1, t), Rigid3d(R1, -t), Rigid3d(R2, t), Rigid3d(R2, -t)};
}

bool TriangulateBearings(const Rigid3d& b_from_a, const Eigen::Vector3d& x_a,
                         const Eigen::Vector3d& x_b, Eigen::Vector3d* point_in_a, double* depth_a,
                         double* depth_b) {
  // In a's frame: ray a = la * x_a, ray b = c + lb * d with c = b's centre.
  const Eigen::Vector3d c = b_from_a.Center();
  const Eigen::Vector3d d = b_from_a.rotation.conjugate() * x_b;
  // min |la x_a - c - lb d|^2: [x_a.x_a, -x_a.d; x_a.d, -d.d] [la; lb] = [x_a.c; d.c]
  const double aa = x_a.dot(x_a), ad = x_a.dot(d), dd = d.dot(d);
  const double det = -aa * dd + ad * ad;
  if (!(std::abs(det) > 1e-14 * aa * dd)) return false;
  const double ac = x_a.dot(c), dc = d.dot(c);
  const double la = (-dd * ac + ad * dc) / det;
  const double lb = (aa * dc - ad * ac) / det;
  *depth_a = la;
  *depth_b = lb;
  *point_in_a = 0.5 * (la * x_a + c + lb * d);
  return true;
}

int PoseFromEssential(const Eigen::Matrix3d& E, const std::vector<Eigen::Vector3d>& x_a,
                      const std::vector<Eigen::Vector3d>& x_b, const std::vector<char>& mask,
                      Rigid3d* b_from_a) {
  int best = 0;
  for (const Rigid3d& cand : DecomposeEssential(E)) {
    int front = 0;
    for (size_t i = 0; i < x_a.size(); ++i) {
      if (!mask.empty() && !mask[i]) continue;
      Eigen::Vector3d p;
      double da, db;
      if (TriangulateBearings(cand, x_a[i], x_b[i], &p, &da, &db) && da > 0 && db > 0) ++front;
    }
    if (front > best) {
      best = front;
      *b_from_a = cand;
    }
  }
  return best;
}

RelativePoseResult EstimateRelativePose(const std::vector<Eigen::Vector3d>& x_a,
                                        const std::vector<Eigen::Vector3d>& x_b,
                                        const RansacOptions& opt) {
  RelativePoseResult out;
  if (x_a.size() < 8 || x_a.size() != x_b.size()) {
    out.why = std::to_string(x_a.size()) + " correspondences (need 8)";
    return out;
  }
  const auto rep = Ransac<EssentialEstimator>(x_a, x_b, opt);
  out.num_trials = rep.num_trials;
  if (!rep.success || rep.num_inliers < 8) {
    out.why = "RANSAC failed (" + std::to_string(rep.num_inliers) + " inliers)";
    return out;
  }
  out.E = rep.model;
  const int front = PoseFromEssential(rep.model, x_a, x_b, rep.inlier_mask, &out.b_from_a);
  if (front < 8) {
    out.why = "no decomposition with points in front of both cameras";
    return out;
  }
  out.inliers = rep.inlier_mask;
  for (size_t i = 0; i < x_a.size(); ++i) {
    if (!out.inliers[i]) continue;
    Eigen::Vector3d p;
    double da, db;
    if (!(TriangulateBearings(out.b_from_a, x_a[i], x_b[i], &p, &da, &db) && da > 0 && db > 0))
      out.inliers[i] = 0;
  }
  out.num_inliers = 0;
  for (char c : out.inliers) out.num_inliers += c;
  out.ok = out.num_inliers >= 8;
  if (!out.ok) out.why = "too few inliers in front of both cameras";
  return out;
}

}  // namespace vsn
