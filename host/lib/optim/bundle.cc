#include "host/lib/optim/bundle.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <ceres/product_manifold.h>
#include <ceres/sphere_manifold.h>

#include <Eigen/Cholesky>
#include <Eigen/Dense>

#include "host/lib/optim/bundle_lm.h"
#include "host/lib/estimators/cost_functions.h"

namespace vsn {

namespace {

// The wand-marker residual with the intrinsics held as constants (the usual
// case: they come from the intrinsic calibration). Same residual as
// WandMarkerReprojection, but Ceres's jets carry 13 derivatives instead of
// 13 + kNumParams, which roughly halves the Jacobian cost of the global BA.
template <typename Model>
struct WandMarkerFixedIntrinsics {
  WandMarkerFixedIntrinsics(const std::vector<double>& intrinsics, const Eigen::Vector2d& uv,
                            double offset)
      : uv_(uv), offset_(offset) {
    for (int i = 0; i < Model::kNumParams; ++i) intrinsics_[i] = intrinsics[i];
  }

  template <typename T>
  bool operator()(const T* q, const T* t, const T* wand, T* residuals) const {
    T marker[3], p_cam[3], intr[Model::kNumParams], uv[2];
    for (int i = 0; i < 3; ++i) marker[i] = wand[i] + T(offset_) * wand[3 + i];
    ceres::UnitQuaternionRotatePoint(q, marker, p_cam);
    for (int i = 0; i < 3; ++i) p_cam[i] += t[i];
    for (int i = 0; i < Model::kNumParams; ++i) intr[i] = T(intrinsics_[i]);
    if (!Model::ImgFromCam(intr, p_cam, uv)) return false;
    residuals[0] = uv[0] - T(uv_.x());
    residuals[1] = uv[1] - T(uv_.y());
    return true;
  }

  static ceres::CostFunction* Create(const std::vector<double>& intrinsics,
                                     const Eigen::Vector2d& uv, double offset) {
    return new ceres::AutoDiffCostFunction<WandMarkerFixedIntrinsics, 2, 4, 3, 6>(
        new WandMarkerFixedIntrinsics(intrinsics, uv, offset));
  }

 private:
  double intrinsics_[Model::kNumParams];
  Eigen::Vector2d uv_;
  double offset_;
};

// The reference camera (identity pose, fixed intrinsics): only the wand
// frame's 6 numbers are differentiated.
template <typename Model>
struct WandMarkerInReference {
  WandMarkerInReference(const std::vector<double>& intrinsics, const Eigen::Vector2d& uv,
                        double offset)
      : uv_(uv), offset_(offset) {
    for (int i = 0; i < Model::kNumParams; ++i) intrinsics_[i] = intrinsics[i];
  }

  template <typename T>
  bool operator()(const T* wand, T* residuals) const {
    T p_cam[3], intr[Model::kNumParams], uv[2];
    for (int i = 0; i < 3; ++i) p_cam[i] = wand[i] + T(offset_) * wand[3 + i];
    for (int i = 0; i < Model::kNumParams; ++i) intr[i] = T(intrinsics_[i]);
    if (!Model::ImgFromCam(intr, p_cam, uv)) return false;
    residuals[0] = uv[0] - T(uv_.x());
    residuals[1] = uv[1] - T(uv_.y());
    return true;
  }

  static ceres::CostFunction* Create(const std::vector<double>& intrinsics,
                                     const Eigen::Vector2d& uv, double offset) {
    return new ceres::AutoDiffCostFunction<WandMarkerInReference, 2, 6>(
        new WandMarkerInReference(intrinsics, uv, offset));
  }

 private:
  double intrinsics_[Model::kNumParams];
  Eigen::Vector2d uv_;
  double offset_;
};

// Intrinsics free (refine_intrinsics): WandMarkerReprojection's residual on
// the single wand block.
template <typename Model>
struct WandMarkerFree {
  WandMarkerFree(const Eigen::Vector2d& uv, double offset) : uv_(uv), offset_(offset) {}

