#include "host/lib/optim/bundle_lm.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <thread>

#include <ceres/loss_function.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include "host/lib/camera/camera_models.h"

namespace vsn {

namespace {

using Mat55 = Eigen::Matrix<double, 5, 5>;
using Mat56 = Eigen::Matrix<double, 5, 6>;
using Mat66 = Eigen::Matrix<double, 6, 6>;
using Mat32 = Eigen::Matrix<double, 3, 2>;
using Vec5 = Eigen::Matrix<double, 5, 1>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

constexpr int kBatchFrames = 128;                           // frames per GEMM of the reduced system
constexpr double kMinDiagonal = 1e-6, kMaxDiagonal = 1e32;  // Ceres's LM clamps

struct Obs {
  Eigen::Vector2d uv;  // measured pixel
  double offset;       // the marker's distance from A along the wand (m)
};

// The observations of one camera in one frame, contiguous in obs.
struct Run {
  int camera;
  int begin, end;
};

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

// An orthonormal basis of the plane orthogonal to the unit vector d.
Mat32 TangentBasis(const Eigen::Vector3d& d) {
  int a = 0;
  for (int i = 1; i < 3; ++i)
    if (std::abs(d[i]) < std::abs(d[a])) a = i;
  const Eigen::Vector3d b1 = d.cross(Eigen::Vector3d::Unit(a)).normalized();
  Mat32 B;
  B.col(0) = b1;
  B.col(1) = d.cross(b1);
  return B;
}

template <typename Model>
bool ProjectOnly(const double* intrinsics, const Eigen::Vector3d& x, Eigen::Vector2d* uv) {
  double out[2];
  if (!Model::ImgFromCam(intrinsics, x.data(), out)) return false;
  *uv = Eigen::Vector2d(out[0], out[1]);
  return uv->allFinite();
}

// Runs fn(chunk, begin, end) over [0, n) split into `threads` chunks.
template <typename Fn>
void ParallelChunks(int n, int threads, Fn&& fn) {
  const int nt = std::max(1, std::min(threads, n));
  std::vector<std::thread> pool;
  for (int k = 1; k < nt; ++k)
    pool.emplace_back([&, k]() {
      fn(k, static_cast<int>(int64_t(n) * k / nt), static_cast<int>(int64_t(n) * (k + 1) / nt));
    });
  fn(0, 0, static_cast<int>(int64_t(n) / nt));
  for (auto& t : pool) t.join();
}

class WandLM {
 public:
  WandLM(const BundleState& state, const BundleOptions& options)
      : state_(state), threads_(std::max(1, options.num_threads)) {
    switch (options.loss) {
      case LossKind::kHuber:
        loss_ = std::make_unique<ceres::HuberLoss>(options.loss_scale_px);
        break;
      case LossKind::kCauchy:
        loss_ = std::make_unique<ceres::CauchyLoss>(options.loss_scale_px);
        break;
      case LossKind::kSquared:
        break;
    }
    Gather();
  }

  int num_frames() const { return static_cast<int>(frame_state_.size()); }
  // Free parameters of the frames: 5 per wand frame, 3 per unpaired point.
  int num_frame_parameters() const {
    int p = 0;
    for (char pt : is_point_) p += pt ? 3 : 5;
    return p;
  }
  int num_observations() const { return static_cast<int>(obs_.size()); }
  int dim() const { return dim_; }
  const std::vector<int>& pose_index() const { return pose_index_; }

