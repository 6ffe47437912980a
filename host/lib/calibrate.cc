#include "host/lib/calibrate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "host/lib/metrics.h"
#include "host/lib/pair_init.h"
#if __has_include("host/lib/pairwise.h")
#include "host/lib/pairwise.h"
#define VSN_HAVE_PAIRWISE 1
#endif
#include "host/lib/world_frame.h"

namespace vsn {

namespace {

using Clock = std::chrono::steady_clock;

class StageTimer {
 public:
  StageTimer(CalibrationResult* result, bool verbose) : result_(result), verbose_(verbose) {}
  void Done(const char* stage) {
    const auto now = Clock::now();
    const double s = std::chrono::duration<double>(now - last_).count();
    result_->stage_seconds.emplace_back(stage, s);
    if (verbose_) std::fprintf(stderr, "calibrate: %-28s %8.3f s\n", stage, s);
    last_ = now;
  }

 private:
  CalibrationResult* result_;
  bool verbose_;
  Clock::time_point last_ = Clock::now();
};

// The blobs of one camera-frame in a dataset sorted by (frame, camera).
class BlobIndex {
 public:
  explicit BlobIndex(const std::vector<BlobObservation>& blobs) : blobs_(blobs) {
    size_t i = 0;
    while (i < blobs.size()) {
      size_t j = i;
      while (j < blobs.size() && blobs[j].frame == blobs[i].frame &&
             blobs[j].camera == blobs[i].camera)
        ++j;
      keys_.push_back({blobs[i].frame, blobs[i].camera});
      ranges_.push_back({i, j});
      i = j;
    }
  }
  // [begin, end) into the blobs; empty when none.
  std::pair<size_t, size_t> Find(int64_t frame, int camera) const {
    const std::pair<int64_t, int> key(frame, camera);
    auto it = std::lower_bound(keys_.begin(), keys_.end(), key);
    if (it == keys_.end() || *it != key) return {0, 0};
    return ranges_[it - keys_.begin()];
  }
  const BlobObservation& operator[](size_t i) const { return blobs_[i]; }

