// Continuous refinement of the camera poses; see calib_refine.h.
#include "host/lib/track/calib_refine.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

#include <ceres/ceres.h>
#include <ceres/dynamic_autodiff_cost_function.h>
#include <ceres/rotation.h>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include "host/lib/optim/bundle.h"
#include "host/lib/optim/bundle_lm.h"
#include "host/lib/estimators/cost_functions.h"

namespace vsn {

namespace {

constexpr double kGaugeWeight = 1e3;  // px per metre of constraint (any > 0 holds at the optimum)

// The 7 gauge constraints (calib_refine.h) on the centres C_i = -R_i^T t_i
// of n cameras, q_i (Ceres order w, x, y, z) and t_i, against C0_i.
template <typename T>
void GaugeResiduals(const std::vector<Eigen::Vector3d>& c0, const T* const* q, const T* const* t,
                    T* r) {
  const size_t n = c0.size();
  Eigen::Vector3d m0 = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& c : c0) m0 += c;
  m0 /= static_cast<double>(n);
  double s0 = 0;
  for (const Eigen::Vector3d& c : c0) s0 += (c - m0).squaredNorm();
  const double inv = 1.0 / std::sqrt(std::max(s0, 1e-12));
  std::vector<Eigen::Matrix<T, 3, 1>> C(n);
  Eigen::Matrix<T, 3, 1> m = Eigen::Matrix<T, 3, 1>::Zero();
  for (size_t i = 0; i < n; ++i) {
    const T qc[4] = {q[i][0], -q[i][1], -q[i][2], -q[i][3]};
    T out[3];
    ceres::UnitQuaternionRotatePoint(qc, t[i], out);
    for (int k = 0; k < 3; ++k) C[i][k] = -out[k];
    m += C[i];
  }
  m /= T(static_cast<double>(n));
  Eigen::Matrix<T, 3, 1> rot = Eigen::Matrix<T, 3, 1>::Zero();
  T scale = T(-s0);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Matrix<T, 3, 1> a = (c0[i] - m0).template cast<T>();
    const Eigen::Matrix<T, 3, 1> b = C[i] - m;
    scale += a.dot(b);
    rot += a.cross(b);
  }
  for (int k = 0; k < 3; ++k) r[k] = m[k] - T(m0[k]);
  r[3] = scale * T(inv);
  for (int k = 0; k < 3; ++k) r[4 + k] = rot[k] * T(inv);
}

struct GaugeCost {
  explicit GaugeCost(std::vector<Eigen::Vector3d> c0) : c0_(std::move(c0)) {}
  template <typename T>
  bool operator()(T const* const* params, T* residuals) const {
    const size_t n = c0_.size();
    std::vector<const T*> q(n), t(n);
    for (size_t i = 0; i < n; ++i) {
      q[i] = params[2 * i];
      t[i] = params[2 * i + 1];
    }
    GaugeResiduals(c0_, q.data(), t.data(), residuals);
    for (int k = 0; k < 7; ++k) residuals[k] *= T(kGaugeWeight);
    return true;
  }
  std::vector<Eigen::Vector3d> c0_;
};

// The prior on a camera's pose, centred at the job's pose (R0, C0): residual
// = sigma_px * [w / sd_rot; (C - C0) / sd_pos] with Exp(w) = R R0^T and C =
// -R^T t the centre (px, like the pixel residuals, so that it adds sigma^2
// times its negative log-likelihood). On the centre, not on t: a camera that
// turns about its centre moves t.
struct PosePrior {
  PosePrior(const Rigid3d& p0, double w_rot, double w_pos) : w_rot_(w_rot), w_pos_(w_pos) {
    const PoseBlock b(p0);
    for (int i = 0; i < 4; ++i) q0_[i] = b.q[i];
    q0_[1] = -q0_[1], q0_[2] = -q0_[2], q0_[3] = -q0_[3];  // the inverse
    const Eigen::Vector3d c = p0.Center();
    for (int i = 0; i < 3; ++i) c0_[i] = c[i];
  }
  template <typename T>
  bool operator()(const T* q, const T* t, T* r) const {
    const T q0inv[4] = {T(q0_[0]), T(q0_[1]), T(q0_[2]), T(q0_[3])};
    T dq[4];
    ceres::QuaternionProduct(q, q0inv, dq);
    if (dq[0] < T(0))
      for (T& x : dq) x = -x;
    ceres::QuaternionToAngleAxis(dq, r);
    const T qc[4] = {q[0], -q[1], -q[2], -q[3]};
    T c[3];
    ceres::UnitQuaternionRotatePoint(qc, t, c);
    for (int k = 0; k < 3; ++k) {
      r[k] *= T(w_rot_);
      r[3 + k] = T(w_pos_) * (-c[k] - T(c0_[k]));
    }
    return true;
  }
  double q0_[4], c0_[3], w_rot_, w_pos_;
};