  template <typename T>
  bool operator()(const T* intr, const T* q, const T* t, const T* wand, T* residuals) const {
    T marker[3], p_cam[3], uv[2];
    for (int i = 0; i < 3; ++i) marker[i] = wand[i] + T(offset_) * wand[3 + i];
    ceres::UnitQuaternionRotatePoint(q, marker, p_cam);
    for (int i = 0; i < 3; ++i) p_cam[i] += t[i];
    if (!Model::ImgFromCam(intr, p_cam, uv)) return false;
    residuals[0] = uv[0] - T(uv_.x());
    residuals[1] = uv[1] - T(uv_.y());
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector2d& uv, double offset) {
    return new ceres::AutoDiffCostFunction<WandMarkerFree, 2, Model::kNumParams, 4, 3, 6>(
        new WandMarkerFree(uv, offset));
  }

 private:
  Eigen::Vector2d uv_;
  double offset_;
};

// The prior of refine_intrinsics: residual_i = w_i (theta_i - theta0_i) with
// w_i = prior_sigma_px / std_i, so that it adds to the pixel residuals as
// sigma^2 times the prior's negative log-likelihood.
template <int N>
struct IntrinsicsPrior {
  IntrinsicsPrior(const std::vector<double>& theta0, const std::vector<double>& weight)
      : theta0_(theta0), weight_(weight) {}
  template <typename T>
  bool operator()(const T* theta, T* residuals) const {
    for (size_t i = 0; i < theta0_.size(); ++i)
      residuals[i] = T(weight_[i]) * (theta[i] - T(theta0_[i]));
    return true;
  }
  static ceres::CostFunction* Create(const std::vector<double>& theta0,
                                     const std::vector<double>& weight) {
    return new ceres::AutoDiffCostFunction<IntrinsicsPrior, N, N>(
        new IntrinsicsPrior(theta0, weight));
  }

