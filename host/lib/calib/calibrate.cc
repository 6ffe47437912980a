#include "host/lib/calib/calibrate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <optional>

#include "host/lib/calib/camera_notes.h"
#include "host/lib/calib/camera_recovery.h"
#include "host/lib/calib/frame_init.h"
#include "host/lib/calib/metrics.h"
#include "host/lib/calib/pair_init.h"
#include "host/lib/calib/pairwise.h"
#include "host/lib/calib/registration.h"
#include "host/lib/calib/verdict.h"
#include "host/lib/calib/world_frame.h"
#include "host/lib/optim/frame_fit.h"
#include "host/lib/optim/standardized_residuals.h"

namespace vsn {

namespace {

using Clock = std::chrono::steady_clock;

class StageTimer {
 public:
  StageTimer(CalibrationResult* result, const CalibrateOptions& opt)
      : result_(result), verbose_(opt.verbose), progress_(opt.progress && !opt.verbose) {}
  void Done(const char* stage) {
    const auto now = Clock::now();
    const double s = std::chrono::duration<double>(now - last_).count();
    result_->stage_seconds.emplace_back(stage, s);
    if (verbose_) std::fprintf(stderr, "calibrate: %-28s %8.3f s\n", stage, s);
    last_ = now;
    if (!progress_) return;
    // A long run (over 2 s) says where it is, one line per stage; the
    // stages done before that in one line.
    double total = 0;
    for (const auto& st : result_->stage_seconds) total += st.second;
    if (total < 2.0) return;
    if (total - s < 2.0) {
      std::string done;
      for (const auto& st : result_->stage_seconds) done += (done.empty() ? "" : ", ") + st.first;
      std::fprintf(stderr, "calibrate: %s done (%.1f s)\n", done.c_str(), total);
      return;
    }
    std::fprintf(stderr, "calibrate: %s done (%.1f s, %.1f s in all)\n", stage, s, total);
  }
  bool progress() const { return progress_; }
  // Seconds since the current stage started, and since the run started.
  double StageSeconds() const {
    return std::chrono::duration<double>(Clock::now() - last_).count();
  }
  double RunSeconds() const {
    double total = StageSeconds();
    for (const auto& st : result_->stage_seconds) total += st.second;
    return total;
  }

 private:
  CalibrationResult* result_;
  bool verbose_, progress_;
  Clock::time_point last_ = Clock::now();
};

// One camera's full view of the wand in a frame: uv per marker (the
// registration's view type, so both stages group the views once).
using View = RegistrationView;

// Classifies every observation as inlier/outlier by its current 2-D error;
// returns the per-coordinate sigma estimated from the inliers' median.
double RejectOutliers(const CalibrateOptions& opt, BundleState* st) {
  // residuals standardised by their leverage (standardized_residuals.h):
  // the scale and the gate hold for points seen twice and wands seen 8 times
  const std::vector<StandardizedResidual> z = StandardizeResiduals(*st);
  const double sigma = RobustSigmaOf(z);
  const double thr = std::max(opt.outlier_sigmas * sigma, opt.outlier_floor_px);
  for (size_t i = 0; i < st->obs.size(); ++i) {
    const BundleObservation& o = st->obs[i];
    if (!st->camera_active[o.camera] || !st->frames[o.frame_index].active) continue;
    st->obs[i].inlier = z[i].valid && z[i].d2 < thr * thr;
  }
  return sigma;
}

// A frame stays in the problem with inlier observations from >= 2 cameras
// and more scalars than its 5 parameters; a camera with too few used
// observations leaves (and may take frames with it: two rounds).
void UpdateActivity(const CalibrateOptions& opt, BundleState* st) {
  const int nm = static_cast<int>(st->offsets.size());
  for (int round = 0; round < 2; ++round) {
    std::vector<int> n_obs(st->frames.size(), 0);
    std::vector<int> first_cam(st->frames.size(), -1);
    std::vector<char> two_cams(st->frames.size(), 0);
    for (const BundleObservation& o : st->obs) {
      if (!o.inlier || !st->camera_active[o.camera]) continue;
      const int f = o.frame_index;
      ++n_obs[f];
      if (first_cam[f] < 0)
        first_cam[f] = o.camera;
      else if (first_cam[f] != o.camera)
        two_cams[f] = 1;
    }
    for (size_t f = 0; f < st->frames.size(); ++f) {
      // more scalars than parameters: a wand frame 5, a point 3
      const int need = st->frames[f].is_point ? 2 : nm + 1;
      if (st->frames[f].active) st->frames[f].active = two_cams[f] && n_obs[f] >= need;
    }
    std::vector<int> per_cam(st->cameras.size(), 0);
    for (const BundleObservation& o : st->obs)
      if (st->Used(o)) ++per_cam[o.camera];
    for (size_t c = 0; c < st->cameras.size(); ++c) {
      if (static_cast<int>(c) == st->reference) continue;
      if (st->camera_active[c] && per_cam[c] < opt.min_camera_observations)
        st->camera_active[c] = 0;
    }
  }
}

// Per-coordinate sigma of the residuals at the start (robust), for the
// first robust pass's loss scale.
double InitialSigma(const BundleState& st) {
  return RobustSigmaOf(StandardizeResiduals(st));
}

// Observations whose marker does not project (behind its camera, e.g. a
// view left out of a frame's triangulation) leave before a solve.
void DropUnprojectable(BundleState* st) {
  for (BundleObservation& o : st->obs)
    if (st->Used(o) && !Predict(*st, o)) o.inlier = false;
}

bool SolveChecked(const BundleOptions& options, BundleState* st, BundleSummary* summary) {
  DropUnprojectable(st);
  return SolveBundle(options, st, summary);
}

BundleOptions RobustOptions(const CalibrateOptions& opt, double sigma);
bool SolveRobust(const CalibrateOptions& opt, double sigma, BundleState* st, BundleSummary* bs) {
  return SolveChecked(RobustOptions(opt, sigma), st, bs);
}

BundleOptions RobustOptions(const CalibrateOptions& opt, double sigma) {
  BundleOptions b;
  b.loss = opt.robust_loss;
  b.loss_scale_px = std::max(opt.robust_scale_px, 2 * sigma);
  b.max_iterations = opt.robust_max_iterations;
  b.function_tolerance = b.gradient_tolerance = b.parameter_tolerance = opt.robust_tolerance;
  b.num_threads = opt.num_threads;
  b.ceres_solver = opt.ceres_solver;
  b.use_ceres = opt.ceres_ba;
  b.verbose = opt.verbose;
  // Intrinsics that are only guesses are refined in the robust passes too:
  // the inliers, the partial views and the frames' gates are then decided
  // with the intrinsics the final pass will have.
  b.refine_intrinsics = opt.refine_intrinsics;
  b.prior_sigma_px = std::max(sigma, 0.05);
  return b;
}

// The stages of CalibrateFromPairs, in the order they run; the state they
// pass on is the pipeline's members (each stage says what it reads and sets).
class Pipeline {
 public:
  Pipeline(const Dataset& ds, const WandObservations& full_views,
           const std::vector<PairCalibration>& pairs, const CalibrateOptions& opt,
           CalibrationResult* result)
      : ds_(ds),
        full_views_(full_views),
        pairs_(pairs),
        opt_(opt),
        R_(*result),
        m_(static_cast<int>(ds.cameras.size())),
        nm_(ds.wand.markers),
        blob_index_(ds.blobs) {}