// g (7) at the given poses.
Eigen::Matrix<double, 7, 1> Gauge(const std::vector<Eigen::Vector3d>& c0,
                                  const std::vector<Rigid3d>& poses) {
  const size_t n = c0.size();
  std::vector<std::array<double, 4>> qs(n);
  std::vector<std::array<double, 3>> ts(n);
  std::vector<const double*> q(n), t(n);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Quaterniond r = poses[i].rotation.normalized();
    qs[i] = {r.w(), r.x(), r.y(), r.z()};
    ts[i] = {poses[i].translation.x(), poses[i].translation.y(), poses[i].translation.z()};
    q[i] = qs[i].data();
    t[i] = ts[i].data();
  }
  Eigen::Matrix<double, 7, 1> g;
  GaugeResiduals(c0, q.data(), t.data(), g.data());
  return g;
}

Rigid3d Perturb(const Rigid3d& p, const Eigen::Matrix<double, 6, 1>& d) {
  const Eigen::Vector3d w = d.head<3>();
  const double a = w.norm();
  const Eigen::Quaterniond dq =
      a > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(a, w / a)) : Eigen::Quaterniond::Identity();
  return Rigid3d(dq * p.rotation, p.translation + d.tail<3>());
}

// The job as a bundle problem: no reference camera, every marker a point.
struct JobProblem {
  double sd_rot = 0, sd_pos = 0;  // the pose prior (rad, m)
  BundleState state;
  std::vector<int> gauge;  // cameras holding the gauge
  std::vector<Eigen::Vector3d> c0;
};

bool BuildJob(const RefineJob& job, const CalibRefineOptions& options, JobProblem* p,
              std::string* why) {
  const int min_camera_obs = options.min_camera_obs;
  p->sd_rot = options.prior_deg * M_PI / 180;
  p->sd_pos = options.prior_mm * 1e-3;
  const size_t M = job.cameras.size();
  BundleState& st = p->state;
  st.cameras = job.cameras;
  st.cam_from_ref = job.poses;
  st.reference = -1;  // every pose free: the gauge term holds the world frame
  st.offsets = {0.0};
  std::vector<int> count(M, 0);
  for (const RefineObservation& o : job.obs)
    if (o.camera >= 0 && o.camera < static_cast<int>(M) && job.active[o.camera]) count[o.camera]++;
  st.camera_active.assign(M, 0);
  for (size_t c = 0; c < M; ++c) st.camera_active[c] = job.active[c] && count[c] >= min_camera_obs;
  std::vector<int> per_point(job.points.size(), 0);
  for (const RefineObservation& o : job.obs)
    if (st.camera_active[o.camera]) per_point[o.point]++;
  std::vector<int> frame_of(job.points.size(), -1);
  for (size_t i = 0; i < job.points.size(); ++i) {
    if (per_point[i] < 2) continue;
    WandFrame f;
    f.frame = static_cast<int64_t>(i);
    f.point = job.points[i];
    f.is_point = true;
    frame_of[i] = static_cast<int>(st.frames.size());
    st.frames.push_back(f);
  }
  for (const RefineObservation& o : job.obs) {
    if (!st.camera_active[o.camera] || frame_of[o.point] < 0) continue;
    BundleObservation b;
    b.frame_index = frame_of[o.point];
    b.camera = o.camera;
    b.marker = 0;
    b.uv = o.uv;
    st.obs.push_back(b);
  }
  for (size_t c = 0; c < M; ++c) {
    if (!st.camera_active[c] || !job.in_gauge[c]) continue;
    p->gauge.push_back(static_cast<int>(c));
    p->c0.push_back(job.gauge_centres[c]);
  }
  if (p->gauge.size() < 3) {
    *why = "fewer than 3 cameras to hold the world frame";
    return false;
  }
  return true;
}