 private:
  std::vector<double> theta0_, weight_;  // N each
};

using WandManifold = ceres::ProductManifold<ceres::EuclideanManifold<3>, ceres::SphereManifold<3>>;

ceres::LossFunction* MakeLoss(const BundleOptions& options) {
  switch (options.loss) {
    case LossKind::kHuber:
      return new ceres::HuberLoss(options.loss_scale_px);
    case LossKind::kCauchy:
      return new ceres::CauchyLoss(options.loss_scale_px);
    case LossKind::kSquared:
    default:
      return nullptr;
  }
}

}  // namespace

bool ParseIntrinsicsMask(const std::string& text, unsigned* mask) {
  unsigned m = 0;
  size_t i = 0;
  while (i <= text.size()) {
    const size_t j = std::min(text.find(',', i), text.size());
    const std::string w = text.substr(i, j - i);
    if (w == "focal")
      m |= kIntrinsicsFocal;
    else if (w == "center" || w == "centre")
      m |= kIntrinsicsCenter;
    else if (w == "distortion")
      m |= kIntrinsicsDistortion;
    else if (w == "all")
      m |= kIntrinsicsAll;
    else
      return false;
    i = j + 1;
  }
  if (mask) *mask = m;
  return m != 0;
}

int BundleState::NumActiveCameras() const {
  int n = 0;
  for (char a : camera_active) n += a ? 1 : 0;
  return n;
}

int BundleState::NumActiveFrames() const {
  int n = 0;
  for (const auto& f : frames) n += f.active && !f.is_point ? 1 : 0;
  return n;
}

int BundleState::NumActivePoints() const {
  int n = 0;
  for (const auto& f : frames) n += f.active && f.is_point ? 1 : 0;
  return n;
}

void BundleBlocks::From(const BundleState& state) {
  const size_t m = state.cameras.size();
  q.resize(m);
  t.resize(m);
  intrinsics.resize(m);
  for (size_t c = 0; c < m; ++c) {
    const PoseBlock p(state.cam_from_ref[c]);
    for (int i = 0; i < 4; ++i) q[c][i] = p.q[i];
    for (int i = 0; i < 3; ++i) t[c][i] = p.t[i];
    intrinsics[c] = state.cameras[c].params;
  }
  wand.resize(state.frames.size());
  for (size_t f = 0; f < state.frames.size(); ++f) {
    const Eigen::Vector3d d = state.frames[f].dir.normalized();
    for (int i = 0; i < 3; ++i) {
      wand[f][i] = state.frames[f].point[i];
      wand[f][3 + i] = d[i];
    }
  }
}

void BundleBlocks::To(BundleState* state) const {
  for (size_t c = 0; c < state->cameras.size(); ++c) {
    if (!state->camera_active[c]) continue;
    PoseBlock p;
    for (int i = 0; i < 4; ++i) p.q[i] = q[c][i];
    for (int i = 0; i < 3; ++i) p.t[i] = t[c][i];
    state->cam_from_ref[c] = p.ToRigid();
    state->cameras[c].params = intrinsics[c];
  }
  for (size_t f = 0; f < state->frames.size(); ++f) {
    if (!state->frames[f].active) continue;
    state->frames[f].point = Eigen::Vector3d(wand[f][0], wand[f][1], wand[f][2]);
    state->frames[f].dir = Eigen::Vector3d(wand[f][3], wand[f][4], wand[f][5]).normalized();
  }
}

void BuildBundleProblem(const BundleState& state, const BundleOptions& options,
                        BundleBlocks* blocks, ceres::Problem* problem) {
  blocks->From(state);
  std::vector<char> frame_used(state.frames.size(), 0), camera_used(state.cameras.size(), 0);
  for (const BundleObservation& o : state.obs) {
    if (!state.Used(o)) continue;
    const int c = o.camera, f = o.frame_index;
    const double offset = state.frames[f].is_point ? 0.0 : state.offsets[o.marker];
    const Camera& cam = state.cameras[c];
    ceres::LossFunction* loss = MakeLoss(options);
    double* q = blocks->q[c].data();
    double* t = blocks->t[c].data();
    double* w = blocks->wand[f].data();
    if (options.refine_intrinsics) {
      ceres::CostFunction* cost = VisitCameraModel(cam.model, [&](auto model) {
        using Model = decltype(model);
        return WandMarkerFree<Model>::Create(o.uv, offset);
      });
      problem->AddResidualBlock(cost, loss, blocks->intrinsics[c].data(), q, t, w);
    } else if (c == state.reference) {
      ceres::CostFunction* cost = VisitCameraModel(cam.model, [&](auto model) {
        using Model = decltype(model);
        return WandMarkerInReference<Model>::Create(cam.params, o.uv, offset);
      });
      problem->AddResidualBlock(cost, loss, w);
    } else {
      ceres::CostFunction* cost = VisitCameraModel(cam.model, [&](auto model) {
        using Model = decltype(model);
        return WandMarkerFixedIntrinsics<Model>::Create(cam.params, o.uv, offset);
      });
      problem->AddResidualBlock(cost, loss, q, t, w);
    }
    frame_used[f] = 1;
    camera_used[c] = 1;
  }
  for (size_t f = 0; f < state.frames.size(); ++f) {
    if (!frame_used[f]) continue;
    // An unpaired point: its direction entries are held.
    if (state.frames[f].is_point)
      problem->SetManifold(blocks->wand[f].data(), new ceres::SubsetManifold(6, {3, 4, 5}));
    else
      problem->SetManifold(blocks->wand[f].data(), new WandManifold());
  }
  if (options.refine_intrinsics) {
    for (size_t c = 0; c < state.cameras.size(); ++c) {
      if (!camera_used[c]) continue;
      const Camera& cam = state.cameras[c];
      const int np = static_cast<int>(cam.params.size());
      std::vector<int> held;
      for (int i = 0; i < np; ++i)
        if (!IntrinsicFree(options.refine_intrinsics, i)) held.push_back(i);
      if (!held.empty())
        problem->SetManifold(blocks->intrinsics[c].data(), new ceres::SubsetManifold(np, held));
      std::vector<double> w(cam.params.size());
      for (size_t i = 0; i < w.size(); ++i) {
        const double sd = i < 2   ? options.prior_focal * std::abs(cam.params[i])
                          : i < 4 ? options.prior_center_px
                                  : options.prior_distortion;
        w[i] = options.prior_sigma_px / std::max(sd, 1e-12);
      }
      ceres::CostFunction* prior = VisitCameraModel(cam.model, [&](auto model) {
        return IntrinsicsPrior<decltype(model)::kNumParams>::Create(cam.params, w);
      });
      problem->AddResidualBlock(prior, nullptr, blocks->intrinsics[c].data());
    }
  }
  for (size_t c = 0; c < state.cameras.size(); ++c) {
    if (!camera_used[c]) continue;
    if (options.refine_intrinsics || static_cast<int>(c) != state.reference) {
      problem->SetManifold(blocks->q[c].data(), new ceres::QuaternionManifold());
    }
    if ((static_cast<int>(c) == state.reference && options.refine_intrinsics) ||
        (static_cast<int>(c) != state.reference && state.PoseFixed(static_cast<int>(c)))) {
      problem->SetParameterBlockConstant(blocks->q[c].data());
      problem->SetParameterBlockConstant(blocks->t[c].data());
    }
  }
}

bool SolveBundle(const BundleOptions& options, BundleState* state, BundleSummary* summary) {
  if (!options.refine_intrinsics && !options.use_ceres)
    return SolveBundleLM(options, state, summary);
  const auto start = std::chrono::steady_clock::now();
  *summary = BundleSummary();
  BundleBlocks blocks;
  ceres::Problem problem;
  BuildBundleProblem(*state, options, &blocks, &problem);
  if (problem.NumResidualBlocks() == 0) {
    summary->why = "no observations";
    return false;
  }
  ceres::Solver::Options so;
  switch (options.ceres_solver) {
    case CeresLinearSolver::kSparseSchur:
      so.linear_solver_type = ceres::SPARSE_SCHUR;
      break;
    case CeresLinearSolver::kDenseSchur:
      so.linear_solver_type = ceres::DENSE_SCHUR;
      break;
    case CeresLinearSolver::kIterativeSchurJacobi:
      so.linear_solver_type = ceres::ITERATIVE_SCHUR;
      so.preconditioner_type = ceres::SCHUR_JACOBI;
      break;
  }
  so.num_threads = options.num_threads;
  so.max_num_iterations = options.max_iterations;
  so.function_tolerance = options.function_tolerance;
  so.gradient_tolerance = options.gradient_tolerance;
  so.parameter_tolerance = options.parameter_tolerance;
  so.minimizer_progress_to_stdout = options.verbose;
  so.logging_type = options.verbose ? ceres::PER_MINIMIZER_ITERATION : ceres::SILENT;
  // Schur ordering: the wand frames (points) first, then the cameras.
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (size_t f = 0; f < state->frames.size(); ++f) {
    if (!problem.HasParameterBlock(blocks.wand[f].data())) continue;
    ordering->AddElementToGroup(blocks.wand[f].data(), 0);
  }
  for (size_t c = 0; c < state->cameras.size(); ++c) {
    for (double* b : {blocks.q[c].data(), blocks.t[c].data(), blocks.intrinsics[c].data()}) {
      if (problem.HasParameterBlock(b)) ordering->AddElementToGroup(b, 1);
    }
  }
  so.linear_solver_ordering = ordering;
  ceres::Solver::Summary s;
  ceres::Solve(so, &problem, &s);
  summary->iterations = static_cast<int>(s.iterations.size());
  summary->initial_cost = s.initial_cost;
  summary->final_cost = s.final_cost;
  summary->num_residuals = s.num_residuals_reduced;
  summary->num_parameters = s.num_effective_parameters_reduced;
  summary->report = s.BriefReport();
  summary->seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!s.IsSolutionUsable()) {
    summary->why = "bundle adjustment failed: " + s.message;
    return false;
  }
  blocks.To(state);
  summary->usable = true;
  return true;
}

