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
#include <Eigen/Cholesky>
#include <Eigen/SVD>

#include "host/lib/optim/bundle.h"
#include "host/lib/optim/bundle_lm.h"
#include "host/lib/estimators/cost_functions.h"

namespace vsn {

namespace {

constexpr double kGateChi2 = 30.66;   // chi^2(3) upper 1e-6 point
constexpr double kGaugeWeight = 1e6;  // px per metre of constraint: 1 um costs 1 px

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

// The prior on the solved cameras' poses, centred at the job's poses p0:
// residual = sigma_px * U^T d with d the stacked tangents (drift_filter.h:
// Exp(w) = R R0^T, dt = t - t0) and U U^T the prior's information (px, like
// the pixel residuals, so that it adds sigma^2 times its negative
// log-likelihood).
struct JointPrior {
  JointPrior(const std::vector<Rigid3d>& p0, Eigen::MatrixXd UT) : UT_(std::move(UT)) {
    for (const Rigid3d& p : p0) {
      const PoseBlock b(p);
      q0inv_.push_back({b.q[0], -b.q[1], -b.q[2], -b.q[3]});
      t0_.push_back(p.translation);
    }
  }
  template <typename T>
  bool operator()(T const* const* params, T* residuals) const {
    const size_t n = t0_.size();
    std::vector<T> d(6 * n);
    for (size_t i = 0; i < n; ++i) {
      const T* q = params[2 * i];
      const T* t = params[2 * i + 1];
      const T q0inv[4] = {T(q0inv_[i][0]), T(q0inv_[i][1]), T(q0inv_[i][2]), T(q0inv_[i][3])};
      T dq[4];
      ceres::QuaternionProduct(q, q0inv, dq);
      if (dq[0] < T(0))
        for (T& x : dq) x = -x;
      ceres::QuaternionToAngleAxis(dq, &d[6 * i]);
      for (int k = 0; k < 3; ++k) d[6 * i + 3 + k] = t[k] - T(t0_[i][k]);
    }
    for (int r = 0; r < UT_.rows(); ++r) {
      T sum = T(0);
      for (int k = 0; k < UT_.cols(); ++k) sum += T(UT_(r, k)) * d[k];
      residuals[r] = sum;
    }
    return true;
  }
  Eigen::MatrixXd UT_;
  std::vector<std::array<double, 4>> q0inv_;
  std::vector<Eigen::Vector3d> t0_;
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

// The job as a bundle problem: no reference camera, every marker a point.
struct JobProblem {
  BundleState state;
  std::vector<int> solved;     // the cameras solved (the job's active ones), in order
  Eigen::MatrixXd prior_info;  // their prior's information (6 per camera, rad and m)
  std::vector<int> gauge;      // cameras holding the gauge
  std::vector<Eigen::Vector3d> c0;
};

bool BuildJob(const RefineJob& job, const CalibRefineOptions& options, JobProblem* p,
              std::string* why) {
  const size_t M = job.cameras.size();
  BundleState& st = p->state;
  st.cameras = job.cameras;
  st.cam_from_ref = job.poses;
  st.reference = -1;  // every pose free: the gauge term holds the world frame
  st.offsets = {0.0};
  st.camera_active.assign(M, 0);
  for (size_t c = 0; c < M; ++c) st.camera_active[c] = job.active[c];
  // A camera takes part with min_camera_obs observations of points that >= 2
  // taking part see (until that is stable).
  std::vector<int> per_point(job.points.size());
  for (bool changed = true; changed;) {
    changed = false;
    std::fill(per_point.begin(), per_point.end(), 0);
    for (const RefineObservation& o : job.obs)
      if (o.camera >= 0 && o.camera < static_cast<int>(M) && st.camera_active[o.camera])
        per_point[o.point]++;
    std::vector<int> count(M, 0);
    for (const RefineObservation& o : job.obs)
      if (o.camera >= 0 && o.camera < static_cast<int>(M) && st.camera_active[o.camera] &&
          per_point[o.point] >= 2)
        count[o.camera]++;
    for (size_t c = 0; c < M; ++c)
      if (st.camera_active[c] && count[c] < options.min_camera_obs) {
        st.camera_active[c] = 0;
        changed = true;
      }
  }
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
    if (o.camera < 0 || o.camera >= static_cast<int>(M) || !st.camera_active[o.camera] ||
        frame_of[o.point] < 0)
      continue;
    BundleObservation b;
    b.frame_index = frame_of[o.point];
    b.camera = o.camera;
    b.marker = 0;
    b.uv = o.uv;
    st.obs.push_back(b);
  }
  // Every camera the job lets take part is solved, those without enough
  // observations on the prior alone: the cameras holding the gauge stay the
  // same from window to window.
  for (size_t c = 0; c < M; ++c) {
    if (!job.active[c]) continue;
    p->solved.push_back(static_cast<int>(c));
    if (!job.in_gauge[c]) continue;
    p->gauge.push_back(static_cast<int>(c));
    p->c0.push_back(job.gauge_centres[c]);
  }
  if (p->gauge.size() < 3) {
    *why = "fewer than 3 cameras to hold the world frame";
    return false;
  }
  // The prior's marginal on the solved cameras, inverted.
  const int n = static_cast<int>(p->solved.size());
  std::vector<int> idx;
  for (int c : p->solved)
    for (int k = 0; k < 6; ++k) idx.push_back(6 * c + k);
  Eigen::MatrixXd prior(6 * n, 6 * n);
  if (job.prior_cov.rows() == static_cast<int>(6 * M) &&
      job.prior_cov.cols() == static_cast<int>(6 * M)) {
    prior = job.prior_cov(idx, idx);
  } else {
    prior.setZero();
    for (int i = 0; i < n; ++i)
      prior.block<6, 6>(6 * i, 6 * i) = DriftFilter::TangentCovariance(
          job.poses[p->solved[i]], options.prior_deg * M_PI / 180, options.prior_mm * 1e-3);
  }
  const Eigen::LLT<Eigen::MatrixXd> llt(0.5 * (prior + prior.transpose()));
  if (llt.info() != Eigen::Success) {
    *why = "the prior's covariance is not positive definite";
    return false;
  }
  p->prior_info = llt.solve(Eigen::MatrixXd::Identity(6 * n, 6 * n));
  p->prior_info = 0.5 * (p->prior_info + p->prior_info.transpose()).eval();
  return true;
}

bool Covariance(const JobProblem& p, double sigma, std::vector<Eigen::Matrix<double, 6, 6>>* cov,
                Eigen::MatrixXd* joint, std::string* error) {
  const BundleState& st = p.state;
  ReducedCameraSystem rcs;
  if (!ComputeReducedCameraSystem(st, 1, &rcs, error)) return false;
  // The information of the solved cameras' poses (per px^2): the data's
  // (the points eliminated) and the prior's.
  const int n = static_cast<int>(p.solved.size());
  const int dim = 6 * n;
  Eigen::MatrixXd H = sigma * sigma * p.prior_info;
  for (int i = 0; i < n; ++i) {
    const int pi = rcs.pose_index[p.solved[i]];
    if (pi < 0) continue;
    for (int j = 0; j < n; ++j) {
      const int pj = rcs.pose_index[p.solved[j]];
      if (pj >= 0) H.block<6, 6>(6 * i, 6 * j) += rcs.S.block<6, 6>(pi, pj);
    }
  }
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(7, dim);
  std::vector<Rigid3d> poses;
  for (int c : p.gauge) poses.push_back(st.cam_from_ref[c]);
  constexpr double kEps = 1e-6;
  for (size_t i = 0; i < p.gauge.size(); ++i) {
    const int col = 6 * static_cast<int>(std::find(p.solved.begin(), p.solved.end(), p.gauge[i]) -
                                         p.solved.begin());
    for (int j = 0; j < 6; ++j) {
      Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
      d[j] = kEps;
      std::vector<Rigid3d> a = poses, b = poses;
      a[i] = PoseStep(poses[i], d);
      b[i] = PoseStep(poses[i], -d);
      G.col(col + j) = (Gauge(p.c0, a) - Gauge(p.c0, b)) / (2 * kEps);
    }
  }
  // The constrained covariance N (N^T H N)^-1 N^T, N a basis of G's null
  // space: robust when the prior already holds the gauge's directions (a
  // KKT system's pivots would then span too many orders of magnitude).
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(G, Eigen::ComputeFullV);
  const int rank = static_cast<int>(
      (svd.singularValues().array() > 1e-12 * std::max(svd.singularValues()(0), 1e-300)).count());
  const Eigen::MatrixXd N = svd.matrixV().rightCols(dim - rank);
  const Eigen::MatrixXd A = N.transpose() * H * N;
  const Eigen::LLT<Eigen::MatrixXd> llt(0.5 * (A + A.transpose()));
  if (rank != 7 || llt.info() != Eigen::Success) {
    if (error) *error = "the window does not fix every camera";
    return false;
  }
  const Eigen::MatrixXd X = N * llt.solve(N.transpose());
  const int M = static_cast<int>(st.cameras.size());
  cov->assign(M, Eigen::Matrix<double, 6, 6>::Zero());
  joint->setZero(6 * M, 6 * M);
  for (int i = 0; i < n; ++i) {
    const int c = p.solved[i];
    Eigen::Matrix<double, 6, 6> P = X.block<6, 6>(6 * i, 6 * i);
    P = 0.5 * (P + P.transpose()).eval();
    if (!P.allFinite() || P.diagonal().minCoeff() <= 0) {
      if (error) *error = "the window does not fix every camera";
      return false;
    }
    (*cov)[c] = sigma * sigma * P;
    for (int j = 0; j < n; ++j)
      joint->block<6, 6>(6 * c, 6 * p.solved[j]) = sigma * sigma * X.block<6, 6>(6 * i, 6 * j);
  }
  *joint = 0.5 * (*joint + joint->transpose()).eval();
  return true;
}

}  // namespace

bool RefineJobCovariance(const RefineJob& job, const CalibRefineOptions& options,
                         std::vector<char>* active, std::vector<Eigen::Matrix<double, 6, 6>>* cov,
                         std::string* error, Eigen::MatrixXd* joint) {
  JobProblem p;
  std::string why;
  if (!BuildJob(job, options, &p, &why)) {
    if (error) *error = why;
    return false;
  }
  active->assign(job.cameras.size(), 0);
  for (int c : p.solved) (*active)[c] = 1;
  Eigen::MatrixXd j;
  return Covariance(p, job.sigma_px > 0 ? job.sigma_px : 0.2, cov, joint ? joint : &j, error);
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
  out->active.assign(st.cameras.size(), 0);
  for (int c : p.solved) out->active[c] = 1;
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
  {
    // The prior on the solved cameras (U^T with U U^T its information).
    const Eigen::LLT<Eigen::MatrixXd> llt(p.prior_info);
    if (llt.info() != Eigen::Success) {
      out->why = "the prior's information is not positive definite";
      return false;
    }
    std::vector<Rigid3d> p0;
    for (int c : p.solved) {
      if (!problem.HasParameterBlock(blocks.q[c].data())) {  // on the prior alone
        problem.AddParameterBlock(blocks.q[c].data(), 4, new ceres::QuaternionManifold());
        problem.AddParameterBlock(blocks.t[c].data(), 3);
      }
      p0.push_back(job.poses[c]);
    }
    const Eigen::MatrixXd UT = sigma * Eigen::MatrixXd(llt.matrixU());
    auto* prior = new ceres::DynamicAutoDiffCostFunction<JointPrior, 6>(new JointPrior(p0, UT));
    std::vector<double*> params;
    for (int c : p.solved) {
      prior->AddParameterBlock(4);
      prior->AddParameterBlock(3);
      params.push_back(blocks.q[c].data());
      params.push_back(blocks.t[c].data());
    }
    prior->SetNumResiduals(static_cast<int>(UT.rows()));
    problem.AddResidualBlock(prior, nullptr, params);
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
  if (!Covariance(p, sigma, &out->cov, &out->joint_cov, &out->why)) return false;
  out->mean_trigger.assign(st.cameras.size(), 0);
  std::vector<int> n(st.cameras.size(), 0);
  for (const RefineObservation& o : job.obs) {
    if (!st.camera_active[o.camera]) continue;
    out->mean_trigger[o.camera] += static_cast<double>(o.trigger);
    n[o.camera]++;
  }
  for (size_t c = 0; c < st.cameras.size(); ++c) {
    if (n[c]) out->mean_trigger[c] /= n[c];
  }
  for (int c : p.solved) {
    PoseBlock b;
    for (int i = 0; i < 4; ++i) b.q[i] = blocks.q[c][i];
    for (int i = 0; i < 3; ++i) b.t[i] = blocks.t[c][i];
    out->poses[c] = b.ToRigid();
  }
  out->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  out->ok = true;
  return true;
}

bool RefineSignificant(const Rigid3d& in_use, const Rigid3d& estimate,
                       const Eigen::Matrix<double, 6, 6>& cov, double chi2, double* m2_out) {
  const Eigen::Vector3d w = PoseTangent(in_use, estimate).head<3>();
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(cov.topLeftCorner<3, 3>());
  const double m2 = ldlt.info() == Eigen::Success ? w.dot(ldlt.solve(w)) : 0;
  if (m2_out) *m2_out = m2;
  return m2 > chi2;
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
  // The frames since the last job (bounded while jobs cannot be taken).
  const int64_t keep_from = t_us - static_cast<int64_t>(2 * opt_.period_s * 1e6);
  while (!window_.empty() && window_.front().t_us < keep_from) window_.pop_front();
}

void CalibRefiner::ResetCamera(int c, const Rigid3d& pose, const Eigen::Matrix<double, 6, 6>& cov) {
  if (filter_.initialized()) filter_.Reset(c, pose, cov);
  if (in_flight_) resets_.push_back({c, pose, cov});
}

void CalibRefiner::Finish(int64_t t_us, const std::vector<Rigid3d>& in_use,
                          const std::vector<int>& versions, RefineResult* r) {
  // The innovation gate: a window that turns a camera beyond its prior
  // (chi^2(3) at p = 1e-6; the innovation's covariance is below the prior's)
  // is rejected, not taken into the filter (outlier blobs, a monitor's
  // re-estimate that conflicts with the gauge).
  if (r->ok && r->job) {
    const RefineJob& job = *r->job;
    for (size_t c = 0; c < r->active.size(); ++c) {
      if (!r->active[c] || job.prior_cov.rows() < static_cast<int>(6 * c + 6)) continue;
      const Eigen::Vector3d w = PoseTangent(job.poses[c], r->poses[c]).head<3>();
      const Eigen::Matrix3d Pw = job.prior_cov.block<3, 3>(6 * c, 6 * c);
      const Eigen::LDLT<Eigen::Matrix3d> l(Pw);
      if (l.info() == Eigen::Success && w.dot(l.solve(w)) > kGateChi2) {
        r->ok = false;
        r->why = "cam" + std::to_string(c) + " turned beyond its prior: window rejected";
        break;
      }
    }
  }
  if (r->ok) {
    if (!filter_.Update(r->active, r->poses, r->joint_cov)) {
      r->ok = false;
      r->why = "the filter's prior is singular";
    }
  }
  for (const Reset& x : resets_) filter_.Reset(x.camera, x.pose, x.cov);
  resets_.clear();
  // Each camera's estimate now given the others at their poses in use (what
  // the monitor's residuals see): from the information Lambda = P^-1,
  // d_c = -Lambda_cc^-1 Lambda_co (x_o in use - x_o), cov Lambda_cc^-1.
  const DriftFilter now = filter_.PredictedAt(static_cast<double>(t_us) * 1e-6);
  const int M = now.num_cameras();
  r->filtered_poses = now.poses();
  r->filtered_cov.assign(M, Eigen::Matrix<double, 6, 6>::Zero());
  r->filtered_t_us = t_us;
  // Conditioned only on the cameras the window solved whose pose the
  // monitor has not replaced since (the others' poses in use are not the
  // filter's business: a camera being recovered).
  const Eigen::MatrixXd P = now.PoseCovariance();
  std::vector<char> given(M, 0);
  for (int c = 0; c < M; ++c)
    given[c] = c < static_cast<int>(r->active.size()) && r->active[c] &&
               c < static_cast<int>(in_use.size()) && c < static_cast<int>(versions.size()) &&
               c < static_cast<int>(r->versions.size()) && versions[c] == r->versions[c];
  for (int c = 0; c < M; ++c) {
    std::vector<int> idx;  // c first, then the others given
    for (int k = 0; k < 6; ++k) idx.push_back(6 * c + k);
    for (int o = 0; o < M; ++o)
      if (o != c && given[o])
        for (int k = 0; k < 6; ++k) idx.push_back(6 * o + k);
    const int n = static_cast<int>(idx.size());
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(P(idx, idx));
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0)) {
      r->ok = false;
      r->why = "the filter's covariance is singular";
      return;
    }
    const Eigen::MatrixXd L = ldlt.solve(Eigen::MatrixXd::Identity(n, n));
    Eigen::VectorXd d = Eigen::VectorXd::Zero(n);
    for (int i = 6; i < n; i += 6) {
      const int o = idx[i] / 6;
      d.segment<6>(i) = PoseTangent(now.poses()[o], in_use[o]);
    }
    const Eigen::Matrix<double, 6, 6> Lcc =
        0.5 * (L.topLeftCorner<6, 6>() + L.topLeftCorner<6, 6>().transpose());
    const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> lc(Lcc);
    const Eigen::Matrix<double, 6, 1> rhs = L.topRows<6>() * d;
    r->filtered_poses[c] = PoseStep(now.poses()[c], -lc.solve(rhs));
    r->filtered_cov[c] = lc.solve(Eigen::Matrix<double, 6, 6>::Identity());
  }
}