  // Phase 1 at the current parameters: every observation's Jacobian, the
  // frames' blocks V and C (C kept in Z_), the cameras' blocks U and the
  // gradient. Returns Σ rho (twice the cost); NaN when a marker does not
  // project.
  double Evaluate() {
    const int nf = num_frames();
    const int nt = std::max(1, std::min(threads_, nf));
    acc_.resize(nt);
    for (int k = 0; k < nt; ++k) acc_[k].ResetEvaluate(dim_);
    for (size_t c = 0; c < R_.size(); ++c) R_[c] = q_[c].toRotationMatrix();
    ParallelChunks(nf, nt, [&](int k, int f0, int f1) { EvaluateFrames(f0, f1, &acc_[k]); });
    double sum = 0;
    g_cam_.setZero(dim_);
    U_.assign(num_pose_cameras_, Mat66::Zero());
    for (int k = 0; k < nt; ++k) {
      if (!acc_[k].ok) return std::numeric_limits<double>::quiet_NaN();
      sum += acc_[k].sum;
      g_cam_ += acc_[k].g;
      for (int i = 0; i < num_pose_cameras_; ++i) U_[i] += acc_[k].U[i];
    }
    factored_ = false;
    return sum;
  }

  // Phase 2 with damping mu (0: Gauss-Newton): the frames' Cholesky factors,
  // Z_ = L⁻¹ C in place, the reduced system S_ and its right-hand side.
  // Once per Evaluate(). False when a frame block is not positive definite.
  bool Factor(double mu) {
    if (factored_) return false;  // Z_ no longer holds C
    factored_ = true;
    const int nf = num_frames();
    const int nt = std::max(1, std::min(threads_, nf));
    acc_.resize(nt);
    for (int k = 0; k < nt; ++k) acc_[k].ResetFactor(dim_, num_pose_cameras_);
    ParallelChunks(nf, nt, [&](int k, int f0, int f1) { FactorFrames(mu, f0, f1, &acc_[k]); });
    S_ = acc_[0].S;
    rhs_ = acc_[0].rhs;
    for (int k = 0; k < nt; ++k) {
      if (!acc_[k].ok) return false;
      if (k == 0) continue;
      S_ += acc_[k].S;
      rhs_ += acc_[k].rhs;
    }
    d_cam_.setZero(dim_);
    for (size_t c = 0; c < pose_index_.size(); ++c) {
      const int pi = pose_index_[c];
      if (pi < 0) continue;
      const Mat66& U = U_[pose_slot_[c]];
      S_.block<6, 6>(pi, pi) += U;
      d_cam_.segment<6>(pi) = U.diagonal().cwiseMax(kMinDiagonal).cwiseMin(kMaxDiagonal);
    }
    S_.diagonal() += mu * d_cam_;
    rhs_ -= g_cam_;
    return true;
  }

  // Solves the factored system; false when S_ is not positive definite.
  // Fills the step and the model's predicted decrease of the cost
  // (1/2 Σ rho) for damping mu.
  bool SolveStep(double mu, double* predicted) {
    dc_.setZero(dim_);
    if (dim_ > 0) {
      Eigen::LLT<Eigen::MatrixXd> llt(S_);
      if (llt.info() != Eigen::Success) return false;
      dc_ = llt.solve(rhs_);
      if (!dc_.allFinite()) return false;
    }
    df_.resize(num_frames());
    double pred = dc_.dot(mu * d_cam_.cwiseProduct(dc_) - g_cam_);
    for (int f = 0; f < num_frames(); ++f) {
      Vec5 y = -h_[f];
      for (int r = run_begin_[f]; r < run_begin_[f + 1]; ++r) {
        const int pi = pose_index_[runs_[r].camera];
        if (pi >= 0) y.noalias() -= Z_[r] * dc_.segment<6>(pi);
      }
      df_[f] = L_[f].transpose().triangularView<Eigen::Upper>().solve(y);
      pred += df_[f].dot(mu * d_frame_[f].cwiseProduct(df_[f]) - g_frame_[f]);
    }
    *predicted = 0.5 * pred;
    return std::isfinite(*predicted);
  }

  // δcᵀ S δc of the last step (S as factored, with its damping).
  double CameraStepNorm2() const { return dim_ > 0 ? dc_.dot(S_ * dc_) : 0.0; }

