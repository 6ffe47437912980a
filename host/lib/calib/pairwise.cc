#include "host/lib/calib/pairwise.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>
#include <mutex>
#include <numeric>
#include <optional>
#include <random>
#include <string>
#include <thread>

#include <ceres/ceres.h>
#include <ceres/product_manifold.h>
#include <ceres/rotation.h>

#include "host/lib/estimators/cost_functions.h"
#include "host/lib/estimators/essential.h"
#include "host/lib/estimators/point_selection.h"
#include "host/lib/util/statistics.h"

namespace vsn {

namespace {

// Unconfirmed pairs: the pairwise BA from this many distinct candidate poses.
constexpr int kPairBaCandidates = 3;

// ---- index of full views ------------------------------------------------------

// A camera's full view of a frame: obs.obs[first + k] is marker k. The mean
// pixel of the markers is kept beside it: the k-means++ vectors of every
// common frame are then read from the two sorted lists, not gathered from
// all over obs.obs (cache misses dominated the stage on large datasets).
struct FullView {
  int64_t frame;
  int first;
  Eigen::Vector2d mean_uv;  // px
};

std::vector<std::vector<FullView>> IndexFullViews(const WandObservations& obs, int num_cameras) {
  std::vector<std::vector<FullView>> views(num_cameras);
  const int nm = obs.num_markers;
  ForEachCameraFrame(obs.obs, [&](int64_t frame, int c, size_t first, size_t last) {
    const int i = static_cast<int>(first);
    bool full = static_cast<int>(last - first) == nm;
    for (int k = 0; full && k < nm; ++k) full = obs.obs[i + k].marker == k;
    if (full && c >= 0 && c < num_cameras) {
      Eigen::Vector2d mean = Eigen::Vector2d::Zero();
      for (int k = 0; k < nm; ++k) mean += obs.obs[i + k].uv;
      views[c].push_back({frame, i, mean / nm});
    }
  });
  return views;
}

// fn(i, j) for every frame in both cameras' full views, va[i] and vb[j]
// (merge of the two lists, sorted by frame).
template <typename Fn>
void ForEachCommonFrame(const std::vector<FullView>& va, const std::vector<FullView>& vb, Fn&& fn) {
  for (size_t i = 0, j = 0; i < va.size() && j < vb.size();) {
    if (va[i].frame < vb[j].frame) {
      ++i;
    } else if (vb[j].frame < va[i].frame) {
      ++j;
    } else {
      fn(i, j);
      ++i, ++j;
    }
  }
}

int CountCommonFrames(const std::vector<FullView>& va, const std::vector<FullView>& vb) {
  int n = 0;
  ForEachCommonFrame(va, vb, [&](size_t, size_t) { ++n; });
  return n;
}

// ---- residuals of the pairwise BA (intrinsics constant: short jets) -----------

// Wand block (6): point (3, marker A in camera a's frame) and unit dir (3).
template <typename Model>
struct PairWandResidual {
  PairWandResidual(const std::vector<double>& intrinsics, const Eigen::Vector2d& uv, double offset)
      : uv_(uv), offset_(offset) {
    for (int i = 0; i < Model::kNumParams; ++i) intr_[i] = intrinsics[i];
  }

  template <typename T>
  bool Project(const T* q, const T* t, const T* wand, T* residuals) const {
    T marker[3], p[3], intr[Model::kNumParams], uv[2];
    for (int i = 0; i < 3; ++i) marker[i] = wand[i] + T(offset_) * wand[3 + i];
    if (q) {
      ceres::UnitQuaternionRotatePoint(q, marker, p);
      for (int i = 0; i < 3; ++i) p[i] += t[i];
    } else {
      for (int i = 0; i < 3; ++i) p[i] = marker[i];
    }
    for (int i = 0; i < Model::kNumParams; ++i) intr[i] = T(intr_[i]);
    if (!Model::ImgFromCam(intr, p, uv)) return false;
    residuals[0] = uv[0] - T(uv_.x());
    residuals[1] = uv[1] - T(uv_.y());
    return true;
  }