  bool Run(std::string* error);

 private:
  // 3. The vision graph, Dijkstra from the reference camera, chained poses
  // (sets initial_, the result's graph fields and each camera's init).
  void VisionGraphStage();
  // 3a. Partial recalibration or refinement (`--from`): the given poses
  // replace the chained ones; held_ marks the cameras kept fixed.
  bool GivenPosesStage(std::string* error);
  // 3b. Cameras the graph does not reach: incremental registration.
  void RegistrationStage();
  // 4. The bundle-adjustment state: the initial poses, the wand frames seen
  // whole by >= 2 cameras triangulated, every full view's observations, the
  // unpaired points.
  void InitialStateStage();
  // 5-6. Robust passes with outlier rejection; after the first, the frames
  // not yet in the problem and the partial views join (ReinitFrames).
  void RobustStage();
  // Cameras the robust passes could not reconcile: resection, one more pass.
  void ResectionStage();
  // Cameras with a pose that left the problem: registered again, one pass.
  void RecoveryStage();
  // 6-7. The final pass: squared loss on the inliers (the ML estimate).
  void FinalStage();
  BundleOptions FinalOptions() const;
  // 9a. The cameras' covariance at the solution.
  void CovarianceStage();
  // Per camera: calibrated, or why not and what to do.
  void CameraStatusStage();
  // 8. The world frame (the floor triangle, or the given calibration's).
  void WorldFrameStage();
  // 9b. The metrics of the paper's Section IV-A, counts, outliers.
  void MetricsStage();
  // The verdict; whether the result is usable.
  void VerdictStage();

  void InitPoints(double gate);
  void ReinitFrames(const std::vector<char>& held_frames);

  const Dataset& ds_;
  const WandObservations& full_views_;
  const std::vector<PairCalibration>& pairs_;
  const CalibrateOptions& opt_;
  CalibrationResult& R_;
  const int m_, nm_;
  const BlobIndex blob_index_;
  std::unique_ptr<StageTimer> timer_;