 private:
  const std::vector<BlobObservation>& blobs_;
  std::vector<std::pair<int64_t, int>> keys_;
  std::vector<std::pair<size_t, size_t>> ranges_;
};

// One camera's full view of the wand in a frame.
struct View {
  int camera;
  std::vector<Eigen::Vector2d> uv;  // per marker
};

// Per-coordinate sigma from the median squared 2-D error (chi-square with 2
// degrees of freedom: median = 2 ln 2 sigma^2), robust to outliers.
double RobustSigma(std::vector<double> d2) {
  if (d2.empty()) return 0;
  const size_t mid = d2.size() / 2;
  std::nth_element(d2.begin(), d2.begin() + mid, d2.end());
  return std::sqrt(d2[mid] / (2 * std::log(2.0)));
}

// Fits a wand frame (point of A, unit direction) to triangulated markers.
bool FitWand(const std::vector<Eigen::Vector3d>& X, const std::vector<double>& offsets,
             WandFrame* frame) {
  const int nm = static_cast<int>(X.size());
  Eigen::Vector3d d = X[nm - 1] - X[0];
  if (!(d.norm() > 0)) return false;
  d.normalize();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (int k = 0; k < nm; ++k) p += X[k] - offsets[k] * d;
  frame->point = p / nm;
  frame->dir = d;
  return true;
}

// Triangulates the markers of a frame from its full views (linear, on
// bearings) with the current poses; false when a marker fails or the length
// is off by more than `length_tol`.
bool InitFrame(const BundleState& st, const std::vector<View>& views, double length_tol,
               WandFrame* frame) {
  const int nm = static_cast<int>(st.offsets.size());
  std::vector<Eigen::Vector3d> X(nm);
  for (int k = 0; k < nm; ++k) {
    std::vector<const Camera*> cams;
    std::vector<Rigid3d> poses;
    std::vector<Eigen::Vector2d> uv;
    for (const View& v : views) {
      cams.push_back(&st.cameras[v.camera]);
      poses.push_back(st.cam_from_ref[v.camera]);
      uv.push_back(v.uv[k]);
    }
    if (!TriangulatePoint(cams, poses, uv, &X[k], 0)) return false;
  }
  const double L = st.offsets.back();
  if (std::abs((X[nm - 1] - X[0]).norm() - L) > length_tol * L) return false;
  if (!FitWand(X, st.offsets, frame)) return false;
  // In front of every camera that sees it.
  for (const View& v : views) {
    for (int k = 0; k < nm; ++k) {
      const Eigen::Vector3d marker = frame->point + st.offsets[k] * frame->dir;
      if (!((st.cam_from_ref[v.camera] * marker).z() > 0)) return false;
    }
  }
  return true;
}

// 2-marker wand: the blob order of each view is arbitrary; swap the views'
// labels to agree with the first view (the assignment with the smaller
// two-view reprojection error).
void ResolveTwoMarkerLabels(const BundleState& st, std::vector<View>* views) {
  if (views->size() < 2) return;
  const View& v0 = (*views)[0];
  for (size_t j = 1; j < views->size(); ++j) {
    View& vj = (*views)[j];
    double cost[2] = {0, 0};
    for (int swap = 0; swap < 2; ++swap) {
      for (int k = 0; k < 2; ++k) {
        const Eigen::Vector2d uvj = vj.uv[swap ? 1 - k : k];
        Eigen::Vector3d X;
        const std::vector<const Camera*> cams = {&st.cameras[v0.camera], &st.cameras[vj.camera]};
        if (!TriangulatePoint(cams, {st.cam_from_ref[v0.camera], st.cam_from_ref[vj.camera]},
                              {v0.uv[k], uvj}, &X, 0)) {
          cost[swap] += 1e12;
          continue;
        }
        const auto p0 = Project(*cams[0], st.cam_from_ref[v0.camera], X);
        const auto pj = Project(*cams[1], st.cam_from_ref[vj.camera], X);
        if (!p0 || !pj) {
          cost[swap] += 1e12;
          continue;
        }
        cost[swap] += (*p0 - v0.uv[k]).squaredNorm() + (*pj - uvj).squaredNorm();
      }
    }
    if (cost[1] < cost[0]) std::swap(vj.uv[0], vj.uv[1]);
  }
}

// Classifies every observation as inlier/outlier by its current 2-D error;
// returns the per-coordinate sigma estimated from the inliers' median.
double RejectOutliers(const CalibrateOptions& opt, BundleState* st) {
  std::vector<double> d2(st->obs.size(), -1);
  std::vector<double> active;
  for (size_t i = 0; i < st->obs.size(); ++i) {
    const BundleObservation& o = st->obs[i];
    if (!st->camera_active[o.camera] || !st->frames[o.frame_index].active) continue;
    const auto p = Predict(*st, o);
    d2[i] = p ? (*p - o.uv).squaredNorm() : 1e30;
    active.push_back(d2[i]);
  }
  const double sigma = RobustSigma(active);
  const double thr = std::max(opt.outlier_sigmas * sigma, opt.outlier_floor_px);
  for (size_t i = 0; i < st->obs.size(); ++i) {
    if (d2[i] >= 0) st->obs[i].inlier = d2[i] < thr * thr;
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
      if (st->frames[f].active) st->frames[f].active = two_cams[f] && n_obs[f] >= nm + 1;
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

// Labels the blobs of cameras without a full view in an active frame by
// projecting the frame's markers: a blob within `gate` px of exactly one
// projected marker, nothing else near, becomes an observation of it.
int LabelPartialViews(const BlobIndex& blobs, const std::vector<std::vector<char>>& has_full,
                      double gate, BundleState* st) {
  const int nm = static_cast<int>(st->offsets.size());
  const int m = static_cast<int>(st->cameras.size());
  int added = 0;
  std::vector<BundleObservation> extra;
  for (size_t f = 0; f < st->frames.size(); ++f) {
    if (!st->frames[f].active) continue;
    for (int c = 0; c < m; ++c) {
      if (!st->camera_active[c] || has_full[f][c]) continue;
      const auto [b, e] = blobs.Find(st->frames[f].frame, c);
      if (b == e) continue;
      std::vector<Eigen::Vector2d> proj(nm);
      std::vector<char> ok(nm, 0);
      for (int k = 0; k < nm; ++k) {
        const auto p = Project(st->cameras[c], st->cam_from_ref[c], st->Marker(f, k));
        if (p && st->cameras[c].InImage(*p)) {
          proj[k] = *p;
          ok[k] = 1;
        }
      }
      for (int k = 0; k < nm; ++k) {
        if (!ok[k]) continue;
        // Another marker projecting near: a merged blob would be ambiguous.
        bool crowded = false;
        for (int l = 0; l < nm; ++l)
          if (l != k && ok[l] && (proj[l] - proj[k]).norm() < 3 * gate) crowded = true;
        if (crowded) continue;
        size_t best = e;
        double d1 = 1e300, d2 = 1e300;
        for (size_t i = b; i < e; ++i) {
          const double d = (blobs[i].uv - proj[k]).norm();
          if (d < d1) {
            d2 = d1;
            d1 = d;
            best = i;
          } else if (d < d2) {
            d2 = d;
          }
        }
        if (best == e || d1 >= gate || d2 < 2 * gate) continue;
        BundleObservation o;
        o.frame_index = static_cast<int>(f);
        o.camera = c;
        o.marker = k;
        o.uv = blobs[best].uv;
        o.partial = true;
        extra.push_back(o);
        ++added;
      }
    }
  }
  st->obs.insert(st->obs.end(), extra.begin(), extra.end());
  return added;
}

// Cameras that the robust pass could not reconcile (typically a wrong
// pairwise pose chained in): most of their observations came out as
// outliers. They are re-initialised by resection, PnP RANSAC on the wand
// markers that the other cameras determine; returns how many.
int Resection(const CalibrateOptions& opt, double sigma, const std::vector<char>& reachable,
              BundleState* st) {
  const int m = static_cast<int>(st->cameras.size());
  std::vector<int> n_all(m, 0), n_in(m, 0);
  for (const BundleObservation& o : st->obs) {
    if (o.partial || !st->frames[o.frame_index].active) continue;
    ++n_all[o.camera];
    if (o.inlier && st->camera_active[o.camera]) ++n_in[o.camera];
  }
  int fixed = 0;
  for (int c = 0; c < m; ++c) {
    if (c == st->reference || !reachable[c] || n_all[c] < opt.min_camera_observations) continue;
    if (n_in[c] >= 0.5 * n_all[c]) continue;
    std::vector<cv::Point3d> obj;
    std::vector<cv::Point2d> img;
    std::vector<int> which;
    for (size_t i = 0; i < st->obs.size(); ++i) {
      const BundleObservation& o = st->obs[i];
      if (o.camera != c || o.partial || !st->frames[o.frame_index].active) continue;
      const auto ray = st->cameras[c].CamFromImg(o.uv);
      if (!ray || !(ray->z() > 0.05)) continue;
      const Eigen::Vector3d X = st->Marker(o.frame_index, o.marker);
      obj.emplace_back(X.x(), X.y(), X.z());
      img.emplace_back(ray->x() / ray->z(), ray->y() / ray->z());
      which.push_back(static_cast<int>(i));
    }
    if (obj.size() < 12) continue;
    cv::Mat rvec, tvec, inliers;
    const double thr = 4 * std::max(sigma, 0.5) / st->cameras[c].MeanFocal();
    if (!cv::solvePnPRansac(obj, img, cv::Mat::eye(3, 3, CV_64F), cv::noArray(), rvec, tvec, false,
                            500, thr, 0.999, inliers, cv::SOLVEPNP_EPNP) ||
        inliers.rows < opt.min_camera_observations)
      continue;
    cv::Mat Rm;
    cv::Rodrigues(rvec, Rm);
    Eigen::Matrix3d R;
    Eigen::Vector3d t;
    for (int i = 0; i < 3; ++i) {
      t[i] = tvec.at<double>(i);
      for (int j = 0; j < 3; ++j) R(i, j) = Rm.at<double>(i, j);
    }
    st->cam_from_ref[c] = Rigid3d(R, t);
    st->camera_active[c] = 1;
    for (int i : which) st->obs[i].inlier = true;
    ++fixed;
  }
  return fixed;
}

BundleOptions RobustOptions(const CalibrateOptions& opt, double sigma) {
  BundleOptions b;
  b.loss = opt.robust_loss;
  b.loss_scale_px = std::max(opt.robust_scale_px, 2 * sigma);
  b.max_iterations = opt.robust_max_iterations;
  b.function_tolerance = b.gradient_tolerance = b.parameter_tolerance = opt.robust_tolerance;
  b.num_threads = opt.num_threads;
  b.sparse_schur = opt.sparse_schur;
  b.use_ceres = opt.ceres_ba;
  b.verbose = opt.verbose;
  return b;
}

}  // namespace

bool CalibrateFromPairs(const Dataset& ds, const WandObservations& full_views,
                        const std::vector<PairCalibration>& pairs, const CalibrateOptions& opt,
                        CalibrationResult* result, std::string* error) {
  const int m = static_cast<int>(ds.cameras.size());
  const int nm = ds.wand.markers;
  CalibrationResult& R = *result;
  const auto stages_before = R.stage_seconds;
  const WandIdStats id_stats = R.wand_id_stats;
  R = CalibrationResult();
  R.stage_seconds = stages_before;
  R.wand_id_stats = id_stats;
  R.num_cameras = m;
  R.reference_camera = opt.reference_camera;
  R.cameras.resize(m);
  for (int c = 0; c < m; ++c) R.cameras[c].camera = ds.cameras[c];
  if (opt.reference_camera < 0 || opt.reference_camera >= m) {
    if (error)
      *error = "reference camera " + std::to_string(opt.reference_camera) + " is not in 0.." +
               std::to_string(m - 1);
    return false;
  }
  StageTimer timer(&R, opt.verbose);
  const int ref = opt.reference_camera;

  // ---- 3. vision graph, Dijkstra, chained poses ----
  const VisionGraph graph = BuildVisionGraph(m, pairs, opt.graph);
  const ShortestPaths paths = Dijkstra(graph, ref);
  const auto chained = ChainPoses(graph, paths);
  R.components = ConnectedComponents(graph);
  R.pairwise_rms = Eigen::MatrixXd::Constant(m, m, -1.0);
  R.common_frames = graph.common_frames;
  R.pair_why = graph.why_no_edge;
  for (int a = 0; a < m; ++a)
    for (int b = 0; b < m; ++b)
      if (graph.HasEdge(a, b)) R.pairwise_rms(a, b) = graph.weight(a, b);
  std::string components_text;
  if (R.components.size() > 1) components_text = DescribeComponents(R.components);
  for (int c = 0; c < m; ++c) {
    R.cameras[c].dijkstra_parent = paths.parent[c];
    R.cameras[c].dijkstra_distance = paths.Reachable(c) ? paths.distance[c] : -1;
  }
  timer.Done("vision graph");

  // ---- 4. the BA state: chained poses, triangulated wand frames ----
  BundleState st;
  st.cameras = ds.cameras;
  st.reference = ref;
  st.offsets = ds.wand.Offsets();
  st.cam_from_ref.assign(m, Rigid3d());
  st.camera_active.assign(m, 0);
  for (int c = 0; c < m; ++c) {
    if (chained[c]) {
      st.cam_from_ref[c] = *chained[c];
      st.camera_active[c] = 1;
    }
  }
  // Full views grouped by frame.
  std::vector<std::pair<int64_t, std::vector<View>>> frames;
  {
    const auto& obs = full_views.obs;
    size_t i = 0;
    while (i < obs.size()) {
      const int64_t f = obs[i].frame;
      std::vector<View> views;
      while (i < obs.size() && obs[i].frame == f) {
        const int c = obs[i].camera;
        View v{c, std::vector<Eigen::Vector2d>(nm)};
        std::vector<char> seen(nm, 0);
        while (i < obs.size() && obs[i].frame == f && obs[i].camera == c) {
          if (obs[i].marker >= 0 && obs[i].marker < nm) {
            v.uv[obs[i].marker] = obs[i].uv;
            seen[obs[i].marker] = 1;
          }
          ++i;
        }
        if (c >= 0 && c < m && st.camera_active[c] &&
            std::all_of(seen.begin(), seen.end(), [](char s) { return s != 0; }))
          views.push_back(std::move(v));
      }
      if (views.size() >= 2) frames.emplace_back(f, std::move(views));
    }
  }
  std::vector<char> frame_init(frames.size(), 0);
  st.frames.resize(frames.size());
  for (size_t i = 0; i < frames.size(); ++i) {
    if (full_views.labels_ambiguous && nm == 2) ResolveTwoMarkerLabels(st, &frames[i].second);
    st.frames[i].frame = frames[i].first;
  }
  // The length tolerance widens when the chained poses are rough (a weak
  // pairwise stage): the robust passes then clean up.
  for (double tol : {opt.init_length_tol, 3 * opt.init_length_tol, 6 * opt.init_length_tol}) {
    size_t n_init = 0;
    for (size_t i = 0; i < frames.size(); ++i) {
      if (!frame_init[i]) frame_init[i] = InitFrame(st, frames[i].second, tol, &st.frames[i]);
      st.frames[i].active = frame_init[i];
      n_init += frame_init[i] ? 1 : 0;
    }
    if (n_init >= std::max<size_t>(20, frames.size() / 3)) break;
  }
  // Observations of the full views (of every frame: frames not yet
  // initialised join after the first pass).
  std::vector<std::vector<char>> has_full(frames.size(), std::vector<char>(m, 0));
  for (size_t i = 0; i < frames.size(); ++i) {
    for (const View& v : frames[i].second) {
      has_full[i][v.camera] = 1;
      for (int k = 0; k < nm; ++k) {
        BundleObservation o;
        o.frame_index = static_cast<int>(i);
        o.camera = v.camera;
        o.marker = k;
        o.uv = v.uv[k];
        st.obs.push_back(o);
      }
    }
  }
  timer.Done("triangulation");

  // ---- 5-6. robust passes, outlier rejection, partial views ----
  const BlobIndex blob_index(ds.blobs);
  double sigma = 0;
  for (int pass = 0; pass < std::max(1, opt.robust_passes); ++pass) {
    UpdateActivity(opt, &st);
    if (st.NumActiveFrames() == 0) break;
    // The first pass only needs good poses (for the outlier test and the
    // partial views): it runs on an evenly spread subset of the frames; the
    // others are triangulated again afterwards with the refined poses.
    std::vector<char> held(st.frames.size(), 0);
    if (pass == 0 && opt.robust_max_frames > 0 && st.NumActiveFrames() > opt.robust_max_frames) {
      const int n = st.NumActiveFrames();
      int k = 0;
      for (size_t i = 0; i < st.frames.size(); ++i) {
        if (!st.frames[i].active) continue;
        // keep frame k when floor(k * max / n) increases
        const bool keep = (static_cast<int64_t>(k + 1) * opt.robust_max_frames / n) !=
                          (static_cast<int64_t>(k) * opt.robust_max_frames / n);
        if (!keep) {
          held[i] = 1;
          st.frames[i].active = false;
        }
        ++k;
      }
    }
    BundleSummary bs;
    if (!SolveBundle(RobustOptions(opt, sigma), &st, &bs)) {
      R.why = bs.why;
      break;
    }
    if (opt.verbose)
      std::fprintf(stderr, "calibrate: robust pass %d: %s\n", pass + 1, bs.report.c_str());
    if (pass == 0) {
      // Held-out frames and frames that failed the first triangulation,
      // triangulated with the refined poses.
      for (size_t i = 0; i < frames.size(); ++i) {
        if (frame_init[i] && !held[i]) continue;
        std::vector<View> views;
        for (const View& v : frames[i].second)
          if (st.camera_active[v.camera]) views.push_back(v);
        frame_init[i] =
            views.size() >= 2 && InitFrame(st, views, opt.init_length_tol, &st.frames[i]);
        st.frames[i].active = frame_init[i];
      }
    }
    sigma = RejectOutliers(opt, &st);
    if (pass == 0 && opt.use_partial) {
      const double gate = std::max(opt.partial_gate_px, opt.partial_gate_sigmas * sigma);
      LabelPartialViews(blob_index, has_full, gate, &st);
      sigma = RejectOutliers(opt, &st);
    }
    char name[32];
    std::snprintf(name, sizeof(name), "robust BA pass %d", pass + 1);
    timer.Done(name);
  }
  // Cameras the robust pass could not reconcile: resection, one more pass.
  if (st.NumActiveFrames() > 0) {
    std::vector<char> reachable(m, 0);
    for (int c = 0; c < m; ++c) reachable[c] = chained[c].has_value();
    const int fixed = Resection(opt, sigma, reachable, &st);
    if (fixed > 0) {
      if (opt.verbose)
        std::fprintf(stderr, "calibrate: %d camera(s) re-initialised by resection\n", fixed);
      UpdateActivity(opt, &st);
      BundleSummary bs;
      if (SolveBundle(RobustOptions(opt, sigma), &st, &bs)) sigma = RejectOutliers(opt, &st);
      timer.Done("resection");
    }
  }
  UpdateActivity(opt, &st);

  // ---- 6-7. the final pass: squared loss on the inliers ----
  bool final_ok = false;
  if (st.NumActiveFrames() > 0 && st.NumActiveCameras() >= 2) {
    BundleOptions fo;
    fo.loss = LossKind::kSquared;
    fo.refine_intrinsics = opt.refine_intrinsics;
    fo.prior_sigma_px = std::max(sigma, 0.05);
    fo.max_iterations = opt.final_max_iterations;
    fo.function_tolerance = fo.gradient_tolerance = fo.parameter_tolerance = opt.final_tolerance;
    fo.num_threads = opt.num_threads;
    fo.sparse_schur = opt.sparse_schur;
    fo.use_ceres = opt.ceres_ba;
    fo.verbose = opt.verbose;
    BundleSummary bs;
    final_ok = SolveBundle(fo, &st, &bs);
    // Outliers once more at the solution; when the inlier set changes the
    // final pass runs again on the new set.
    if (final_ok) {
      std::vector<char> before(st.obs.size());
      for (size_t i = 0; i < st.obs.size(); ++i) before[i] = st.obs[i].inlier;
      RejectOutliers(opt, &st);
      bool changed = false;
      for (size_t i = 0; i < st.obs.size() && !changed; ++i)
        changed = before[i] != static_cast<char>(st.obs[i].inlier);
      if (changed) {
        UpdateActivity(opt, &st);
        final_ok = SolveBundle(fo, &st, &bs);
      }
    }
    if (!final_ok) R.why = bs.why;
    if (opt.verbose) std::fprintf(stderr, "calibrate: final pass: %s\n", bs.report.c_str());
  }
  timer.Done("final BA");

  // ---- 9a. covariance ----
  CameraCovariance cov;
  bool have_cov = false;
  if (final_ok && opt.compute_covariance) {
    std::string why;
    have_cov = ComputeCameraCovariance(st, opt.refine_intrinsics, -1.0, &cov, &why);
    if (!have_cov && opt.verbose) std::fprintf(stderr, "calibrate: %s\n", why.c_str());
    if (have_cov) R.sigma_px = std::sqrt(cov.sigma2);
  }
  timer.Done("covariance");

  // ---- per-camera status ----
  const ReprojectionStats rs = ComputeReprojection(st);
  for (int c = 0; c < m; ++c) {
    CameraCalibration& cc = R.cameras[c];
    cc.camera = st.cameras[c];
    cc.observations = rs.count[c];
    cc.partial_observations = rs.partial[c];
    cc.rms_px = rs.per_camera[c];
    if (!paths.Reachable(c)) {
      cc.reason =
          "not connected to the reference camera " + std::to_string(ref) + " in the vision graph";
      if (!components_text.empty()) cc.reason += " (components " + components_text + ")";
    } else if (!final_ok) {
      cc.reason = R.why.empty() ? "bundle adjustment failed" : R.why;
      if (st.NumActiveCameras() < 2) cc.reason = "no other camera is connected to it";
    } else if (!st.camera_active[c]) {
      cc.reason = "too few observations (" + std::to_string(rs.count[c]) + ", need " +
                  std::to_string(opt.min_camera_observations) + ")";
    } else {
      cc.calibrated = true;
    }
  }
  // Reasons for cameras with no full-wand frames at all are more telling.
  {
    std::vector<int> full_frames(m, 0);
    for (const MarkerObservation& o : full_views.obs)
      if (o.marker == 0 && o.camera >= 0 && o.camera < m) ++full_frames[o.camera];
    for (int c = 0; c < m; ++c) {
      if (!R.cameras[c].calibrated && c != ref && full_frames[c] == 0)
        R.cameras[c].reason += "; the whole wand was never identified in it";
    }
  }
  timer.Done("status");

  // ---- 8. world frame ----
  std::vector<char> calibrated(m, 0);
  for (int c = 0; c < m; ++c) calibrated[c] = R.cameras[c].calibrated;
  R.ref_from_world = Rigid3d();
  R.world_frame = "reference_camera";
  std::vector<MarkerObservation> tri_obs;
  if (final_ok && ds.has_triangle) {
    tri_obs = IdentifyTriangle(ds, opt.wand_id, nullptr);
    const WorldFrameResult wf =
        SolveWorldFrame(st.cameras, st.cam_from_ref, calibrated, tri_obs, ds.triangle);
    if (wf.ok) {
      R.ref_from_world = wf.ref_from_world;
      R.world_frame = "triangle";
      R.triangle_rms_px = wf.rms_px;
    } else if (opt.verbose) {
      std::fprintf(stderr, "calibrate: world frame: %s; using the reference camera's\n",
                   wf.why.c_str());
    }
  }
  for (int c = 0; c < m; ++c) R.cameras[c].cam_from_world = st.cam_from_ref[c] * R.ref_from_world;
  timer.Done("world frame");

  // ---- 9b. metrics ----
  R.reprojection_rms = rs.rms;
  R.reprojection_rms_coord = rs.rms / std::sqrt(2.0);
  R.wand_length_rms = WandLengthRms(st, ds.wand.Length(), &R.wand_length_frames);
  if (R.world_frame == "triangle") {
    std::vector<Rigid3d> cfw(m);
    for (int c = 0; c < m; ++c) cfw[c] = R.cameras[c].cam_from_world;
    R.triangle_errors = TriangleErrors(st.cameras, cfw, calibrated, tri_obs, ds.triangle);
    R.triangle_names = ds.triangle.names;
  }
  if (have_cov) {
    const Eigen::Matrix3d Rw = R.ref_from_world.R().transpose();  // world_from_ref rotation
    for (int c = 0; c < m; ++c) {
      const Eigen::Matrix3d C = Rw * cov.center_cov[c] * Rw.transpose();
      R.cameras[c].position_std = C.diagonal().cwiseMax(0).cwiseSqrt();
    }
  }
  R.num_wand_frames = st.NumActiveFrames();
  R.num_observations = rs.total;
  for (int c = 0; c < m; ++c) R.num_partial_observations += rs.partial[c];
  R.num_residuals = 2 * rs.total;
  R.num_parameters = 6 * (st.NumActiveCameras() - 1) + 5 * st.NumActiveFrames();
  if (opt.refine_intrinsics) {
    for (int c = 0; c < m; ++c)
      if (st.camera_active[c]) R.num_parameters += static_cast<int>(st.cameras[c].params.size());
  }
  // Outliers: observations of used frames and cameras left out.
  {
    std::vector<std::pair<int64_t, int>> out;
    for (const BundleObservation& o : st.obs) {
      if (o.inlier || o.partial) continue;
      if (!st.camera_active[o.camera]) continue;
      out.emplace_back(st.frames[o.frame_index].frame, o.camera);
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    R.outliers = std::move(out);
  }
  timer.Done("metrics");

  int n_cal = 0;
  for (const auto& c : R.cameras) n_cal += c.calibrated ? 1 : 0;
  R.all_calibrated = n_cal == m;
  R.usable = final_ok && n_cal >= 2;
  if (!R.usable && R.why.empty()) {
    R.why = n_cal < 2 ? "fewer than 2 cameras calibrated" : "bundle adjustment failed";
    if (!components_text.empty()) R.why += "; vision graph components " + components_text;
  }
  R.state = std::move(st);
  return true;
}

bool Calibrate(const Dataset& ds, const CalibrateOptions& opt, CalibrationResult* result,
               std::string* error) {
  *result = CalibrationResult();
  StageTimer timer(result, opt.verbose);
  // ---- 1. wand identification ----
  const WandObservations views = IdentifyWand(ds, opt.wand_id, &result->wand_id_stats);
  if (opt.verbose)
    std::fprintf(stderr, "calibrate: %lld of %lld camera-frames with the whole wand identified\n",
                 static_cast<long long>(result->wand_id_stats.identified),
                 static_cast<long long>(result->wand_id_stats.camera_frames));
  timer.Done("wand identification");
  // ---- 2. pairwise calibration ----
  std::vector<PairCalibration> pairs;
#ifdef VSN_HAVE_PAIRWISE
  if (!opt.fallback_pairwise) {
    PairwiseOptions pw;
    pw.min_common_frames = opt.pair_min_common_frames;
    pw.seed = opt.seed;
    pw.num_threads = opt.num_threads;
    pairs = CalibrateAllPairs(ds.cameras, views, ds.wand, pw);
  }
#endif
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