bool Covariance(const JobProblem& p, double sigma, std::vector<Eigen::Matrix<double, 6, 6>>* cov,
                std::string* error) {
  const BundleState& st = p.state;
  ReducedCameraSystem rcs;
  if (!ComputeReducedCameraSystem(st, 1, &rcs, error)) return false;
  const int dim = static_cast<int>(rcs.S.rows());
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(7, dim);
  std::vector<Rigid3d> poses;
  for (int c : p.gauge) poses.push_back(st.cam_from_ref[c]);
  constexpr double kEps = 1e-6;
  for (size_t i = 0; i < p.gauge.size(); ++i) {
    const int pi = rcs.pose_index[p.gauge[i]];
    if (pi < 0) continue;
    for (int j = 0; j < 6; ++j) {
      Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
      d[j] = kEps;
      std::vector<Rigid3d> a = poses, b = poses;
      a[i] = Perturb(poses[i], d);
      b[i] = Perturb(poses[i], -d);
      G.col(pi + j) = (Gauge(p.c0, a) - Gauge(p.c0, b)) / (2 * kEps);
    }
  }
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(dim + 7, dim + 7);
  K.topLeftCorner(dim, dim) = rcs.S;
  for (size_t c = 0; c < st.cameras.size(); ++c) {  // the priors' information
    const int pi = rcs.pose_index[c];
    if (pi < 0) continue;
    // Centre C = -R^T t: dC = -R^T [t]x w - R^T dt in the tangent [w, dt].
    const Rigid3d& pose = st.cam_from_ref[c];
    const Eigen::Matrix3d Rt = pose.R().transpose();
    const Eigen::Vector3d t = pose.translation;
    Eigen::Matrix3d tx;
    tx << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
    Eigen::Matrix<double, 3, 6> Jc;
    Jc << -Rt * tx, -Rt;
    Eigen::Matrix<double, 6, 6> info = Jc.transpose() * Jc / (p.sd_pos * p.sd_pos);
    info.topLeftCorner<3, 3>() += Eigen::Matrix3d::Identity() / (p.sd_rot * p.sd_rot);
    K.block<6, 6>(pi, pi) += sigma * sigma * info;
  }
  // The constraints' rows scaled to the information's size (the top-left
  // block of the inverse does not change; the LU's rank test needs it).
  const double scale = std::sqrt(std::max(K.diagonal().maxCoeff(), 1e-300)) /
                       std::max(G.cwiseAbs().maxCoeff(), 1e-300);
  K.topRightCorner(dim, 7) = scale * G.transpose();
  K.bottomLeftCorner(7, dim) = scale * G;
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(K);
  if (!lu.isInvertible()) {
    if (error) *error = "the window does not fix every camera";
    return false;
  }
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(dim + 7, dim);
  rhs.topRows(dim).setIdentity();
  const Eigen::MatrixXd X = lu.solve(rhs);
  cov->assign(st.cameras.size(), Eigen::Matrix<double, 6, 6>::Zero());
  for (size_t c = 0; c < st.cameras.size(); ++c) {
    const int pi = rcs.pose_index[c];
    if (pi < 0) continue;
    Eigen::Matrix<double, 6, 6> P = X.block<6, 6>(pi, pi);
    P = 0.5 * (P + P.transpose()).eval();
    if (!P.allFinite() || P.diagonal().minCoeff() <= 0) {
      if (error) *error = "the window does not fix every camera";
      return false;
    }
    (*cov)[c] = sigma * sigma * P;
  }
  return true;
}

}  // namespace

Eigen::Matrix<double, 6, 1> RefineTangent(const Rigid3d& a, const Rigid3d& b) {
  const Eigen::AngleAxisd aa(b.rotation * a.rotation.conjugate());
  Eigen::Matrix<double, 6, 1> d;
  d.head<3>() = aa.angle() * aa.axis();
  d.tail<3>() = b.translation - a.translation;
  return d;
}