 protected:
  double intr_[Model::kNumParams];
  Eigen::Vector2d uv_;
  double offset_;
};

// Camera b: pose q (4), t (3), wand (6).
template <typename Model>
struct PairWandResidualB : PairWandResidual<Model> {
  using PairWandResidual<Model>::PairWandResidual;
  template <typename T>
  bool operator()(const T* q, const T* t, const T* wand, T* r) const {
    return this->Project(q, t, wand, r);
  }
  static ceres::CostFunction* Create(const std::vector<double>& intr, const Eigen::Vector2d& uv,
                                     double offset) {
    return new ceres::AutoDiffCostFunction<PairWandResidualB, 2, 4, 3, 6>(
        new PairWandResidualB(intr, uv, offset));
  }
};

// Camera a: the identity pose, wand (6) only.
template <typename Model>
struct PairWandResidualA : PairWandResidual<Model> {
  using PairWandResidual<Model>::PairWandResidual;
  template <typename T>
  bool operator()(const T* wand, T* r) const {
    return this->Project(static_cast<const T*>(nullptr), static_cast<const T*>(nullptr), wand, r);
  }
  static ceres::CostFunction* Create(const std::vector<double>& intr, const Eigen::Vector2d& uv,
                                     double offset) {
    return new ceres::AutoDiffCostFunction<PairWandResidualA, 2, 6>(
        new PairWandResidualA(intr, uv, offset));
  }
};

// One frame of the pair: marker pixels and bearings in both cameras.
struct PairFrame {
  int64_t frame;
  std::vector<Eigen::Vector2d> uv_a, uv_b;
  std::vector<Eigen::Vector3d> x_a, x_b;
  bool swap = false;  // 2-marker wand: b's A/B are a's B/A
  int priority = 0;   // order of preference for the BA subset (k-means++ order), lower first
};

bool CalibratePairIndexed(const std::vector<Camera>& cameras, const WandObservations& obs,
                          const std::vector<FullView>& va, const std::vector<FullView>& vb, int a,
                          int b, const WandSpec& wand, const PairwiseOptions& opt,
                          PairCalibration* out) {
  *out = PairCalibration();
  out->cam_a = a;
  out->cam_b = b;
  const int nm = obs.num_markers;
  const bool ambiguous = obs.labels_ambiguous && nm == 2;
  const Camera& ca = cameras[a];
  const Camera& cb = cameras[b];

  // 1. common full-wand frames
  std::vector<std::pair<int, int>> common;  // (index in va, index in vb)
  ForEachCommonFrame(va, vb, [&](size_t i, size_t j) {
    common.push_back({static_cast<int>(i), static_cast<int>(j)});
  });
  out->num_common_frames = static_cast<int>(common.size());
  if (out->num_common_frames < opt.min_common_frames) {
    out->why = std::to_string(out->num_common_frames) + " common frames (need " +
               std::to_string(opt.min_common_frames) + ")";
    return false;
  }

  // 2. the subset for RANSAC and BA
  std::vector<int> sel;
  std::vector<int> priority;  // per sel entry (filled below)
  if (opt.selection == PairSelection::kAll || opt.max_frames <= 0 ||
      static_cast<int>(common.size()) <= opt.max_frames) {
    sel.resize(common.size());
    for (size_t i = 0; i < common.size(); ++i) sel[i] = static_cast<int>(i);
  } else {
    PointSelectionOptions so;
    so.k = opt.max_frames;
    so.seed = opt.seed;
    so.max_candidates_per_k = opt.kmeans_candidates_per_k;
    if (opt.selection == PairSelection::kRandom) {
      sel = SelectPointsRandom(static_cast<int>(common.size()), so);
    } else {
      std::vector<Eigen::Vector4d> x4(common.size());
      for (size_t i = 0; i < common.size(); ++i)
        x4[i] << va[common[i].first].mean_uv, vb[common[i].second].mean_uv;
      sel = SelectPointsKMeansPP(x4, so);
      // keep the k-means++ order as the BA's preference (the first chosen
      // are the most spread), the frames themselves in index order
      std::vector<std::pair<int, int>> by_index(sel.size());
      for (size_t r = 0; r < sel.size(); ++r) by_index[r] = {sel[r], static_cast<int>(r)};
      std::sort(by_index.begin(), by_index.end());
      priority.resize(sel.size());
      for (size_t r = 0; r < sel.size(); ++r)
        sel[r] = by_index[r].first, priority[r] = by_index[r].second;
    }
  }
  // kAll: every common frame, in the BA too
  const int ba_max_frames = opt.selection == PairSelection::kAll ? 0 : opt.ba_max_frames;
  if (priority.empty() && ba_max_frames > 0 && static_cast<int>(sel.size()) > ba_max_frames) {
    // no k-means++ order: a seeded random preference
    priority.resize(sel.size());
    std::iota(priority.begin(), priority.end(), 0);
    std::shuffle(priority.begin(), priority.end(), std::mt19937_64(opt.seed));
  }

  // 3. bearings and the essential matrix
  std::vector<PairFrame> frames;
  frames.reserve(sel.size());
  for (size_t r = 0; r < sel.size(); ++r) {
    const int s = sel[r];
    PairFrame f;
    f.priority = priority.empty() ? 0 : priority[r];
    const int first_a = va[common[s].first].first, first_b = vb[common[s].second].first;
    f.frame = va[common[s].first].frame;
    bool good = true;
    for (int k = 0; k < nm && good; ++k) {
      const Eigen::Vector2d& ua = obs.obs[first_a + k].uv;
      const Eigen::Vector2d& ub = obs.obs[first_b + k].uv;
      const auto xa = ca.CamFromImg(ua), xb = cb.CamFromImg(ub);
      good = xa && xb;
      if (!good) break;
      f.uv_a.push_back(ua);
      f.uv_b.push_back(ub);
      f.x_a.push_back(*xa);
      f.x_b.push_back(*xb);
    }
    if (good) frames.push_back(std::move(f));
  }
  std::vector<Eigen::Vector3d> xa, xb;
  std::vector<std::pair<int, int>> owner;  // (frame index, hypothesis)
  for (int fi = 0; fi < static_cast<int>(frames.size()); ++fi) {
    const PairFrame& f = frames[fi];
    for (int h = 0; h < (ambiguous ? 2 : 1); ++h) {
      for (int k = 0; k < nm; ++k) {
        xa.push_back(f.x_a[k]);
        xb.push_back(f.x_b[h ? nm - 1 - k : k]);
        owner.push_back({fi, h});
      }
    }
  }
  RansacOptions ro;
  ro.max_error =
      opt.ransac_sigmas * opt.pixel_sigma *
      std::sqrt(1.0 / (ca.MeanFocal() * ca.MeanFocal()) + 1.0 / (cb.MeanFocal() * cb.MeanFocal()));
  ro.max_trials = opt.ransac_max_trials;
  // a frame's correspondences under one labelling are right or wrong
  // together: sampled as blocks (for a 2-marker wand half the labellings
  // are wrong; 8 single correspondences hit the trial cap on every run)
  if (ambiguous) ro.sample_block = nm;

  // One relative pose and what it makes of the frames: kept are the frames
  // (labelling) whose correspondences are all inliers, triangulated in
  // front of both cameras; rel their scaled wand lengths' relative error.
  struct Candidate {
    Rigid3d unit;                                   // b_from_a, |t| = 1
    std::vector<PairFrame> tri;                     // frames kept, triangulated
    std::vector<std::vector<Eigen::Vector3d>> pts;  // their markers (unit baseline)
    std::vector<double> len;                        // their wand lengths (unit baseline)
    double spread = HUGE_VAL;  // median |rel| over the frames kept or rejected (inf); a
                               // 2-marker frame both labellings fit counts for neither
  };
  const std::vector<double> offsets = wand.Offsets();
  const double L = offsets.back();
  std::string rp_why;
  auto evaluate = [&](const RelativePoseResult& rp, Candidate* c) {
    std::vector<int> fits(frames.size() * 2, 0);
    for (size_t i = 0; i < owner.size(); ++i)
      if (rp.inliers[i]) ++fits[2 * owner[i].first + owner[i].second];
    c->unit = rp.b_from_a;
    size_t rejected = 0;  // frames neither labelling fits, or behind a camera
    for (size_t fi = 0; fi < frames.size(); ++fi) {
      const bool h0 = fits[2 * fi] == nm, h1 = ambiguous && fits[2 * fi + 1] == nm;
      rejected += !h0 && !h1;
      if (h0 == h1) continue;  // neither (outlier) or both (the matching is undecided)
      PairFrame f = frames[fi];
      f.swap = h1;
      if (h1) std::swap(f.uv_b[0], f.uv_b[1]), std::swap(f.x_b[0], f.x_b[1]);
      std::vector<Eigen::Vector3d> p(nm);
      bool good = true;
      for (int k = 0; k < nm && good; ++k) {
        double da, db;
        good =
            TriangulateBearings(c->unit, f.x_a[k], f.x_b[k], &p[k], &da, &db) && da > 0 && db > 0;
      }
      if (!good) {
        ++rejected;
        continue;
      }
      c->len.push_back((p[nm - 1] - p[0]).norm());
      c->pts.push_back(std::move(p));
      c->tri.push_back(std::move(f));
    }
    if (c->tri.empty()) return;
    const double scale = L / Median(c->len);
    std::vector<double> rel(c->len.size() + rejected, HUGE_VAL);
    for (size_t i = 0; i < c->len.size(); ++i) rel[i] = std::abs(c->len[i] * scale - L) / L;
    c->spread = Median(rel);
  };
  // The epipolar constraint alone is weak where both cameras see the wand in
  // a narrow cone (a far camera): models tens of degrees off then fit as
  // many bearings as the right one, and the first model whose inlier ratio
  // ends the sampling can be such a one (annex seed 3: pair 6-12 72 deg
  // off). The wand is rigid: of up to ransac_starts seeded runs, the pose
  // whose frames give the most consistent wand lengths (the smallest median
  // relative error over the frames, a frame it rejects counted as
  // infinite) is kept. The runs stop once a second one agrees with the best
  // (rotation within 2 deg, spread within 25 %) and both keep at least 90 %
  // of the frames: a wrong basin can recur, but it rejects a quarter of the
  // frames or more (annex: 55-75 %); a clean pair costs two runs. When no
  // run has found a pose with consistent lengths (median above
  // ransac_good_spread), more seeds are tried: on annex seed 7 with other
  // noise, pair 6-12's first 8 runs all landed in wrong basins (medians
  // 0.69-1.07 or frames lost), the 11th found 0.14, camera 12 then ended
  // 53 mm off instead of 440 mm. A pose that loses a tenth of the frames is
  // not settled either, whatever its median: on annex seed 2 with other
  // noise the best of the first 8 runs was 25 deg off with a median of 0.167
  // keeping 250 of 300 frames (the right pose: 0.05, 286-300), and camera 12
  // ended 9 m off with the verdict "usable". (A 2-marker wand's frames that
  // both labellings fit count for neither, so there the median alone decides.)
  std::vector<Candidate> cands;
  size_t best_i = 0;  // the smallest spread so far
  bool confirmed = false;
  const int starts = std::max(1, opt.ransac_starts);
  const size_t most = (9 * frames.size() + 9) / 10;
  auto more = [&](int start) {
    if (start < starts) return true;
    // no pose with consistent lengths yet (a far pair's RANSAC can land in
    // the wrong basins only): further seeds, up to ransac_max_starts
    const bool settled = !cands.empty() && cands[best_i].spread <= opt.ransac_good_spread &&
                         (ambiguous || cands[best_i].tri.size() >= most);
    return start < opt.ransac_max_starts && !settled;
  };
  for (int start = 0; !confirmed && more(start); ++start) {
    ro.seed = opt.seed + static_cast<uint64_t>(start) * 0x9e3779b97f4a7c15ULL;
    const RelativePoseResult rp = EstimateRelativePose(xa, xb, ro);
    if (!rp.ok) {
      if (rp_why.empty()) rp_why = rp.why;
      continue;
    }
    Candidate c;
    evaluate(rp, &c);
    if (c.tri.empty()) continue;
    if (!cands.empty()) {
      const Candidate& best = cands[best_i];
      const double angle =
          Eigen::AngleAxisd(c.unit.rotation * best.unit.rotation.conjugate()).angle();
      // (`most` is never met by a 2-marker wand)
      confirmed = angle < 2.0 * M_PI / 180 && c.spread < 1.25 * best.spread &&
                  best.spread < 1.25 * c.spread && c.tri.size() >= most && best.tri.size() >= most;
    }
    cands.push_back(std::move(c));
    if (cands.back().spread < cands[best_i].spread) best_i = cands.size() - 1;
  }
  if (cands.empty()) {
    out->why = !rp_why.empty() ? "relative pose: " + rp_why
                               : "0 frames fit the epipolar geometry (need " +
                                     std::to_string(opt.min_used_frames) + ")";
    return false;
  }

  // Steps 4-6 on one candidate pose: the scale, the length check, the
  // pairwise BA, the result in *out (its other fields as the caller set
  // them; the lambda's `out`, not the function's).
  auto finish = [&](Candidate& best, PairCalibration* out) -> bool {
    // 4. scale from the wand length (eq. 9), length check
    const Rigid3d unit = best.unit;
    std::vector<std::vector<Eigen::Vector3d>>& pts = best.pts;
    std::vector<double>& len = best.len;
    std::vector<PairFrame>& tri = best.tri;
    if (static_cast<int>(tri.size()) < opt.min_used_frames) {
      out->why = std::to_string(tri.size()) + " frames fit the epipolar geometry (need " +
                 std::to_string(opt.min_used_frames) + ")";
      return false;
    }
    const double scale = L / Median(len);
    std::vector<double> rel(len.size());
    for (size_t i = 0; i < len.size(); ++i) rel[i] = std::abs(len[i] * scale - L) / L;
    const double tol = std::max(opt.length_tol, 3.0 * 1.4826 * Median(rel));

    // 5. pairwise bundle adjustment
    PoseBlock pose_b(Rigid3d(unit.rotation, unit.translation * scale));
    std::vector<int> used;  // index into tri
    for (size_t i = 0; i < tri.size(); ++i)
      if (!(rel[i] > tol)) used.push_back(static_cast<int>(i));
    out->num_used_frames = static_cast<int>(used.size());
    if (out->num_used_frames < opt.min_used_frames) {
      out->why = std::to_string(used.size()) + " frames pass the wand-length check (need " +
                 std::to_string(opt.min_used_frames) + ")";
      return false;
    }
    if (ba_max_frames > 0 && static_cast<int>(used.size()) > ba_max_frames) {
      // the BA on the ba_max_frames most preferred (most spread) of them
      std::nth_element(used.begin(), used.begin() + ba_max_frames, used.end(),
                       [&](int i, int j) { return tri[i].priority < tri[j].priority; });
      used.resize(ba_max_frames);
      std::sort(used.begin(), used.end());
    }
    std::vector<std::array<double, 6>> wand_blocks;
    for (int i : used) {
      const Eigen::Vector3d A = pts[i][0] * scale;
      const Eigen::Vector3d d = (pts[i][nm - 1] - pts[i][0]).normalized();
      wand_blocks.push_back({A.x(), A.y(), A.z(), d.x(), d.y(), d.z()});
    }

    ceres::Problem::Options po;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    ceres::QuaternionManifold quat;
    ceres::ProductManifold<ceres::EuclideanManifold<3>, ceres::SphereManifold<3>> wand_manifold;
    auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    problem.AddParameterBlock(pose_b.q, 4, &quat);
    problem.AddParameterBlock(pose_b.t, 3);
    ordering->AddElementToGroup(pose_b.q, 1);
    ordering->AddElementToGroup(pose_b.t, 1);
    int num_obs = 0;  // 2-D observations in the BA
    for (size_t u = 0; u < used.size(); ++u) {
      double* w = wand_blocks[u].data();
      problem.AddParameterBlock(w, 6, &wand_manifold);
      ordering->AddElementToGroup(w, 0);
      const PairFrame& f = tri[used[u]];
      for (int k = 0; k < nm; ++k) {
        VisitCameraModel(ca.model, [&](auto m) {
          using Model = decltype(m);
          problem.AddResidualBlock(
              PairWandResidualA<Model>::Create(ca.params, f.uv_a[k], offsets[k]), nullptr, w);
          return 0;
        });
        VisitCameraModel(cb.model, [&](auto m) {
          using Model = decltype(m);
          problem.AddResidualBlock(
              PairWandResidualB<Model>::Create(cb.params, f.uv_b[k], offsets[k]), nullptr, pose_b.q,
              pose_b.t, w);
          return 0;
        });
        num_obs += 2;  // one in each camera
      }
    }
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_SCHUR;
    so.linear_solver_ordering = ordering;
    so.max_num_iterations = opt.ba_max_iterations;
    so.function_tolerance = opt.ba_tolerance;
    so.gradient_tolerance = opt.ba_tolerance;
    so.parameter_tolerance = opt.ba_tolerance;
    so.num_threads = 1;
    so.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    if (!summary.IsSolutionUsable()) {
      out->why = "pairwise bundle adjustment failed: " + summary.message;
      return false;
    }

    // 6. result
    out->b_from_a = pose_b.ToRigid();
    out->rms_px = std::sqrt(2.0 * summary.final_cost / num_obs);
    if (ambiguous) {
      for (int i : used)
        if (tri[i].swap) out->b_swapped.push_back(tri[i].frame);
    }
    if (!(out->rms_px <= opt.max_rms_px)) {
      char buf[96];
      std::snprintf(buf, sizeof buf, "RMS %.3g px after pairwise BA (max %.3g)", out->rms_px,
                    opt.max_rms_px);
      out->why = buf;
      return false;
    }
    out->ok = true;
    return true;
  };

  // A confirmed pose (a second run agrees) is the pair's. Otherwise (a far
  // pair seen in a narrow cone, a 2-marker wand) the wand lengths alone can
  // prefer a wrong basin: on annex seed 2, pair 6-12, RANSAC seed 58, the
  // smallest median (0.130) belonged to a pose 93 deg off whose pairwise BA
  // ended at 1.44 px and 104 deg, while candidates 16-25 deg off converge to
  // the right pose at 1.0 px. The pairwise BA is run from the
  // kPairBaCandidates best distinct candidates (by the median; more than 5 deg
  // apart) and the lowest RMS wins.
  if (confirmed) return finish(cands[best_i], out);
  std::vector<size_t> order(cands.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t i, size_t j) { return cands[i].spread < cands[j].spread; });
  std::vector<size_t> picked;
  for (size_t i : order) {
    if (picked.size() >= static_cast<size_t>(kPairBaCandidates)) break;
    if (!picked.empty() && !std::isfinite(cands[i].spread)) break;
    bool distinct = true;
    for (size_t j : picked)
      distinct =
          distinct &&
          Eigen::AngleAxisd(cands[i].unit.rotation * cands[j].unit.rotation.conjugate()).angle() >
              5.0 * M_PI / 180;
    if (distinct) picked.push_back(i);
  }
  // The lowest RMS of those that succeed; when none does, the first's
  // failure (the smallest median's, as with a single candidate).
  std::optional<PairCalibration> chosen, first_failure;
  for (size_t i : picked) {
    PairCalibration trial = *out;
    if (finish(cands[i], &trial)) {
      if (!chosen || trial.rms_px < chosen->rms_px) chosen = std::move(trial);
    } else if (!first_failure) {
      first_failure = std::move(trial);
    }
  }
  *out = std::move(chosen ? *chosen : *first_failure);
  return out->ok;
}

}  // namespace