  // |step| and |x| (2-norms over every parameter) for the step tolerance.
  double StepNorm() const {
    double s = dc_.squaredNorm();
    for (const Vec5& d : df_) s += d.squaredNorm();
    return std::sqrt(s);
  }
  double ParameterNorm() const {
    double s = 0;
    for (size_t c = 0; c < q_.size(); ++c)
      if (pose_index_[c] >= 0) s += q_[c].coeffs().squaredNorm() + t_[c].squaredNorm();
    for (int f = 0; f < num_frames(); ++f) s += P_[f].squaredNorm() + d_[f].squaredNorm();
    return std::sqrt(s);
  }
  double GradientMaxNorm() const {
    double g = g_cam_.size() ? g_cam_.cwiseAbs().maxCoeff() : 0.0;
    for (const Vec5& v : g_frame_) g = std::max(g, v.cwiseAbs().maxCoeff());
    return g;
  }

  // Moves to x + step, keeping x; Revert() goes back to it.
  void TakeStep() {
    qn_ = q_;
    tn_ = t_;
    for (size_t c = 0; c < q_.size(); ++c) {
      const int pi = pose_index_[c];
      if (pi < 0) continue;
      const Eigen::Vector3d w = dc_.segment<3>(pi);
      const double angle = w.norm();
      const Eigen::Quaterniond dq = angle > 0
                                        ? Eigen::Quaterniond(Eigen::AngleAxisd(angle, w / angle))
                                        : Eigen::Quaterniond::Identity();
      qn_[c] = (dq * q_[c]).normalized();
      tn_[c] = t_[c] + dc_.segment<3>(pi + 3);
    }
    Pn_.resize(num_frames());
    dn_.resize(num_frames());
    for (int f = 0; f < num_frames(); ++f) {
      Pn_[f] = P_[f] + df_[f].head<3>();
      dn_[f] = (d_[f] + B_[f] * df_[f].tail<2>()).normalized();
    }
    SwapTrial();
  }
  void Revert() { SwapTrial(); }

  void WriteBack(BundleState* state) const {
    for (size_t c = 0; c < q_.size(); ++c)
      if (pose_index_[c] >= 0) state->cam_from_ref[c] = Rigid3d(q_[c], t_[c]);
    for (int f = 0; f < num_frames(); ++f) {
      state->frames[frame_state_[f]].point = P_[f];
      state->frames[frame_state_[f]].dir = d_[f];
    }
  }

  const Eigen::MatrixXd& S() const { return S_; }

 private:
  struct Accumulator {
    // phase 1
    std::vector<Mat66> U;  // per pose camera
    Eigen::VectorXd g;
    double sum = 0;
    // phase 2
    Eigen::MatrixXd S;  // -Zᵀ Z of this thread's frames
    Eigen::VectorXd rhs;
    Eigen::MatrixXd Zb, G;     // the batch: 5 rows per frame, 6 columns per camera in it
    std::vector<int> local;    // per pose camera: its column block in Zb, -1
    std::vector<int> cameras;  // per column block: the camera's pose index
    int batch = 0;             // frames in Zb
    bool ok = true;
    void ResetEvaluate(int dim) {
      U.assign(dim / 6, Mat66::Zero());
      g.setZero(dim);
      sum = 0;
      ok = true;
    }
    void ResetFactor(int dim, int pose_cameras) {
      S.setZero(dim, dim);
      rhs.setZero(dim);
      if (Zb.rows() != 5 * kBatchFrames || Zb.cols() != dim) Zb.setZero(5 * kBatchFrames, dim);
      local.assign(pose_cameras, -1);
      cameras.clear();
      batch = 0;
      ok = true;
    }
  };

  void SwapTrial() {
    q_.swap(qn_);
    t_.swap(tn_);
    P_.swap(Pn_);
    d_.swap(dn_);
  }