bool CalibRefiner::Step(int64_t trigger, int64_t t_us, const std::vector<Rigid3d>& poses,
                        const std::vector<int>& versions, double sigma_px, RefineResult* out) {
  const int64_t period_us = std::max<int64_t>(1, static_cast<int64_t>(opt_.period_s * 1e6));
  if (t_us - last_start_us_ < period_us) return false;
  if (in_flight_) {  // the job started period_s ago: its result now
    Join();
    in_flight_ = false;
    Finish(t_us, poses, versions, result_.get());
    *out = *result_;
    return true;
  }
  size_t n = 0;
  for (const Frame& f : window_) n += f.points.size();
  if (static_cast<int>(n) < opt_.min_points) return false;
  auto job = std::make_shared<RefineJob>();
  job->cameras = cameras_;
  job->active.assign(cameras_.size(), 1);
  job->gauge_centres = centres_;
  job->in_gauge = in_gauge_;
  job->versions = versions;
  job->trigger = trigger;
  job->t_us = t_us;
  job->sigma_px = sigma_px;
  double sum_t = 0;
  for (const Frame& f : window_) {
    for (const Point& p : f.points) {
      const int id = static_cast<int>(job->points.size());
      job->points.push_back(p.X);
      for (size_t k = 0; k < p.cameras.size(); ++k) {
        job->obs.push_back({id, p.cameras[k], p.uv[k], f.trigger});
        sum_t += static_cast<double>(f.t_us) * 1e-6;
      }
    }
  }
  window_.clear();  // each frame informs the filter once
  job->t_s = job->obs.empty() ? static_cast<double>(t_us) * 1e-6
                              : sum_t / static_cast<double>(job->obs.size());
  // The prior: the filter's prediction at the window's time (started at
  // the poses in use and the calibration's uncertainty).
  if (!filter_.initialized()) {
    const int M = static_cast<int>(cameras_.size());
    Eigen::MatrixXd P0 = Eigen::MatrixXd::Zero(6 * M, 6 * M);
    for (int c = 0; c < M; ++c)
      P0.block<6, 6>(6 * c, 6 * c) = DriftFilter::TangentCovariance(
          poses[c], opt_.prior_deg * M_PI / 180, opt_.prior_mm * 1e-3);
    filter_.Init(poses, P0, job->t_s, opt_.drift);
  }
  filter_.Predict(job->t_s);
  job->poses = filter_.poses();
  job->prior_cov = filter_.PoseCovariance();
  last_start_us_ = t_us;
  jobs_++;
  job_ = std::move(job);
  result_ = std::make_unique<RefineResult>();
  if (!opt_.threaded) {
    SolveRefineJob(*job_, opt_, result_.get());
    result_->job = job_;
    Finish(t_us, poses, versions, result_.get());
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
