#include "host/lib/calib/world_frame.h"

#include <cmath>

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Dense>

#include "host/lib/geometry/triangulation.h"
#include "host/lib/estimators/cost_functions.h"

namespace vsn {

namespace {

// Reprojection of a known world point through cam_from_ref (constant) and
// ref_from_world (the unknown, q on QuaternionManifold and t).
template <typename Model>
struct KnownPointReprojection {
  KnownPointReprojection(const Camera& cam, const Rigid3d& cam_from_ref,
                         const Eigen::Vector3d& x_world, const Eigen::Vector2d& uv)
      : uv_(uv), x_world_(x_world) {
    for (int i = 0; i < Model::kNumParams; ++i) intrinsics_[i] = cam.params[i];
    const PoseBlock p(cam_from_ref);
    for (int i = 0; i < 4; ++i) q_cam_[i] = p.q[i];
    for (int i = 0; i < 3; ++i) t_cam_[i] = p.t[i];
  }

  template <typename T>
  bool operator()(const T* q, const T* t, T* residuals) const {
    T x[3] = {T(x_world_[0]), T(x_world_[1]), T(x_world_[2])};
    T p_ref[3], p_cam[3], qc[4], intr[Model::kNumParams], uv[2];
    ceres::UnitQuaternionRotatePoint(q, x, p_ref);
    for (int i = 0; i < 3; ++i) p_ref[i] += t[i];
    for (int i = 0; i < 4; ++i) qc[i] = T(q_cam_[i]);
    ceres::UnitQuaternionRotatePoint(qc, p_ref, p_cam);
    for (int i = 0; i < 3; ++i) p_cam[i] += T(t_cam_[i]);
    for (int i = 0; i < Model::kNumParams; ++i) intr[i] = T(intrinsics_[i]);
    if (!Model::ImgFromCam(intr, p_cam, uv)) return false;
    residuals[0] = uv[0] - T(uv_.x());
    residuals[1] = uv[1] - T(uv_.y());
    return true;
  }

  static ceres::CostFunction* Create(const Camera& cam, const Rigid3d& cam_from_ref,
                                     const Eigen::Vector3d& x_world, const Eigen::Vector2d& uv) {
    return new ceres::AutoDiffCostFunction<KnownPointReprojection, 2, 4, 3>(
        new KnownPointReprojection(cam, cam_from_ref, x_world, uv));
  }

 private:
  Eigen::Vector2d uv_;
  Eigen::Vector3d x_world_;
  double intrinsics_[Model::kNumParams];
  double q_cam_[4], t_cam_[3];
};

}  // namespace

bool Kabsch(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst,
            Rigid3d* dst_from_src) {
  const size_t n = src.size();
  if (n < 3 || dst.size() != n) return false;
  Eigen::Vector3d ms = Eigen::Vector3d::Zero(), md = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    ms += src[i];
    md += dst[i];
  }
  ms /= n;
  md /= n;
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < n; ++i) H += (src[i] - ms) * (dst[i] - md).transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d sv = svd.singularValues();
  if (!(sv[1] > 1e-9 * (sv[0] + 1e-300))) return false;  // collinear
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixV() * svd.matrixU().transpose()).determinant() < 0) D(2, 2) = -1;
  const Eigen::Matrix3d R = svd.matrixV() * D * svd.matrixU().transpose();
  *dst_from_src = Rigid3d(R, md - R * ms);
  return true;
}

WorldFrameResult SolveWorldFrame(const std::vector<Camera>& cameras,
                                 const std::vector<Rigid3d>& cam_from_ref,
                                 const std::vector<char>& calibrated,
                                 const std::vector<MarkerObservation>& triangle_obs,
                                 const TriangleSpec& triangle) {
  WorldFrameResult r;
  const int m = static_cast<int>(cameras.size());
  std::vector<const MarkerObservation*> used;
  for (const MarkerObservation& o : triangle_obs) {
    if (o.camera >= 0 && o.camera < m && calibrated[o.camera] && o.marker >= 0 && o.marker < 4)
      used.push_back(&o);
  }
  // 1. Triangulate each marker in the reference frame.
  std::vector<Eigen::Vector3d> src, dst;
  for (int k = 0; k < 4; ++k) {
    std::vector<const Camera*> cams;
    std::vector<Rigid3d> poses;
    std::vector<Eigen::Vector2d> uv;
    for (const MarkerObservation* o : used) {
      if (o->marker != k) continue;
      cams.push_back(&cameras[o->camera]);
      poses.push_back(cam_from_ref[o->camera]);
      uv.push_back(o->uv);
    }
    Eigen::Vector3d X;
    if (!TriangulatePoint(cams, poses, uv, &X, 10)) continue;
    src.push_back(triangle.Centre(k));
    dst.push_back(X);
  }
  r.markers_triangulated = static_cast<int>(src.size());
  if (src.size() < 3) {
    r.why = "the floor triangle: only " + std::to_string(src.size()) +
            " of its 4 markers seen by 2 or more calibrated cameras";
    return r;
  }
  // 2. Kabsch: x_ref = R x_world + t.
  Rigid3d ref_from_world;
  if (!Kabsch(src, dst, &ref_from_world)) {
    r.why = "the floor triangle's triangulated markers are collinear";
    return r;
  }
  // 3. LM on the reprojection error of the known points (eqs. 14-15).
  PoseBlock pose(ref_from_world);
  ceres::Problem problem;
  for (const MarkerObservation* o : used) {
    const Eigen::Vector3d x = triangle.Centre(o->marker);
    const Camera& cam = cameras[o->camera];
    ceres::CostFunction* cost = VisitCameraModel(cam.model, [&](auto model) {
      using Model = decltype(model);
      return KnownPointReprojection<Model>::Create(cam, cam_from_ref[o->camera], x, o->uv);
    });
    problem.AddResidualBlock(cost, nullptr, pose.q, pose.t);
  }
  problem.SetManifold(pose.q, new ceres::QuaternionManifold());
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = 100;
  so.function_tolerance = so.gradient_tolerance = so.parameter_tolerance = 1e-15;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary s;
  ceres::Solve(so, &problem, &s);
  if (!s.IsSolutionUsable()) {
    r.why = "the floor triangle's pose solve failed: " + s.message;
    return r;
  }
  r.ref_from_world = pose.ToRigid();
  double sum = 0;
  for (const MarkerObservation* o : used) {
    const Eigen::Vector3d x = triangle.Centre(o->marker);
    const auto p = Project(cameras[o->camera], cam_from_ref[o->camera] * r.ref_from_world, x);
    if (!p) continue;
    sum += (*p - o->uv).squaredNorm();
    ++r.observations;
  }
  r.rms_px = r.observations ? std::sqrt(sum / r.observations) : 0;
  r.ok = true;
  return r;
}

}  // namespace vsn