bool RefineJobCovariance(const RefineJob& job, const CalibRefineOptions& options,
                         std::vector<char>* active, std::vector<Eigen::Matrix<double, 6, 6>>* cov,
                         std::string* error) {
  JobProblem p;
  std::string why;
  if (!BuildJob(job, options, &p, &why)) {
    if (error) *error = why;
    return false;
  }
  *active = p.state.camera_active;
  return Covariance(p, job.sigma_px > 0 ? job.sigma_px : 0.2, cov, error);
}

bool SolveRefineJob(const RefineJob& job, const CalibRefineOptions& options, RefineResult* out) {
  const auto start = std::chrono::steady_clock::now();
  *out = RefineResult();
  out->trigger = job.trigger;
  out->t_us = job.t_us;
  out->versions = job.versions;
  out->poses = job.poses;
  JobProblem p;
  if (!BuildJob(job, options, &p, &out->why)) return false;
  BundleState& st = p.state;
  out->active = st.camera_active;
  out->points = static_cast<int>(st.frames.size());
  out->observations = static_cast<int>(st.obs.size());
  const double sigma = job.sigma_px > 0 ? job.sigma_px : 0.2;
  BundleOptions bo;
  bo.loss = LossKind::kHuber;
  bo.loss_scale_px = std::max(0.5, 5 * sigma);
  BundleBlocks blocks;
  ceres::Problem problem;
  BuildBundleProblem(st, bo, &blocks, &problem);
  {
    auto* gauge = new ceres::DynamicAutoDiffCostFunction<GaugeCost, 4>(new GaugeCost(p.c0));
    std::vector<double*> params;
    for (int c : p.gauge) {
      gauge->AddParameterBlock(4);
      gauge->AddParameterBlock(3);
      params.push_back(blocks.q[c].data());
      params.push_back(blocks.t[c].data());
    }
    gauge->SetNumResiduals(7);
    problem.AddResidualBlock(gauge, nullptr, params);
  }
  for (size_t c = 0; c < st.cameras.size(); ++c) {
    if (!st.camera_active[c] || !problem.HasParameterBlock(blocks.q[c].data())) continue;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PosePrior, 6, 4, 3>(
                                 new PosePrior(job.poses[c], sigma / p.sd_rot, sigma / p.sd_pos)),
                             nullptr, blocks.q[c].data(), blocks.t[c].data());
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.num_threads = 1;
  so.max_num_iterations = options.max_iterations;
  so.function_tolerance = 1e-12;
  so.gradient_tolerance = 1e-12;
  so.parameter_tolerance = 1e-12;
  so.logging_type = ceres::SILENT;
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (size_t f = 0; f < st.frames.size(); ++f)
    if (problem.HasParameterBlock(blocks.wand[f].data()))
      ordering->AddElementToGroup(blocks.wand[f].data(), 0);
  for (size_t c = 0; c < st.cameras.size(); ++c)
    for (double* b : {blocks.q[c].data(), blocks.t[c].data()})
      if (problem.HasParameterBlock(b)) ordering->AddElementToGroup(b, 1);
  so.linear_solver_ordering = ordering;
  ceres::Solver::Summary s;
  ceres::Solve(so, &problem, &s);
  out->iterations = static_cast<int>(s.iterations.size());
  if (!s.IsSolutionUsable()) {
    out->why = "bundle adjustment failed: " + s.message;
    return false;
  }
  blocks.To(&st);
  out->rms_px = s.num_residuals_reduced > 7
                    ? std::sqrt(2 * s.final_cost / static_cast<double>(s.num_residuals_reduced - 7))
                    : 0;
  if (!Covariance(p, sigma, &out->cov, &out->why)) return false;
  out->mean_trigger.assign(st.cameras.size(), 0);
  std::vector<int> n(st.cameras.size(), 0);
  for (const RefineObservation& o : job.obs) {
    if (!st.camera_active[o.camera]) continue;
    out->mean_trigger[o.camera] += static_cast<double>(o.trigger);
    n[o.camera]++;
  }
  for (size_t c = 0; c < st.cameras.size(); ++c) {
    if (n[c]) out->mean_trigger[c] /= n[c];
    if (st.camera_active[c]) out->poses[c] = st.cam_from_ref[c];
  }
  out->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  out->ok = true;
  return true;
}