  void Gather() {
    const int m = static_cast<int>(state_.cameras.size());
    q_.resize(m);
    t_.resize(m);
    R_.resize(m);
    for (int c = 0; c < m; ++c) {
      q_[c] = state_.cam_from_ref[c].rotation.normalized();
      t_[c] = state_.cam_from_ref[c].translation;
    }
    // The used observations by frame, then by camera (counting sort).
    const int nfs = static_cast<int>(state_.frames.size());
    std::vector<int> count(nfs + 1, 0);
    std::vector<char> camera_used(m, 0);
    for (const BundleObservation& o : state_.obs) {
      if (!state_.Used(o)) continue;
      ++count[o.frame_index + 1];
      camera_used[o.camera] = 1;
    }
    for (int f = 0; f < nfs; ++f) count[f + 1] += count[f];
    std::vector<int> order(count[nfs]);
    {
      std::vector<int> at(count.begin(), count.end() - 1);
      for (size_t i = 0; i < state_.obs.size(); ++i)
        if (state_.Used(state_.obs[i]))
          order[at[state_.obs[i].frame_index]++] = static_cast<int>(i);
    }
    pose_index_.assign(m, -1);
    pose_slot_.assign(m, -1);
    dim_ = 0;
    num_pose_cameras_ = 0;
    for (int c = 0; c < m; ++c) {
      if (!camera_used[c] || state_.PoseFixed(c)) continue;
      pose_index_[c] = dim_;
      pose_slot_[c] = num_pose_cameras_++;
      dim_ += 6;
    }
    obs_.reserve(order.size());
    run_begin_.push_back(0);
    for (int f = 0; f < nfs; ++f) {
      if (count[f] == count[f + 1]) continue;
      const auto first = order.begin() + count[f], last = order.begin() + count[f + 1];
      std::stable_sort(first, last,
                       [&](int a, int b) { return state_.obs[a].camera < state_.obs[b].camera; });
      frame_state_.push_back(f);
      is_point_.push_back(state_.frames[f].is_point ? 1 : 0);
      P_.push_back(state_.frames[f].point);
      d_.push_back(state_.frames[f].dir.normalized());
      for (auto it = first; it != last; ++it) {
        const BundleObservation& o = state_.obs[*it];
        if (runs_.size() == static_cast<size_t>(run_begin_.back()) ||
            runs_.back().camera != o.camera) {
          const int at = static_cast<int>(obs_.size());
          runs_.push_back(Run{o.camera, at, at});
        }
        obs_.push_back(Obs{o.uv, state_.frames[f].is_point ? 0.0 : state_.offsets[o.marker]});
        runs_.back().end = static_cast<int>(obs_.size());
      }
      run_begin_.push_back(static_cast<int>(runs_.size()));
    }
    const int nf = num_frames();
    V_.resize(nf);
    L_.resize(nf);
    h_.resize(nf);
    g_frame_.resize(nf);
    d_frame_.resize(nf);
    B_.resize(nf);
    Z_.resize(runs_.size());
  }