  int ref_ = 0;  // the reference camera (the gauge)
  VisionGraph graph_;
  std::string components_text_;                  // "{0, 1} and {2}" when the graph is split
  std::vector<std::optional<Rigid3d>> initial_;  // initial cam_from_ref per camera
  std::vector<char> held_;                       // cameras held at their given pose
  BundleState st_;
  // The wand frames of the problem (st_.frames[0..frames_.size())) with
  // their full views, whether each is initialised, which cameras see it whole.
  std::vector<std::pair<int64_t, std::vector<View>>> frames_;
  std::vector<char> frame_init_;
  std::vector<std::vector<char>> has_full_;
  std::vector<std::vector<int>> point_obs_;  // observations of each unpaired point
  double sigma_ = 0;                         // robust per-coordinate residual scale
  bool final_ok_ = false;
  CameraCovariance cov_;
  bool have_cov_ = false;
  ReprojectionStats rs_;
  std::vector<char> calibrated_;
  std::vector<MarkerObservation> tri_obs_;
};

bool Pipeline::Run(std::string* error) {
  const auto stages_before = R_.stage_seconds;
  const WandIdStats id_stats = R_.wand_id_stats;
  R_ = CalibrationResult();
  R_.stage_seconds = stages_before;
  R_.wand_id_stats = id_stats;
  R_.num_cameras = m_;
  R_.reference_camera = opt_.reference_camera;
  R_.cameras.resize(m_);
  for (int c = 0; c < m_; ++c) R_.cameras[c].camera = ds_.cameras[c];
  if (opt_.reference_camera < 0 || opt_.reference_camera >= m_) {
    if (error)
      *error = "reference camera " + std::to_string(opt_.reference_camera) + " is not in 0.." +
               std::to_string(m_ - 1);
    return false;
  }
  timer_ = std::make_unique<StageTimer>(&R_, opt_);
  ref_ = opt_.reference_camera;

  VisionGraphStage();
  timer_->Done("vision graph");
  held_.assign(m_, 0);
  if (opt_.from && !GivenPosesStage(error)) return false;
  if (opt_.register_incrementally &&
      std::any_of(initial_.begin(), initial_.end(), [](const auto& p) { return !p.has_value(); })) {
    RegistrationStage();
    timer_->Done("registration");
  }
  InitialStateStage();
  timer_->Done("triangulation");
  RobustStage();
  ResectionStage();
  UpdateActivity(opt_, &st_);
  RecoveryStage();
  FinalStage();
  timer_->Done("final BA");
  CovarianceStage();
  timer_->Done("covariance");
  CameraStatusStage();
  timer_->Done("status");
  WorldFrameStage();
  timer_->Done("world frame");
  MetricsStage();
  timer_->Done("metrics");
  VerdictStage();
  return true;
}

void Pipeline::VisionGraphStage() {
  graph_ = BuildVisionGraph(m_, pairs_, opt_.graph);
  const ShortestPaths paths = Dijkstra(graph_, ref_);
  initial_ = ChainPoses(graph_, paths);
  R_.components = ConnectedComponents(graph_);
  R_.pairwise_rms = Eigen::MatrixXd::Constant(m_, m_, -1.0);
  R_.common_frames = graph_.common_frames;
  R_.pair_why = graph_.why_no_edge;
  for (int a = 0; a < m_; ++a)
    for (int b = 0; b < m_; ++b)
      if (graph_.HasEdge(a, b)) R_.pairwise_rms(a, b) = graph_.weight(a, b);
  if (R_.components.size() > 1) components_text_ = DescribeComponents(R_.components);
  for (int c = 0; c < m_; ++c) {
    R_.cameras[c].dijkstra_parent = paths.parent[c];
    R_.cameras[c].dijkstra_distance = paths.Reachable(c) ? paths.distance[c] : -1;
  }
  for (int c = 0; c < m_; ++c) R_.cameras[c].init = InitDescription(paths, c);
}

bool Pipeline::GivenPosesStage(std::string* error) {
  const CalibrationResult& F = *opt_.from;
  if (static_cast<int>(F.cameras.size()) != m_) {
    if (error)
      *error = opt_.from_name + " has " + std::to_string(F.cameras.size()) +
               " cameras, the dataset " + std::to_string(m_);
    return false;
  }
  std::vector<char> solve(m_, 0);
  for (int c : opt_.recalibrate) {
    if (c < 0 || c >= m_) {
      if (error)
        *error =
            "camera " + std::to_string(c) + " to re-solve is not in 0.." + std::to_string(m_ - 1);
      return false;
    }
    solve[c] = 1;
  }
  const bool partial = !opt_.recalibrate.empty();
  // The gauge: the given reference camera unless it is re-solved, then
  // the first held camera.
  int g = F.reference_camera;
  if (g < 0 || g >= m_ || !F.cameras[g].calibrated || solve[g]) {
    g = -1;
    for (int c = 0; c < m_ && g < 0; ++c)
      if (F.cameras[c].calibrated && !solve[c]) g = c;
  }
  if (g < 0) {
    if (error) *error = opt_.from_name + ": no calibrated camera is left to hold the frame";
    return false;
  }
  ref_ = g;
  R_.reference_camera = ref_;
  R_.components.clear();  // no vision graph
  components_text_.clear();
  const Rigid3d world_from_ref = F.cameras[ref_].cam_from_world.Inverse();
  for (int c = 0; c < m_; ++c) {
    initial_[c].reset();
    R_.cameras[c].init.clear();
    R_.cameras[c].dijkstra_parent = -1;
    if (!F.cameras[c].calibrated || solve[c]) continue;
    initial_[c] = F.cameras[c].cam_from_world * world_from_ref;
    R_.cameras[c].init = (partial ? "held at its pose in " : "from its pose in ") + opt_.from_name;
    held_[c] = partial && c != ref_;
  }
  return true;
}

void Pipeline::RegistrationStage() {
  RegistrationOptions ro;
  ro.pixel_sigma = opt_.assumed_sigma_px;
  ro.labels_ambiguous = full_views_.labels_ambiguous;
  ro.seed = opt_.seed;
  // The reference camera alone in its component: the largest component of
  // the graph is the start (its poses chained from its first camera), the
  // reference is registered onto it like any other camera.
  int start = ref_;
  {
    size_t own = 0, largest = 0;
    int largest_i = -1;
    for (size_t k = 0; k < R_.components.size(); ++k) {
      const auto& comp = R_.components[k];
      if (std::find(comp.begin(), comp.end(), ref_) != comp.end()) own = comp.size();
      if (comp.size() > largest) {
        largest = comp.size();
        largest_i = static_cast<int>(k);
      }
    }
    if (own < 2 && largest >= 2) {
      start = R_.components[largest_i][0];
      const ShortestPaths p2 = Dijkstra(graph_, start);
      initial_ = ChainPoses(graph_, p2);
      for (int c = 0; c < m_; ++c) R_.cameras[c].init = InitDescription(p2, c);
    }
  }
  RegistrationResult rr =
      RegisterCameras(ds_.cameras, RegistrationItems(full_views_, ds_.points, m_, nm_),
                      ds_.wand.Offsets(), start, initial_, ro);
  if (rr.why.empty() && start != ref_) {
    if (rr.cam_from_ref[ref_]) {
      // back into the reference camera's frame
      const Rigid3d start_from_ref = rr.cam_from_ref[ref_]->Inverse();
      for (auto& p : rr.cam_from_ref)
        if (p) p = *p * start_from_ref;
      rr.reference = ref_;
    } else {
      rr.reference = start;
    }
  }
  if (rr.why.empty()) {
    for (int c = 0; c < m_; ++c) {
      if (!rr.how[c].empty()) R_.cameras[c].init = rr.how[c];
      if (!rr.cam_from_ref[c]) R_.cameras[c].init.clear();
    }
    initial_ = rr.cam_from_ref;
    if (rr.reference != ref_) {
      if (opt_.verbose)
        std::fprintf(stderr,
                     "calibrate: reference camera %d could not be registered; cam%d is the "
                     "reference instead\n",
                     ref_, rr.reference);
      ref_ = rr.reference;
      R_.reference_camera = ref_;
      R_.cameras[ref_].init = "reference camera (cam" + std::to_string(opt_.reference_camera) +
                              " could not be registered)";
    }
  } else if (opt_.verbose) {
    std::fprintf(stderr, "calibrate: incremental registration: %s\n", rr.why.c_str());
  }
  if (opt_.verbose)
    for (int c = 0; c < m_; ++c)
      std::fprintf(stderr, "calibrate: cam%d initial pose: %s\n", c,
                   R_.cameras[c].init.empty() ? "none" : R_.cameras[c].init.c_str());
}

void Pipeline::InitialStateStage() {
  BundleState& st = st_;
  st.cameras = ds_.cameras;
  st.reference = ref_;
  st.offsets = ds_.wand.Offsets();
  st.cam_from_ref.assign(m_, Rigid3d());
  st.camera_active.assign(m_, 0);
  st.camera_fixed = held_;
  for (int c = 0; c < m_; ++c) {
    if (initial_[c]) {
      st.cam_from_ref[c] = *initial_[c];
      st.camera_active[c] = 1;
    }
  }
  // Full views of the cameras with a pose, grouped by frame; frames seen
  // whole by one camera wait for the one-view placement.
  for (auto& [f, views] : GroupFullViews(full_views_, m_, nm_)) {
    views.erase(std::remove_if(views.begin(), views.end(),
                               [&](const View& v) { return !st.camera_active[v.camera]; }),
                views.end());
    if (!views.empty()) frames_.emplace_back(f, std::move(views));
  }
  frame_init_.assign(frames_.size(), 0);
  st.frames.resize(frames_.size());
  for (size_t i = 0; i < frames_.size(); ++i) {
    if (full_views_.labels_ambiguous && nm_ == 2) ResolveTwoMarkerLabels(st, &frames_[i].second);
    st.frames[i].frame = frames_[i].first;
    st.frames[i].active = false;
  }
  // The length tolerance widens when the chained poses are rough (a weak
  // pairwise stage): the robust passes then clean up.
  size_t n_multi = 0;
  for (const auto& fr : frames_) n_multi += fr.second.size() >= 2 ? 1 : 0;
  for (double tol : {opt_.init_length_tol, 3 * opt_.init_length_tol, 6 * opt_.init_length_tol}) {
    size_t n_init = 0;
    for (size_t i = 0; i < frames_.size(); ++i) {
      if (!frame_init_[i] && frames_[i].second.size() >= 2)
        frame_init_[i] = InitFrame(st, frames_[i].second, tol, 0.0, 0.0, &st.frames[i]);
      st.frames[i].active = frame_init_[i];
      n_init += frame_init_[i] ? 1 : 0;
    }
    if (opt_.verbose)
      std::fprintf(stderr,
                   "calibrate: %zu of %zu frames seen whole by >= 2 cameras triangulated "
                   "within %.0f %% of the wand length\n",
                   n_init, n_multi, 100 * tol);
    if (n_init >= std::min<size_t>(n_multi, std::max<size_t>(20, n_multi / 3))) break;
  }
  // Observations of the full views (of every frame: frames not yet
  // initialised join after the first pass).
  has_full_.assign(frames_.size(), std::vector<char>(m_, 0));
  for (size_t i = 0; i < frames_.size(); ++i) {
    for (const View& v : frames_[i].second) {
      has_full_[i][v.camera] = 1;
      for (int k = 0; k < nm_; ++k) {
        BundleObservation o;
        o.frame_index = static_cast<int>(i);
        o.camera = v.camera;
        o.marker = k;
        o.uv = v.uv[k];
        st.obs.push_back(o);
      }
    }
  }
  // Unpaired points (points.csv): one 3-parameter block each, after the
  // wand frames; observed as marker 0.
  for (size_t i = 0; i < ds_.points.size();) {
    size_t j = i;
    while (j < ds_.points.size() && ds_.points[j].point == ds_.points[i].point) ++j;
    if (j - i >= 2) {
      WandFrame pf;
      pf.frame = ds_.points[i].point;
      pf.is_point = true;
      pf.active = false;
      st.frames.push_back(pf);
      const int f = static_cast<int>(st.frames.size()) - 1;
      point_obs_.emplace_back();
      for (size_t k = i; k < j; ++k) {
        BundleObservation o;
        o.frame_index = f;
        o.camera = ds_.points[k].camera;
        o.marker = 0;
        o.uv = ds_.points[k].uv;
        point_obs_.back().push_back(static_cast<int>(st.obs.size()));
        st.obs.push_back(o);
      }
    }
    i = j;
  }
  InitPoints(20 * opt_.assumed_sigma_px);
}

void Pipeline::InitPoints(double gate) {
  for (size_t p = 0; p < point_obs_.size(); ++p) {
    const int f = static_cast<int>(frames_.size() + p);
    if (!InitPoint(&st_, f, point_obs_[p], gate)) st_.frames[f].active = false;
  }
}

// Frames not in the problem (held out of the first pass, failed before, or
// seen by a camera registered since), triangulated with the current poses,
// gated by their own predicted length uncertainty; frames seen whole by
// one camera placed from it and the others' blobs; points again.
void Pipeline::ReinitFrames(const std::vector<char>& held_frames) {
  BundleState& st = st_;
  const double sigma = sigma_;
  const double gate = std::max(opt_.partial_gate_px, opt_.partial_gate_sigmas * sigma);
  std::vector<std::vector<Eigen::Vector2d>> others(m_);
  std::vector<char> has_partial(st.frames.size(), 0);
  for (const BundleObservation& o : st.obs)
    if (o.partial) has_partial[o.frame_index] = 1;
  for (size_t i = 0; i < frames_.size(); ++i) {
    if (frame_init_[i] && !held_frames[i] && st.frames[i].active) continue;
    std::vector<View> views;
    for (const View& v : frames_[i].second)
      if (st.camera_active[v.camera]) views.push_back(v);
    if (views.size() >= 2) {
      if (full_views_.labels_ambiguous && nm_ == 2) {
        // the observations follow the labels resolved with the current poses
        ResolveTwoMarkerLabels(st, &views);
        for (BundleObservation& o : st.obs) {
          if (o.frame_index != static_cast<int>(i) || o.partial) continue;
          for (const View& v : views)
            if (v.camera == o.camera) o.uv = v.uv[o.marker];
        }
      }
      frame_init_[i] = InitFrame(st, views, opt_.init_length_tol, std::max(sigma, 0.05),
                                 opt_.length_chi2, &st.frames[i]);
    } else if (views.size() == 1 && opt_.use_partial) {
      for (int c = 0; c < m_; ++c) {
        others[c].clear();
        if (c == views[0].camera) continue;
        const auto [b, e] = blob_index_.Find(frames_[i].first, c);
        for (size_t k = b; k < e; ++k) others[c].push_back(blob_index_[k].uv);
      }
      std::vector<BundleObservation> labels;
      frame_init_[i] =
          InitFrameOneView(st, views[0], others.data(), gate, sigma, &st.frames[i], &labels);
      if (frame_init_[i]) {
        // the blobs the hypothesis test labelled, unless labelled before
        for (BundleObservation& o : labels) {
          o.frame_index = static_cast<int>(i);
          if (!has_partial[i]) st.obs.push_back(o);
        }
      }
    } else {
      frame_init_[i] = 0;
    }
    st.frames[i].active = frame_init_[i];
  }
  InitPoints(std::max(3.0 * opt_.outlier_sigmas * sigma, 3 * opt_.outlier_floor_px));
  // the blobs of cameras that see these frames in part
  if (opt_.use_partial) {
    const int added = LabelPartialViews(blob_index_, has_full_, gate, &st);
    if (opt_.verbose)
      std::fprintf(stderr, "calibrate: %d partial observations labelled (gate %.2f px)\n", added,
                   gate);
  }
}

void Pipeline::RobustStage() {
  BundleState& st = st_;
  // The robust loss's scale from the data: the residuals at the start.
  sigma_ = InitialSigma(st);
  for (int pass = 0; pass < std::max(1, opt_.robust_passes); ++pass) {
    UpdateActivity(opt_, &st);
    if (st.NumActiveFrames() == 0) break;
    // The first pass only needs good poses (for the outlier test and the
    // partial views): it runs on an evenly spread subset of the frames; the
    // others are triangulated again afterwards with the refined poses.
    std::vector<char> held_frames(st.frames.size(), 0);
    if (pass == 0 && opt_.robust_max_frames > 0 && st.NumActiveFrames() > opt_.robust_max_frames) {
      const int n = st.NumActiveFrames();
      int k = 0;
      for (size_t i = 0; i < st.frames.size(); ++i) {
        if (!st.frames[i].active) continue;
        // keep frame k when floor(k * max / n) increases
        const bool keep = (static_cast<int64_t>(k + 1) * opt_.robust_max_frames / n) !=
                          (static_cast<int64_t>(k) * opt_.robust_max_frames / n);
        if (!keep) {
          held_frames[i] = 1;
          st.frames[i].active = false;
        }
        ++k;
      }
    }
    BundleSummary bs;
    if (!SolveRobust(opt_, sigma_, &st, &bs)) {
      R_.why = bs.why;
      break;
    }
    if (opt_.verbose)
      std::fprintf(stderr, "calibrate: robust pass %d: %s\n", pass + 1, bs.report.c_str());
    sigma_ = RejectOutliers(opt_, &st);
    if (pass == 0) ReinitFrames(held_frames);
    sigma_ = RejectOutliers(opt_, &st);
    char name[32];
    std::snprintf(name, sizeof(name), "robust BA pass %d", pass + 1);
    timer_->Done(name);
  }
}

void Pipeline::ResectionStage() {
  if (st_.NumActiveFrames() == 0) return;
  std::vector<char> reachable(m_, 0);
  for (int c = 0; c < m_; ++c) reachable[c] = initial_[c].has_value();
  const int fixed = ResectLostCameras(opt_, sigma_, reachable, &st_);
  if (fixed == 0) return;
  if (opt_.verbose)
    std::fprintf(stderr, "calibrate: %d camera(s) re-initialised by resection\n", fixed);
  UpdateActivity(opt_, &st_);
  BundleSummary bs;
  if (SolveRobust(opt_, sigma_, &st_, &bs)) sigma_ = RejectOutliers(opt_, &st_);
  timer_->Done("resection");
}

void Pipeline::RecoveryStage() {
  if (!opt_.register_incrementally || st_.NumActiveFrames() == 0) return;
  if (RecoverCameras(opt_, full_views_, ds_, initial_, sigma_, &st_, &R_) == 0) return;
  ReinitFrames(std::vector<char>(frames_.size(), 0));
  sigma_ = RejectOutliers(opt_, &st_);
  UpdateActivity(opt_, &st_);
  BundleSummary bs;
  if (SolveRobust(opt_, sigma_, &st_, &bs)) sigma_ = RejectOutliers(opt_, &st_);
  UpdateActivity(opt_, &st_);
  timer_->Done("recovery");
}

BundleOptions Pipeline::FinalOptions() const {
  BundleOptions fo;
  fo.loss = LossKind::kSquared;
  fo.refine_intrinsics = opt_.refine_intrinsics;
  fo.prior_sigma_px = std::max(sigma_, 0.05);
  fo.max_iterations = opt_.final_max_iterations;
  fo.function_tolerance = fo.gradient_tolerance = fo.parameter_tolerance = opt_.final_tolerance;
  fo.num_threads = opt_.num_threads;
  fo.ceres_solver = opt_.ceres_solver;
  fo.use_ceres = opt_.ceres_ba;
  fo.verbose = opt_.verbose;
  return fo;
}

void Pipeline::FinalStage() {
  BundleState& st = st_;
  if (!(st.NumActiveFrames() > 0 && st.NumActiveCameras() >= 2)) return;
  const BundleOptions fo = FinalOptions();
  BundleSummary bs;
  final_ok_ = SolveChecked(fo, &st, &bs);
  // Outliers once more at the solution; when the inlier set changes the
  // final pass runs again on the new set.
  if (final_ok_) {
    std::vector<char> before(st.obs.size());
    for (size_t i = 0; i < st.obs.size(); ++i) before[i] = st.obs[i].inlier;
    RejectOutliers(opt_, &st);
    bool changed = false;
    for (size_t i = 0; i < st.obs.size() && !changed; ++i)
      changed = before[i] != static_cast<char>(st.obs[i].inlier);
    if (changed) {
      UpdateActivity(opt_, &st);
      final_ok_ = SolveChecked(fo, &st, &bs);
    }
  }
  if (!final_ok_) R_.why = bs.why;
  if (opt_.verbose) std::fprintf(stderr, "calibrate: final pass: %s\n", bs.report.c_str());
}

void Pipeline::CovarianceStage() {
  if (!final_ok_ || !opt_.compute_covariance) return;
  std::string why;
  have_cov_ = ComputeCameraCovariance(st_, opt_.refine_intrinsics, -1.0, &cov_, &why);
  if (!have_cov_ && opt_.verbose) std::fprintf(stderr, "calibrate: %s\n", why.c_str());
  if (have_cov_) R_.sigma_px = std::sqrt(cov_.sigma2);
}

void Pipeline::CameraStatusStage() {
  rs_ = ComputeReprojection(st_);
  for (int c = 0; c < m_; ++c) {
    CameraCalibration& cc = R_.cameras[c];
    cc.camera = st_.cameras[c];
    cc.observations = rs_.count[c];
    cc.partial_observations = rs_.partial[c];
    cc.rms_px = rs_.per_camera[c];
    if (!initial_[c]) {
      cc.reason =
          "not connected to the reference camera " + std::to_string(ref_) + " in the vision graph";
      if (!components_text_.empty()) cc.reason += " (components " + components_text_ + ")";
      if (opt_.register_incrementally) cc.reason += ", and not registered by resection";
    } else if (!final_ok_) {
      cc.reason = R_.why.empty() ? "bundle adjustment failed" : R_.why;
      if (st_.NumActiveCameras() < 2) cc.reason = "no other camera is connected to it";
    } else if (!st_.camera_active[c]) {
      cc.reason = "too few observations (" + std::to_string(rs_.count[c]) + ", need " +
                  std::to_string(opt_.min_camera_observations) + ")";
    } else {
      cc.calibrated = true;
    }
  }
  // What to do about each camera left out: whom it shares whole-wand frames
  // with, and where to wave.
  for (int c = 0; c < m_; ++c)
    if (!R_.cameras[c].calibrated) R_.cameras[c].reason += LeftOutAdvice(R_, c, nm_);
  // Reasons for cameras with no full-wand frames at all are more telling.
  std::vector<int> full_frames(m_, 0);
  for (const MarkerObservation& o : full_views_.obs)
    if (o.marker == 0 && o.camera >= 0 && o.camera < m_) ++full_frames[o.camera];
  for (int c = 0; c < m_; ++c) {
    if (!R_.cameras[c].calibrated && c != ref_ && full_frames[c] == 0)
      R_.cameras[c].reason += "; the whole wand was never identified in it";
  }
}

void Pipeline::WorldFrameStage() {
  calibrated_.assign(m_, 0);
  for (int c = 0; c < m_; ++c) calibrated_[c] = R_.cameras[c].calibrated;
  R_.ref_from_world = Rigid3d();
  R_.world_frame = "reference_camera";
  if (final_ok_ && ds_.has_triangle) tri_obs_ = IdentifyTriangle(ds_, opt_.wand_id, nullptr);
  if (opt_.from) {
    // kept: the given calibration's world frame, through the gauge camera
    R_.ref_from_world = opt_.from->cameras[ref_].cam_from_world;
    R_.world_frame = opt_.from->world_frame;
  } else if (final_ok_ && ds_.has_triangle) {
    const WorldFrameResult wf =
        SolveWorldFrame(st_.cameras, st_.cam_from_ref, calibrated_, tri_obs_, ds_.triangle);
    if (wf.ok) {
      R_.ref_from_world = wf.ref_from_world;
      R_.world_frame = "triangle";
      R_.triangle_rms_px = wf.rms_px;
    } else if (opt_.verbose) {
      std::fprintf(stderr, "calibrate: world frame: %s; using the reference camera's\n",
                   wf.why.c_str());
    }
  }
  for (int c = 0; c < m_; ++c)
    R_.cameras[c].cam_from_world = st_.cam_from_ref[c] * R_.ref_from_world;
}

void Pipeline::MetricsStage() {
  const BundleState& st = st_;
  R_.reprojection_rms = rs_.rms;
  R_.reprojection_rms_coord = rs_.rms / std::sqrt(2.0);
  R_.wand_length_rms = WandLengthRms(st, ds_.wand.Length(), &R_.wand_length_frames);
  if (R_.world_frame == "triangle" && !tri_obs_.empty()) {
    std::vector<Rigid3d> cfw(m_);
    for (int c = 0; c < m_; ++c) cfw[c] = R_.cameras[c].cam_from_world;
    R_.triangle_errors = TriangleErrors(st.cameras, cfw, calibrated_, tri_obs_, ds_.triangle);
    R_.triangle_names = ds_.triangle.names;
  }
  if (have_cov_) {
    const Eigen::Matrix3d Rw = R_.ref_from_world.R().transpose();  // world_from_ref rotation
    for (int c = 0; c < m_; ++c) {
      const Eigen::Matrix3d C = Rw * cov_.center_cov[c] * Rw.transpose();
      R_.cameras[c].position_std = C.diagonal().cwiseMax(0).cwiseSqrt();
    }
  }
  R_.num_wand_frames = st.NumActiveFrames();
  R_.num_points = st.NumActivePoints();
  R_.num_observations = rs_.total;
  for (int c = 0; c < m_; ++c) R_.num_partial_observations += rs_.partial[c];
  R_.num_residuals = 2 * rs_.total;
  int free_poses = 0;
  for (int c = 0; c < m_; ++c) free_poses += st.camera_active[c] && !st.PoseFixed(c) ? 1 : 0;
  R_.num_parameters = 6 * free_poses + 5 * st.NumActiveFrames() + 3 * st.NumActivePoints();
  if (opt_.refine_intrinsics) {
    for (int c = 0; c < m_; ++c)
      if (st.camera_active[c])
        R_.num_parameters += NumFreeIntrinsics(opt_.refine_intrinsics,
                                               static_cast<int>(st.cameras[c].params.size()));
  }
  // Outliers: observations of used frames and cameras left out.
  std::vector<std::pair<int64_t, int>> out;
  for (const BundleObservation& o : st.obs) {
    if (o.inlier || o.partial || st.frames[o.frame_index].is_point) continue;
    if (!st.camera_active[o.camera]) continue;
    out.emplace_back(st.frames[o.frame_index].frame, o.camera);
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  R_.outliers = std::move(out);
}

void Pipeline::VerdictStage() {
  R_.state = std::move(st_);
  JudgeCalibration(ds_, pairs_, &R_);
  int n_cal = 0;
  for (const auto& c : R_.cameras) n_cal += c.calibrated ? 1 : 0;
  R_.all_calibrated = n_cal == m_;
  R_.usable = final_ok_ && n_cal >= 2;
  if (!R_.usable && R_.why.empty()) {
    R_.why = n_cal < 2 ? "fewer than 2 cameras calibrated" : "bundle adjustment failed";
    if (!components_text_.empty()) R_.why += "; vision graph components " + components_text_;
  }
}

}  // namespace

bool CalibrateFromPairs(const Dataset& ds, const WandObservations& full_views,
                        const std::vector<PairCalibration>& pairs, const CalibrateOptions& opt,
                        CalibrationResult* result, std::string* error) {
  Pipeline pipeline(ds, full_views, pairs, opt, result);
  return pipeline.Run(error);
}

bool Calibrate(const Dataset& ds, const CalibrateOptions& opt, CalibrationResult* result,
               std::string* error) {
  *result = CalibrationResult();
  StageTimer timer(result, opt);
  // ---- 1. wand identification ----
  double id_sigma = 0;
  const WandObservations views =
      IdentifyWandForNoise(ds, opt.wand_id, &result->wand_id_stats, &id_sigma);
  if (opt.verbose)
    std::fprintf(stderr,
                 "calibrate: %lld of %lld camera-frames with the whole wand identified "
                 "(centroid noise %.2f px%s)\n",
                 static_cast<long long>(result->wand_id_stats.identified),
                 static_cast<long long>(result->wand_id_stats.camera_frames), id_sigma,
                 id_sigma > kWandIdDesignSigmaPx ? ": tolerances widened" : "");
  timer.Done("wand identification");
  // ---- 2. pairwise calibration ----
  std::vector<PairCalibration> pairs;
  if (opt.from) {
    // the given poses start the bundle adjustment: no pairwise stage
    return CalibrateFromPairs(ds, views, pairs, opt, result, error);
  }
  if (!opt.fallback_pairwise) {
    PairwiseOptions pw;
    pw.min_common_frames = opt.pair_min_common_frames;
    pw.seed = opt.seed;
    pw.num_threads = opt.num_threads;
    // A long pairwise stage says how far it is every 2 s once the run is over
    // 2 s, with the time left at its pace so far.
    Clock::time_point last_line{};
    if (timer.progress())
      pw.on_pair_done = [&timer, &last_line](int done, int total) {
        const auto now = Clock::now();
        if (done >= total || timer.RunSeconds() < 2.0 || now - last_line < std::chrono::seconds(2))
          return;
        last_line = now;
        const double s = timer.StageSeconds();
        std::fprintf(stderr, "calibrate: pairwise %d of %d pairs (%.1f s, about %.0f s left)\n",
                     done, total, s, s / done * (total - done));
      };
    pairs = CalibrateAllPairs(ds.cameras, views, ds.wand, pw);
  }
  {
    // The minimal stage of pair_init.h for every pair the full stage did not
    // calibrate (or for all of them when it is absent or not wanted).
    PairInitOptions po;
    po.min_common_frames = opt.pair_min_common_frames;
    po.seed = opt.seed;
    // (Pairs the partner limit skipped are not failures: not retried.)
    for (const PairCalibration& p : pairs)
      if (!p.ok && !IsSkippedPair(p))
        po.only.emplace_back(std::min(p.cam_a, p.cam_b), std::max(p.cam_a, p.cam_b));
    if (pairs.empty() || !po.only.empty()) {
      const std::vector<PairCalibration> extra = InitialPairs(ds, views, po);
      if (pairs.empty()) {
        pairs = extra;
      } else {
        for (const PairCalibration& e : extra) {
          if (!e.ok) continue;
          for (PairCalibration& p : pairs)
            if (!p.ok && std::min(p.cam_a, p.cam_b) == e.cam_a &&
                std::max(p.cam_a, p.cam_b) == e.cam_b)
              p = e;
        }
      }
    }
  }
  if (opt.verbose) {
    for (const PairCalibration& p : pairs)
      std::fprintf(stderr, "calibrate: pair %d-%d: %s, %d common frames, %d used, rms %.3f px %s\n",
                   p.cam_a, p.cam_b, p.ok ? "ok" : "failed", p.num_common_frames, p.num_used_frames,
                   p.rms_px, p.why.c_str());
  }
  timer.Done("pairwise");
  return CalibrateFromPairs(ds, views, pairs, opt, result, error);
}

}  // namespace vsn