std::optional<Eigen::Vector2d> Predict(const BundleState& state, const BundleObservation& o) {
  return Project(state.cameras[o.camera], state.cam_from_ref[o.camera],
                 state.Marker(o.frame_index, o.marker));
}

bool ComputeCameraCovariance(const BundleState& state, unsigned refine_intrinsics, double sigma2,
                             CameraCovariance* cov, std::string* error) {
  const int m = static_cast<int>(state.cameras.size());
  // Camera-side unknowns: 6 per active non-reference camera, then the
  // intrinsics of every active camera when refined.
  std::vector<int> pose_index(m, -1), intr_index(m, -1);
  int dim = 0;
  for (int c = 0; c < m; ++c) {
    if (state.camera_active[c] && !state.PoseFixed(c)) {
      pose_index[c] = dim;
      dim += 6;
    }
  }
  // Per camera its free intrinsics' columns (params outside the mask: -1).
  std::vector<std::vector<int>> intr_col(m);
  if (refine_intrinsics) {
    for (int c = 0; c < m; ++c) {
      if (!state.camera_active[c]) continue;
      intr_index[c] = dim;
      const int np = static_cast<int>(state.cameras[c].params.size());
      intr_col[c].assign(np, -1);
      for (int i = 0; i < np; ++i)
        if (IntrinsicFree(refine_intrinsics, i)) intr_col[c][i] = dim++;
    }
  }
  BundleBlocks blocks;
  blocks.From(state);
  ceres::QuaternionManifold qm;
  ceres::SphereManifold<3> sm;
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(dim, dim);  // in Ceres's tangent
  double ssr = 0;
  int n = 0, frames = 0, frame_params = 0;
  if (!refine_intrinsics) {
    // The fast path (bundle_lm.h): its rotation tangent w is twice Ceres's
    // QuaternionManifold delta, so J_ceres = J T with T = diag(2,2,2,1,1,1).
    // (S is taken to Ceres's tangent and the pose covariance back below, so
    // that both paths share the centre's Jacobian through the manifold.)
    ReducedCameraSystem rcs;
    std::string why;
    if (!ComputeReducedCameraSystem(state, 2, &rcs, &why)) {
      if (error) *error = "covariance: " + why;
      return false;
    }
    pose_index = rcs.pose_index;
    dim = static_cast<int>(rcs.S.rows());
    Eigen::VectorXd T = Eigen::VectorXd::Ones(dim);
    for (int c = 0; c < m; ++c)
      if (pose_index[c] >= 0) T.segment<3>(pose_index[c]).setConstant(2.0);
    S = T.asDiagonal() * rcs.S * T.asDiagonal();
    ssr = rcs.ssr;
    n = rcs.num_residuals;
    frames = rcs.num_frames;
    frame_params = rcs.num_frame_parameters;
  } else {
    // Observations of each frame (state.obs is not necessarily grouped).
    std::vector<std::vector<int>> by_frame(state.frames.size());
    for (size_t i = 0; i < state.obs.size(); ++i) {
      if (state.Used(state.obs[i]))
        by_frame[state.obs[i].frame_index].push_back(static_cast<int>(i));
    }
    for (size_t f = 0; f < state.frames.size(); ++f) {
      const auto& list = by_frame[f];
      if (list.empty()) continue;
      ++frames;
      const bool is_point = state.frames[f].is_point;
      frame_params += is_point ? 3 : 5;
      // Local camera-side columns of this frame.
      std::vector<int> local_cols;  // global column of each local column
      std::vector<int> local_of(dim, -1);
      auto local = [&](int global) {
        if (local_of[global] < 0) {
          local_of[global] = static_cast<int>(local_cols.size());
          local_cols.push_back(global);
        }
        return local_of[global];
      };
      const int rows = 2 * static_cast<int>(list.size());
      Eigen::MatrixXd Jf = Eigen::MatrixXd::Zero(rows, 5);
      // Column map per row block: up to 6 + nparams columns.
      std::vector<std::vector<std::pair<int, Eigen::Vector2d>>> jc(list.size());
      Eigen::Matrix<double, 4, 3, Eigen::RowMajor> qplus;
      Eigen::Matrix<double, 3, 2, Eigen::RowMajor> dplus;
      sm.PlusJacobian(blocks.wand[f].data() + 3, dplus.data());
      for (size_t r = 0; r < list.size(); ++r) {
        const BundleObservation& o = state.obs[list[r]];
        const int c = o.camera;
        const Camera& cam = state.cameras[c];
        const int np = static_cast<int>(cam.params.size());
        std::unique_ptr<ceres::CostFunction> cost(VisitCameraModel(cam.model, [&](auto model) {
          using Model = decltype(model);
          return WandMarkerReprojection<Model>::Create(o.uv,
                                                       is_point ? 0.0 : state.offsets[o.marker]);
        }));
        const double* params[5] = {blocks.intrinsics[c].data(), blocks.q[c].data(),
                                   blocks.t[c].data(), blocks.wand[f].data(),
                                   blocks.wand[f].data() + 3};
        Eigen::Matrix<double, 2, Eigen::Dynamic, Eigen::RowMajor> Ji(2, np);
        Eigen::Matrix<double, 2, 4, Eigen::RowMajor> Jq;
        Eigen::Matrix<double, 2, 3, Eigen::RowMajor> Jt, Jp, Jd;
        double* jac[5] = {Ji.data(), Jq.data(), Jt.data(), Jp.data(), Jd.data()};
        double res[2];
        if (!cost->Evaluate(params, res, jac)) {
          if (error) *error = "covariance: a marker projects behind its camera";
          return false;
        }
        ssr += res[0] * res[0] + res[1] * res[1];
        n += 2;
        Jf.block(2 * r, 0, 2, 3) = Jp;
        Jf.block(2 * r, 3, 2, 2) = Jd * dplus;
        if (pose_index[c] >= 0) {
          qm.PlusJacobian(blocks.q[c].data(), qplus.data());
          const Eigen::Matrix<double, 2, 3> Jqt = Jq * qplus;
          for (int k = 0; k < 3; ++k) jc[r].emplace_back(local(pose_index[c] + k), Jqt.col(k));
          for (int k = 0; k < 3; ++k) jc[r].emplace_back(local(pose_index[c] + 3 + k), Jt.col(k));
        }
        if (intr_index[c] >= 0) {
          for (int k = 0; k < np; ++k)
            if (intr_col[c][k] >= 0) jc[r].emplace_back(local(intr_col[c][k]), Ji.col(k));
        }
      }
      const int nl = static_cast<int>(local_cols.size());
      Eigen::MatrixXd Jc = Eigen::MatrixXd::Zero(rows, nl);
      for (size_t r = 0; r < list.size(); ++r) {
        for (const auto& [col, v] : jc[r]) Jc.block(2 * r, col, 2, 1) = v;
      }
      Eigen::Matrix<double, 5, 5> Hff = Jf.transpose() * Jf;
      if (is_point) Hff(3, 3) = Hff(4, 4) = 1.0;  // no direction (zero columns): decoupled
      const Eigen::MatrixXd Hcf = Jc.transpose() * Jf;
      Eigen::LDLT<Eigen::Matrix<double, 5, 5>> ldlt(Hff);
      const Eigen::MatrixXd Sl = Jc.transpose() * Jc - Hcf * ldlt.solve(Hcf.transpose());
      for (int a = 0; a < nl; ++a)
        for (int b = 0; b < nl; ++b) S(local_cols[a], local_cols[b]) += Sl(a, b);
    }
  }
  int p = frame_params + dim;
  cov->num_residuals = n;
  cov->num_parameters = p;
  if (sigma2 < 0) {
    if (n <= p) {
      if (error) *error = "covariance: fewer residuals than parameters";
      return false;
    }
    sigma2 = ssr / (n - p);
  }
  cov->sigma2 = sigma2;
  cov->center_cov.assign(m, Eigen::Matrix3d::Zero());
  cov->pose_cov.assign(m, Eigen::Matrix<double, 6, 6>::Zero());
  if (dim == 0) return true;
  Eigen::LLT<Eigen::MatrixXd> llt(S);
  if (llt.info() != Eigen::Success) {
    if (error) *error = "covariance: the Hessian is singular (a camera or frame is unconstrained)";
    return false;
  }
  const Eigen::MatrixXd Sinv = llt.solve(Eigen::MatrixXd::Identity(dim, dim));
  for (int c = 0; c < m; ++c) {
    if (pose_index[c] < 0) continue;
    const Eigen::Matrix<double, 6, 6> P = sigma2 * Sinv.block<6, 6>(pose_index[c], pose_index[c]);
    cov->pose_cov[c] = PoseCovFromCeresTangent(P);
    // d(centre)/d(Ceres's tangent) by central differences through the manifold.
    Eigen::Matrix<double, 3, 6> Jc;
    const double h = 1e-7;
    for (int k = 0; k < 6; ++k) {
      Eigen::Vector3d cpm[2];
      for (int s = 0; s < 2; ++s) {
        double delta[3] = {0, 0, 0};
        double qn[4];
        Eigen::Vector3d tn(blocks.t[c][0], blocks.t[c][1], blocks.t[c][2]);
        const double step = s == 0 ? h : -h;
        if (k < 3)
          delta[k] = step;
        else
          tn[k - 3] += step;
        qm.Plus(blocks.q[c].data(), delta, qn);
        cpm[s] = Rigid3d(Eigen::Quaterniond(qn[0], qn[1], qn[2], qn[3]), tn).Center();
      }
      Jc.col(k) = (cpm[0] - cpm[1]) / (2 * h);
    }
    cov->center_cov[c] = Jc * P * Jc.transpose();
  }
  return true;
}

}  // namespace vsn