CalibRefiner::CalibRefiner(const std::vector<Camera>& cameras,
                           const std::vector<Eigen::Vector3d>& centres,
                           const std::vector<char>& in_gauge, const CalibRefineOptions& options)
    : cameras_(cameras), centres_(centres), in_gauge_(in_gauge), opt_(options) {}

CalibRefiner::~CalibRefiner() {
  Join();
}

void CalibRefiner::Join() {
  if (worker_.joinable()) worker_.join();
}

void CalibRefiner::Add(const TrackFrame& frame, const std::vector<char>& camera_ok, int64_t t_us) {
  const double step_us = 1e6 / std::max(opt_.decimate_hz, 1e-3);
  if (static_cast<double>(t_us - last_kept_us_) < 0.999 * step_us) return;
  Frame f;
  f.trigger = frame.trigger;
  f.t_us = t_us;
  const size_t nm = frame.markers.size();
  const size_t first = nm ? static_cast<size_t>(frame.trigger) % nm : 0;
  for (size_t i = 0; i < nm && static_cast<int>(f.points.size()) < opt_.max_points_per_frame; ++i) {
    const TrackedMarker& m = frame.markers[(first + i) % nm];
    Point p;
    p.X = m.position;
    for (size_t k = 0; k < m.cameras.size(); ++k) {
      const int c = m.cameras[k];
      if (c < 0 || c >= static_cast<int>(camera_ok.size()) || !camera_ok[c]) continue;
      p.cameras.push_back(c);
      p.uv.push_back(m.uv[k]);
    }
    if (p.cameras.size() >= 2) f.points.push_back(std::move(p));
  }
  last_kept_us_ = t_us;
  if (!f.points.empty()) window_.push_back(std::move(f));
  const int64_t keep_from = t_us - static_cast<int64_t>(opt_.window_s * 1e6);
  while (!window_.empty() && window_.front().t_us < keep_from) window_.pop_front();
}

bool CalibRefiner::Step(int64_t trigger, int64_t t_us, const std::vector<Rigid3d>& poses,
                        const std::vector<int>& versions, double sigma_px, RefineResult* out) {
  const int64_t period_us = std::max<int64_t>(1, static_cast<int64_t>(opt_.period_s * 1e6));
  if (t_us - last_start_us_ < period_us) return false;
  if (in_flight_) {  // the job started period_s ago: its result now
    Join();
    in_flight_ = false;
    *out = *result_;
    return true;
  }
  size_t n = 0;
  for (const Frame& f : window_) n += f.points.size();
  if (static_cast<int>(n) < opt_.min_points) return false;
  auto job = std::make_shared<RefineJob>();
  job->cameras = cameras_;
  job->poses = poses;
  job->active.assign(cameras_.size(), 1);
  job->gauge_centres = centres_;
  job->in_gauge = in_gauge_;
  job->versions = versions;
  job->trigger = trigger;
  job->t_us = t_us;
  job->sigma_px = sigma_px;
  for (const Frame& f : window_) {
    for (const Point& p : f.points) {
      const int id = static_cast<int>(job->points.size());
      job->points.push_back(p.X);
      for (size_t k = 0; k < p.cameras.size(); ++k)
        job->obs.push_back({id, p.cameras[k], p.uv[k], f.trigger});
    }
  }
  last_start_us_ = t_us;
  jobs_++;
  job_ = std::move(job);
  result_ = std::make_unique<RefineResult>();
  if (!opt_.threaded) {
    SolveRefineJob(*job_, opt_, result_.get());
    result_->job = job_;
    *out = *result_;
    return true;
  }
  in_flight_ = true;
  worker_ = std::thread([this]() {
    SolveRefineJob(*job_, opt_, result_.get());
    result_->job = job_;
  });
  return false;
}

}  // namespace vsn