  void EvaluateFrames(int f0, int f1, Accumulator* a) {
    for (int f = f0; f < f1 && a->ok; ++f) {
      const Mat32 B = TangentBasis(d_[f]);
      B_[f] = B;
      Mat55 V = Mat55::Zero();
      Vec5 g = Vec5::Zero();
      for (int r = run_begin_[f]; r < run_begin_[f + 1] && a->ok; ++r) {
        const int c = runs_[r].camera;
        const int pi = pose_index_[c];
        const Camera& cam = state_.cameras[c];
        const Eigen::Matrix3d& R = R_[c];
        const Eigen::Vector3d& t = t_[c];
        Mat56 C = Mat56::Zero();
        Mat66 U = Mat66::Zero();
        Vec6 gc = Vec6::Zero();
        VisitCameraModel(cam.model, [&](auto model) {
          using Model = decltype(model);
          for (int i = runs_[r].begin; i < runs_[r].end; ++i) {
            const Obs& o = obs_[i];
            const Eigen::Vector3d Xr = R * (P_[f] + o.offset * d_[f]);
            Eigen::Vector2d uv;
            Eigen::Matrix<double, 2, 3> Jp;
            if (!ImgFromCamJacobian<Model>(cam.params.data(), Xr + t, &uv, &Jp)) {
              a->ok = false;
              return 0;
            }
            Eigen::Vector2d res = uv - o.uv;
            const double s = res.squaredNorm();
            if (loss_) {
              // IRLS: residual and Jacobian scaled by sqrt(rho').
              double rho[3];
              loss_->Evaluate(s, rho);
              a->sum += rho[0];
              const double sw = std::sqrt(std::max(rho[1], 0.0));
              res *= sw;
              Jp *= sw;
            } else {
              a->sum += s;
            }
            const Eigen::Matrix<double, 2, 3> JpR = Jp * R;
            Eigen::Matrix<double, 2, 5> Jf;
            Jf.leftCols<3>() = JpR;
            Jf.rightCols<2>() = o.offset * (JpR * B);
            V.noalias() += Jf.transpose() * Jf;
            g.noalias() += Jf.transpose() * res;
            if (pi >= 0) {
              Eigen::Matrix<double, 2, 6> Jc;
              Jc.leftCols<3>() = -Jp * Skew(Xr);
              Jc.rightCols<3>() = Jp;
              C.noalias() += Jf.transpose() * Jc;
              U.noalias() += Jc.transpose() * Jc;
              gc.noalias() += Jc.transpose() * res;
            }
          }
          return 0;
        });
        Z_[r] = C;
        if (pi >= 0) {
          a->U[pose_slot_[c]] += U;
          a->g.segment<6>(pi) += gc;
        }
      }
      // An unpaired point has no direction: its two direction rows are
      // zero in J; unit diagonal entries keep the block invertible and
      // decoupled (zero gradient, so a zero step; exact marginalisation).
      if (is_point_[f]) V(3, 3) = V(4, 4) = 1.0;
      V_[f] = V;
      g_frame_[f] = g;
    }
  }

  void FactorFrames(double mu, int f0, int f1, Accumulator* a) {
    for (int f = f0; f < f1 && a->ok; ++f) {
      const Vec5 D = V_[f].diagonal().cwiseMax(kMinDiagonal).cwiseMin(kMaxDiagonal);
      d_frame_[f] = D;
      Mat55 Vd = V_[f];
      Vd.diagonal() += mu * D;
      const Eigen::LLT<Mat55> llt(Vd);
      if (llt.info() != Eigen::Success) {
        a->ok = false;
        break;
      }
      L_[f] = llt.matrixL();
      const auto Lt = L_[f].triangularView<Eigen::Lower>();
      h_[f] = Lt.solve(g_frame_[f]);
      bool any = false;
      for (int r = run_begin_[f]; r < run_begin_[f + 1]; ++r) {
        const int c = runs_[r].camera;
        const int pi = pose_index_[c];
        if (pi < 0) continue;
        Lt.solveInPlace(Z_[r]);
        a->rhs.segment<6>(pi).noalias() += Z_[r].transpose() * h_[f];
        int& slot = a->local[pose_slot_[c]];
        if (slot < 0) {
          slot = static_cast<int>(a->cameras.size());
          a->cameras.push_back(pi);
        }
        a->Zb.block<5, 6>(5 * a->batch, 6 * slot) = Z_[r];
        any = true;
      }
      if (any && ++a->batch == kBatchFrames) Flush(a);
    }
    Flush(a);
  }

  // S -= Zbᵀ Zb over the batch's cameras, then an empty batch.
  static void Flush(Accumulator* a) {
    const int u = static_cast<int>(a->cameras.size());
    if (a->batch > 0 && u > 0) {
      const auto Zb = a->Zb.topLeftCorner(5 * a->batch, 6 * u);
      a->G.setZero(6 * u, 6 * u);
      a->G.selfadjointView<Eigen::Lower>().rankUpdate(Zb.transpose());
      for (int i = 0; i < u; ++i) {
        const int A = a->cameras[i];
        const Mat66 Gii = a->G.block<6, 6>(6 * i, 6 * i).selfadjointView<Eigen::Lower>();
        a->S.block<6, 6>(A, A) -= Gii;
        for (int j = 0; j < i; ++j) {
          const int Bj = a->cameras[j];
          const Mat66 Gij = a->G.block<6, 6>(6 * i, 6 * j);
          a->S.block<6, 6>(A, Bj) -= Gij;
          a->S.block<6, 6>(Bj, A) -= Gij.transpose();
        }
      }
      a->Zb.topLeftCorner(5 * a->batch, 6 * u).setZero();
    }
    std::fill(a->local.begin(), a->local.end(), -1);
    a->cameras.clear();
    a->batch = 0;
  }