bool CalibratePair(const std::vector<Camera>& cameras, const WandObservations& obs, int a, int b,
                   const WandSpec& wand, const PairwiseOptions& opt, PairCalibration* out) {
  const int m = static_cast<int>(cameras.size());
  if (a < 0 || b < 0 || a >= m || b >= m || a == b) {
    *out = PairCalibration();
    out->cam_a = a;
    out->cam_b = b;
    out->why = "bad camera pair";
    return false;
  }
  const auto views = IndexFullViews(obs, m);
  return CalibratePairIndexed(cameras, obs, views[a], views[b], a, b, wand, opt, out);
}

bool IsSkippedPair(const PairCalibration& p) {
  return !p.ok && p.why.rfind(kSkippedPairWhy, 0) == 0;
}

std::vector<PairCalibration> CalibrateAllPairs(const std::vector<Camera>& cameras,
                                               const WandObservations& obs, const WandSpec& wand,
                                               const PairwiseOptions& opt) {
  const int m = static_cast<int>(cameras.size());
  const auto views = IndexFullViews(obs, m);
  std::vector<std::pair<int, int>> pairs;
  for (int a = 0; a < m; ++a)
    for (int b = a + 1; b < m; ++b) pairs.push_back({a, b});
  const size_t np = pairs.size();
  std::vector<PairCalibration> out(np);
  // runs job(i) for every i in `todo` on opt.num_threads threads
  auto parallel = [&](const std::vector<size_t>& todo, const auto& job) {
    std::atomic<size_t> next{0};
    auto worker = [&]() {
      for (size_t i = next++; i < todo.size(); i = next++) job(todo[i]);
    };
    const int nt = std::max(1, std::min<int>(opt.num_threads, static_cast<int>(todo.size())));
    std::vector<std::thread> threads;
    for (int t = 1; t < nt; ++t) threads.emplace_back(worker);
    worker();
    for (auto& t : threads) t.join();
  };
  const int K = opt.max_partners_per_camera;
  const bool large = K > 0 && m - 1 > K;
  // Large networks (the partner limit applies): many pairs, each camera
  // chained through several, so a smaller pairwise BA.
  PairwiseOptions popt = opt;
  if (large && opt.ba_max_frames_large > 0)
    popt.ba_max_frames = opt.ba_max_frames > 0
                             ? std::min(opt.ba_max_frames, opt.ba_max_frames_large)
                             : opt.ba_max_frames_large;
  std::mutex progress_mutex;
  int done = 0, total = 0;  // under progress_mutex
  auto calibrate = [&](size_t i) {
    const int a = pairs[i].first, b = pairs[i].second;
    CalibratePairIndexed(cameras, obs, views[a], views[b], a, b, wand, popt, &out[i]);
    if (!opt.on_pair_done) return;
    const std::lock_guard<std::mutex> lock(progress_mutex);
    opt.on_pair_done(++done, total);
  };
  // runs `calibrate` on the pairs of `todo`, counted for the progress
  auto calibrate_all = [&](const std::vector<size_t>& todo) {
    total += static_cast<int>(todo.size());
    parallel(todo, calibrate);
  };
  std::vector<size_t> all(np);
  for (size_t i = 0; i < np; ++i) all[i] = i;
  if (!large) {
    calibrate_all(all);
    return out;
  }

  // ---- partner limit: common frames of every pair, the top K per camera
  std::vector<int> common(np, 0);
  parallel(all, [&](size_t i) {
    common[i] = CountCommonFrames(views[pairs[i].first], views[pairs[i].second]);
  });
  auto pair_index = [m](int a, int b) {  // a < b, row-major
    return static_cast<size_t>(a) * (2 * m - a - 1) / 2 + (b - a - 1);
  };
  auto more_common = [&](size_t i, size_t j) {
    return common[i] != common[j] ? common[i] > common[j] : i < j;
  };
  std::vector<char> wanted(np, 0);
  for (int c = 0; c < m; ++c) {
    std::vector<size_t> mine;
    for (int o = 0; o < m; ++o)
      if (o != c) mine.push_back(pair_index(std::min(c, o), std::max(c, o)));
    const size_t top = std::min<size_t>(K, mine.size());
    std::partial_sort(mine.begin(), mine.begin() + top, mine.end(), more_common);
    for (size_t r = 0; r < top; ++r) wanted[mine[r]] = 1;
  }
  std::vector<size_t> first, skipped;
  for (size_t i = 0; i < np; ++i) {
    // pairs below min_common_frames are "tried": they fail at once with their count
    if (wanted[i] || common[i] < opt.min_common_frames) {
      first.push_back(i);
    } else {
      skipped.push_back(i);
      PairCalibration& p = out[i];
      p = PairCalibration();
      p.cam_a = pairs[i].first;
      p.cam_b = pairs[i].second;
      p.num_common_frames = common[i];
      p.why = std::string(kSkippedPairWhy) + "not among the " + std::to_string(K) +
              " pairs with most common frames of camera " + std::to_string(p.cam_a) + " or " +
              std::to_string(p.cam_b);
    }
  }
  calibrate_all(first);

  // ---- connectivity: skipped pairs that join components of the ok pairs
  std::sort(skipped.begin(), skipped.end(), more_common);
  std::vector<char> tried(np, 0);
  for (;;) {
    std::vector<int> parent(m);
    for (int c = 0; c < m; ++c) parent[c] = c;
    auto find = [&](int c) {
      while (parent[c] != c) c = parent[c] = parent[parent[c]];  // path halving
      return c;
    };
    for (size_t i = 0; i < np; ++i)
      if (out[i].ok) parent[find(pairs[i].first)] = find(pairs[i].second);
    // one spanning choice (Kruskal on the common frames) per round
    std::vector<size_t> batch;
    for (size_t i : skipped) {
      if (tried[i]) continue;
      const int ra = find(pairs[i].first), rb = find(pairs[i].second);
      if (ra == rb) continue;
      parent[ra] = rb;
      batch.push_back(i);
    }
    if (batch.empty()) break;
    for (size_t i : batch) tried[i] = 1;
    calibrate_all(batch);
  }
  return out;
}

}  // namespace vsn