  const BundleState& state_;
  const int threads_;
  std::unique_ptr<ceres::LossFunction> loss_;  // null: squared
  // cameras
  std::vector<Eigen::Quaterniond> q_, qn_;  // cam_from_ref rotation (current, other)
  std::vector<Eigen::Vector3d> t_, tn_;     // cam_from_ref translation (m)
  std::vector<Eigen::Matrix3d> R_;          // q_ as matrices at the evaluation
  std::vector<int> pose_index_;             // first tangent row, -1: not free
  std::vector<int> pose_slot_;              // 0.. over the free cameras, -1
  int dim_ = 0, num_pose_cameras_ = 0;
  // frames
  std::vector<int> frame_state_;         // index into state_.frames
  std::vector<char> is_point_;           // 1: an unpaired point (3 parameters)
  std::vector<Eigen::Vector3d> P_, Pn_;  // marker A (m)
  std::vector<Eigen::Vector3d> d_, dn_;  // unit direction
  std::vector<int> run_begin_;           // per frame + 1: first run
  std::vector<Run> runs_;
  std::vector<Obs> obs_;
  // the linearisation (per frame / run / camera row)
  std::vector<Mat55> V_;       // JᵀJ of the frame's 5 parameters
  std::vector<Mat55> L_;       // Cholesky factor of the damped V
  std::vector<Vec5> h_;        // L⁻¹ g_frame
  std::vector<Vec5> g_frame_;  // gradient
  std::vector<Vec5> d_frame_;  // clamped diagonal of V
  std::vector<Mat32> B_;       // tangent basis of d
  std::vector<Mat56> Z_;       // per run: C after Evaluate, L⁻¹ C after Factor
  std::vector<Mat66> U_;       // per pose camera: JᵀJ of its 6 parameters
  bool factored_ = false;
  std::vector<Accumulator> acc_;
  Eigen::MatrixXd S_;
  Eigen::VectorXd rhs_, g_cam_, d_cam_, dc_;
  std::vector<Vec5> df_;
};

}  // namespace

bool SolveBundleLM(const BundleOptions& options, BundleState* state, BundleSummary* summary) {
  const auto start = std::chrono::steady_clock::now();
  *summary = BundleSummary();
  if (options.refine_intrinsics) {
    summary->why = "SolveBundleLM holds the intrinsics (refine_intrinsics is Ceres's)";
    return false;
  }
  WandLM lm(*state, options);
  if (lm.num_observations() == 0) {
    summary->why = "no observations";
    return false;
  }
  const int n = 2 * lm.num_observations();
  const int p = lm.dim() + lm.num_frame_parameters();
  summary->num_residuals = n;
  summary->num_parameters = p;
  double sum = lm.Evaluate();
  if (!std::isfinite(sum)) {
    summary->why = "bundle adjustment failed: a marker does not project at the start";
    return false;
  }
  summary->initial_cost = 0.5 * sum;
  double radius = 1e4, decrease = 2;  // Ceres's initial trust region and its divisor
  const char* termination = "NO_CONVERGENCE";
  int iterations = 0;
  auto elapsed = [&]() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  while (iterations < options.max_iterations) {
    const double mu = 1.0 / radius;
    if (lm.GradientMaxNorm() <= options.gradient_tolerance) {
      termination = "CONVERGENCE (gradient)";
      break;
    }
    ++iterations;
    double predicted = 0;
    bool success = false;
    if (lm.Factor(mu) && lm.SolveStep(mu, &predicted) && predicted > 0) {
      // A step below the parameter tolerance ends the solve, but is taken
      // first when it lowers the cost (Ceres stops before it).
      const bool tiny = lm.StepNorm() <= options.parameter_tolerance *
                                             (lm.ParameterNorm() + options.parameter_tolerance);
      lm.TakeStep();
      const double new_sum = lm.Evaluate();  // also the next linearisation
      const double rho = (0.5 * (sum - new_sum)) / predicted;
      success = std::isfinite(new_sum) && rho > 1e-3;
      if (options.verbose)
        std::fprintf(stderr,
                     "  lm %3d: cost %.9e -> %.9e (predicted %.3e) rho %.3f |step| %.3e mu %.1e "
                     "%.3f s\n",
                     iterations, 0.5 * sum, 0.5 * new_sum, predicted, rho, lm.StepNorm(), mu,
                     elapsed());
      if (success) {
        const double change = std::abs(sum - new_sum) / std::max(sum, 1e-300);
        radius = std::min(1e16, radius / std::max(1.0 / 3.0, 1.0 - std::pow(2 * rho - 1, 3)));
        decrease = 2;
        // The cameras' step in standard deviations of their estimate: their
        // covariance is σ² S⁻¹ (the frames marginalised), so the step's
        // squared Mahalanobis length is δcᵀ S δc / σ² (S damped by mu:
        // slightly more).
        const double sigma2 = n > p ? sum / (n - p) : 0.0;
        const double mahalanobis2 = sigma2 > 0 ? lm.CameraStepNorm2() / sigma2 : HUGE_VAL;
        sum = new_sum;
        if (tiny) {
          termination = "CONVERGENCE (step)";
          break;
        }
        if (change <= options.function_tolerance) {
          termination = "CONVERGENCE (function)";
          break;
        }
        if (mahalanobis2 <= options.step_sigmas * options.step_sigmas) {
          termination = "CONVERGENCE (step below step_sigmas)";
          break;
        }
        continue;
      }
      lm.Revert();
      if (!std::isfinite(lm.Evaluate())) {
        summary->why = "bundle adjustment failed: a marker no longer projects";
        return false;
      }
      if (tiny) {
        termination = "CONVERGENCE (step)";
        break;
      }
    } else if (lm.dim() == 0 && predicted <= 0) {
      termination = "CONVERGENCE (no decrease possible)";
      break;
    } else {
      // Factor() used up the evaluation: evaluate again for the next damping.
      if (!std::isfinite(lm.Evaluate())) {
        summary->why = "bundle adjustment failed: a marker no longer projects";
        return false;
      }
    }
    radius /= decrease;
    decrease *= 2;
    if (radius < 1e-32) {
      termination = "CONVERGENCE (trust region)";
      break;
    }
  }
  lm.WriteBack(state);
  summary->usable = true;
  summary->iterations = iterations;
  summary->final_cost = 0.5 * sum;
  summary->seconds = elapsed();
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "vsn LM: Iterations: %d, Initial cost: %e, Final cost: %e, Termination: %s, "
                "%.3f s",
                iterations, summary->initial_cost, summary->final_cost, termination,
                summary->seconds);
  summary->report = buf;
  return true;
}

bool ComputeReducedCameraSystem(const BundleState& state, int num_threads, ReducedCameraSystem* out,
                                std::string* error) {
  BundleOptions o;
  o.num_threads = num_threads;
  WandLM lm(state, o);
  const double sum = lm.Evaluate();
  if (!std::isfinite(sum) || !lm.Factor(0.0)) {
    if (error) *error = "a wand frame is unconstrained or a marker does not project";
    return false;
  }
  out->S = lm.S();
  out->pose_index = lm.pose_index();
  out->ssr = sum;
  out->num_residuals = 2 * lm.num_observations();
  out->num_frames = lm.num_frames();
  out->num_frame_parameters = lm.num_frame_parameters();
  return true;
}

}  // namespace vsn
