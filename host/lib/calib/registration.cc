#include "host/lib/calib/registration.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <tuple>

#include "host/lib/optim/bundle.h"
#include "host/lib/estimators/essential.h"
#include "host/lib/estimators/resection.h"

namespace vsn {

namespace {

// The view of `camera` in an item, or null.
const RegistrationView* ViewOf(const RegistrationItem& item, int camera) {
  for (const RegistrationView& v : item.views)
    if (v.camera == camera) return &v;
  return nullptr;
}

// Unit bearing of a pixel; nullopt outside the model's domain.
std::optional<Eigen::Vector3d> Bearing(const Camera& cam, const Eigen::Vector2d& uv) {
  const auto r = cam.CamFromImg(uv);
  if (!r || !r->allFinite() || !(r->norm() > 0)) return std::nullopt;
  return r->normalized();
}

class Registrar {
 public:
  Registrar(const std::vector<Camera>& cameras, const std::vector<RegistrationItem>& items,
            const std::vector<double>& offsets, const RegistrationOptions& opt)
      : cameras_(cameras),
        items_(items),
        offsets_(offsets),
        opt_(opt),
        m_(static_cast<int>(cameras.size())),
        pose_(cameras.size()),
        how_(cameras.size()),
        X_(items.size()),
        have_X_(items.size(), 0),
        swap_(items.size()) {}

  std::vector<std::optional<Rigid3d>>& poses() { return pose_; }
  std::vector<std::string>& how() { return how_; }
  bool scaled() const { return scaled_; }

  int NumRegistered() const {
    int n = 0;
    for (const auto& p : pose_) n += p ? 1 : 0;
    return n;
  }

  // Step 1: the best-conditioned pair; false when no pair qualifies.
  // The pairs that can seed, most inlier correspondences first.
  std::vector<std::pair<int, int>> SeedCandidates(int max_candidates) {
    std::vector<std::tuple<int, int, int>> all;  // (-n, a, b)
    for (int a = 0; a < m_; ++a)
      for (int b = a + 1; b < m_; ++b) {
        Rigid3d pose;
        const int n = TwoView(a, b, &pose);
        if (n >= opt_.min_seed_inliers) all.emplace_back(-n, a, b);
      }
    std::sort(all.begin(), all.end());
    std::vector<std::pair<int, int>> out;
    for (size_t i = 0; i < all.size() && static_cast<int>(i) < max_candidates; ++i)
      out.emplace_back(std::get<1>(all[i]), std::get<2>(all[i]));
    return out;
  }

  // Starts from the pair (a, b).
  void SeedWith(int a, int b) {
    Rigid3d pose;
    const int n = TwoView(a, b, &pose);
    std::fill(pose_.begin(), pose_.end(), std::nullopt);
    std::fill(how_.begin(), how_.end(), std::string());
    scaled_ = false;
    pose_[a] = Rigid3d();
    pose_[b] = pose;
    char buf[128];
    std::snprintf(buf, sizeof buf, "incremental: seed pair %d-%d (%d inlier correspondences)", a, b,
                  n);
    how_[a] = how_[b] = buf;
  }

  // Median reprojection error (px) of the triangulated items in the
  // registered cameras: a wrong seed or resection shows here.
  double MedianResidual() const {
    std::vector<double> d;
    for (size_t i = 0; i < items_.size(); ++i) {
      if (!have_X_[i]) continue;
      const RegistrationItem& it = items_[i];
      const int nk = static_cast<int>(X_[i].size());
      for (size_t v = 0; v < it.views.size(); ++v) {
        const int c = it.views[v].camera;
        if (!pose_[c]) continue;
        for (int k = 0; k < nk; ++k) {
          const auto p = Project(cameras_[c], *pose_[c], X_[i][k]);
          const bool sw = v < swap_[i].size() && swap_[i][v];
          d.push_back(p ? (*p - it.views[v].uv[sw ? nk - 1 - k : k]).norm() : 1e6);
        }
      }
    }
    if (d.empty()) return HUGE_VAL;
    std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
    return d[d.size() / 2];
  }

  // The pair with most inlier correspondences (the reference camera is only
  // the gauge: it is resected like any other when not in the seed).
  bool Seed() {
    int best_a = -1, best_b = -1, best_n = 0;
    Rigid3d best_pose;
    for (int a = 0; a < m_; ++a) {
      for (int b = a + 1; b < m_; ++b) {
        Rigid3d b_from_a;
        const int n = TwoView(a, b, &b_from_a);
        if (n > best_n) {
          best_n = n;
          best_a = a;
          best_b = b;
          best_pose = b_from_a;
        }
      }
    }
    if (best_a < 0 || best_n < opt_.min_seed_inliers) return false;
    std::fill(pose_.begin(), pose_.end(), std::nullopt);
    pose_[best_a] = Rigid3d();
    pose_[best_b] = best_pose;
    char buf[128];
    std::snprintf(buf, sizeof buf, "incremental: seed pair %d-%d (%d inlier correspondences)",
                  best_a, best_b, best_n);
    how_[best_a] = how_[best_b] = buf;
    return true;
  }

  // Step 2: triangulates every item seen by >= 2 registered cameras and,
  // until the scale is known, rescales the reconstruction by the wand.
  void Triangulate() {
    const int nm = static_cast<int>(offsets_.size());
    for (size_t i = 0; i < items_.size(); ++i) {
      const RegistrationItem& it = items_[i];
      std::vector<int> reg;
      for (size_t v = 0; v < it.views.size(); ++v)
        if (pose_[it.views[v].camera]) reg.push_back(static_cast<int>(v));
      have_X_[i] = 0;
      if (reg.size() < 2) continue;
      const int nk = it.is_point ? 1 : nm;
      swap_[i].assign(it.views.size(), 0);
      if (!it.is_point && opt_.labels_ambiguous && nk == 2) AlignLabels(it, reg, &swap_[i]);
      X_[i].resize(nk);
      bool ok = true;
      for (int k = 0; k < nk && ok; ++k) {
        std::vector<const Camera*> cams;
        std::vector<Rigid3d> poses;
        std::vector<Eigen::Vector2d> uv;
        for (int v : reg) {
          const RegistrationView& view = it.views[v];
          cams.push_back(&cameras_[view.camera]);
          poses.push_back(*pose_[view.camera]);
          uv.push_back(view.uv[swap_[i][v] ? nk - 1 - k : k]);
        }
        ok = TriangulatePoint(cams, poses, uv, &X_[i][k], 3);
        for (size_t j = 0; j < poses.size() && ok; ++j) ok = (poses[j] * X_[i][k]).z() > 0;
      }
      have_X_[i] = ok ? 1 : 0;
    }
    if (!scaled_) scaled_ = Rescale();
  }

  // A robust bundle adjustment of the registered cameras with every
  // triangulated marker and point as a free point (the origin camera held;
  // the wand's scale restored after): the next resection starts from
  // refined geometry, as in COLMAP's incremental mapper. Skipped on large
  // problems (registration then only adds a few cameras to a strong graph).
  void Refine(int origin) {
    BundleState st;
    st.cameras = cameras_;
    st.reference = origin;
    st.offsets = {0.0};
    st.cam_from_ref.assign(m_, Rigid3d());
    st.camera_active.assign(m_, 0);
    for (int c = 0; c < m_; ++c)
      if (pose_[c]) {
        st.cam_from_ref[c] = *pose_[c];
        st.camera_active[c] = 1;
      }
    std::vector<std::pair<int, int>> owner;  // (item, marker) of each point
    for (size_t i = 0; i < items_.size(); ++i) {
      if (!have_X_[i]) continue;
      const RegistrationItem& it = items_[i];
      const int nk = static_cast<int>(X_[i].size());
      for (int k = 0; k < nk; ++k) {
        WandFrame f;
        f.is_point = true;
        f.point = X_[i][k];
        const int fi = static_cast<int>(st.frames.size());
        st.frames.push_back(f);
        owner.emplace_back(static_cast<int>(i), k);
        for (size_t v = 0; v < it.views.size(); ++v) {
          if (!pose_[it.views[v].camera]) continue;
          BundleObservation o;
          o.frame_index = fi;
          o.camera = it.views[v].camera;
          o.marker = 0;
          const bool sw = v < swap_[i].size() && swap_[i][v];
          o.uv = it.views[v].uv[sw ? nk - 1 - k : k];
          st.obs.push_back(o);
        }
      }
    }
    if (st.frames.empty() || st.frames.size() > 20000) return;
    for (const BundleObservation& o : st.obs)
      if (!Predict(st, o)) return;  // a point behind a camera: leave the start as it is
    BundleOptions bo;
    bo.loss = LossKind::kHuber;
    bo.loss_scale_px = 2 * opt_.pixel_sigma;
    bo.max_iterations = 25;
    bo.function_tolerance = bo.gradient_tolerance = bo.parameter_tolerance = 1e-8;
    bo.num_threads = 1;
    BundleSummary summary;
    if (!SolveBundle(bo, &st, &summary)) return;
    for (int c = 0; c < m_; ++c)
      if (pose_[c]) pose_[c] = st.cam_from_ref[c];
    for (size_t f = 0; f < st.frames.size(); ++f)
      X_[owner[f].first][owner[f].second] = st.frames[f].point;
    if (scaled_) Rescale();
  }

  // The reconstruction scaled so that the median wand length is the wand's;
  // false when no wand frame is triangulated.
  bool Rescale() {
    std::vector<double> lengths;
    for (size_t i = 0; i < items_.size(); ++i)
      if (have_X_[i] && !items_[i].is_point) lengths.push_back((X_[i].back() - X_[i][0]).norm());
    if (lengths.empty()) return false;
    std::nth_element(lengths.begin(), lengths.begin() + lengths.size() / 2, lengths.end());
    const double median = lengths[lengths.size() / 2];
    if (!(median > 0)) return false;
    const double s = offsets_.back() / median;
    for (auto& p : pose_)
      if (p) p->translation *= s;
    for (size_t i = 0; i < items_.size(); ++i)
      for (auto& x : X_[i]) x *= s;
    return true;
  }

  // Step 3: adds the best resectable camera; false when none.
  bool AddOne() {
    std::vector<std::pair<int, int>> order;  // (-candidates, camera)
    for (int c = 0; c < m_; ++c) {
      if (pose_[c]) continue;
      int n = 0;
      for (size_t i = 0; i < items_.size(); ++i)
        if (have_X_[i] && ViewOf(items_[i], c)) n += static_cast<int>(X_[i].size());
      if (n >= opt_.min_resection_inliers) order.emplace_back(-n, c);
    }
    std::sort(order.begin(), order.end());
    for (const auto& [neg, c] : order) {
      (void)neg;
      if (Resect(c)) return true;
    }
    return AddByPair();
  }

  // No camera can be resected (too few frames seen by it and two registered
  // cameras): the unregistered camera with the best two-view link to a
  // registered one, its pose composed through that camera and scaled by the
  // wand frames the two share (eq. 9 on the pair).
  bool AddByPair() {
    int best_c = -1, best_r = -1, best_n = 0;
    Rigid3d best_pose;
    for (int c = 0; c < m_; ++c) {
      if (pose_[c]) continue;
      for (int r = 0; r < m_; ++r) {
        if (!pose_[r]) continue;
        Rigid3d c_from_r;
        const int n = TwoView(r, c, &c_from_r);
        if (n < opt_.min_seed_inliers || n <= best_n) continue;
        const double s = PairScale(r, c, c_from_r);
        if (!(s > 0)) continue;
        best_n = n;
        best_c = c;
        best_r = r;
        best_pose = Rigid3d(c_from_r.rotation, s * c_from_r.translation);
      }
    }
    if (best_c < 0) return false;
    pose_[best_c] = best_pose * *pose_[best_r];
    char buf[128];
    std::snprintf(buf, sizeof buf, "incremental: pair %d-%d (%d inlier correspondences)", best_r,
                  best_c, best_n);
    how_[best_c] = buf;
    return true;
  }

  // Scale of a unit-baseline pose of c relative to r from the wand frames
  // both see whole (median length); 0 when none.
  double PairScale(int r, int c, const Rigid3d& c_from_r) const {
    const int nm = static_cast<int>(offsets_.size());
    std::vector<double> lengths;
    const std::vector<const Camera*> cams = {&cameras_[r], &cameras_[c]};
    const std::vector<Rigid3d> poses = {Rigid3d(), c_from_r};
    for (const RegistrationItem& it : items_) {
      if (it.is_point) continue;
      const RegistrationView* vr = ViewOf(it, r);
      const RegistrationView* vc = ViewOf(it, c);
      if (!vr || !vc) continue;
      const bool amb = opt_.labels_ambiguous && nm == 2;
      double best_cost = HUGE_VAL, best_len = 0;
      for (int h = 0; h < (amb ? 2 : 1); ++h) {
        double cost = 0;
        std::vector<Eigen::Vector3d> X(nm);
        bool ok = true;
        for (int k = 0; k < nm && ok; ++k) {
          const Eigen::Vector2d& uc = vc->uv[h ? nm - 1 - k : k];
          ok = TriangulatePoint(cams, poses, {vr->uv[k], uc}, &X[k], 2);
          if (!ok) break;
          const auto p0 = Project(*cams[0], poses[0], X[k]);
          const auto p1 = Project(*cams[1], poses[1], X[k]);
          ok = p0 && p1 && X[k].z() > 0 && (poses[1] * X[k]).z() > 0;
          if (ok) cost += (*p0 - vr->uv[k]).squaredNorm() + (*p1 - uc).squaredNorm();
        }
        if (ok && cost < best_cost) {
          best_cost = cost;
          best_len = (X[nm - 1] - X[0]).norm();
        }
      }
      if (best_len > 0) lengths.push_back(best_len);
    }
    if (lengths.empty()) return 0;
    std::nth_element(lengths.begin(), lengths.begin() + lengths.size() / 2, lengths.end());
    const double med = lengths[lengths.size() / 2];
    return med > 0 ? offsets_.back() / med : 0;
  }

 private:
  // Inlier correspondences of the pair's essential matrix (0 when it fails),
  // and the pose of b relative to a (|t| = 1).
  int TwoView(int a, int b, Rigid3d* b_from_a) {
    const auto key = std::make_pair(a, b);
    auto it = two_view_.find(key);
    if (it == two_view_.end())
      it = two_view_.emplace(key, std::make_pair(TwoViewUncached(a, b, b_from_a), *b_from_a)).first;
    *b_from_a = it->second.second;
    return it->second.first;
  }
  int TwoViewUncached(int a, int b, Rigid3d* b_from_a) {
    const int nm = static_cast<int>(offsets_.size());
    std::vector<Eigen::Vector3d> xa, xb;
    std::vector<int> wand_corr;  // 1: a wand correspondence
    // A 2-marker wand's frame enters under both labellings, half of them
    // wrong: when every datum is such a pair (no points, every bearing
    // defined), RANSAC samples whole (frame, labelling) pairs (ransac.h);
    // from single correspondences its 2000 trials often ended on a wrong
    // pose (sparse:points=0 seeds 1-8: 20 of 32 cameras placed, seed 4's
    // three 2.3 m off; with blocks 28 of 32, none wrong)
    bool blocks = opt_.labels_ambiguous && nm == 2;
    for (const RegistrationItem& it : items_) {
      const RegistrationView* va = ViewOf(it, a);
      const RegistrationView* vb = ViewOf(it, b);
      if (!va || !vb) continue;
      const int nk = it.is_point ? 1 : nm;
      const bool amb = !it.is_point && opt_.labels_ambiguous && nk == 2;
      if (!amb) blocks = false;
      for (int h = 0; h < (amb ? 2 : 1); ++h) {
        for (int k = 0; k < nk; ++k) {
          const auto ba = Bearing(cameras_[a], va->uv[k]);
          const auto bb = Bearing(cameras_[b], vb->uv[h ? nk - 1 - k : k]);
          if (!ba || !bb) {
            blocks = false;
            continue;
          }
          xa.push_back(*ba);
          xb.push_back(*bb);
          wand_corr.push_back(it.is_point ? 0 : 1);
        }
      }
    }
    if (xa.size() < 8) return 0;
    // A generous threshold can let a wrong essential matrix (fit partly to
    // a 2-marker wand's wrong matchings) win with its points behind the
    // cameras: three thresholds, the most inliers in front wins.
    const double fa = cameras_[a].MeanFocal(), fb = cameras_[b].MeanFocal();
    RelativePoseResult rp;
    for (double k : {1.0, 0.5, 0.25}) {
      RansacOptions ro;
      ro.max_error =
          k * opt_.ransac_sigmas * opt_.pixel_sigma * std::sqrt(1 / (fa * fa) + 1 / (fb * fb));
      ro.max_trials = 2000;
      ro.seed = opt_.seed;
      if (blocks) ro.sample_block = 2;
      RelativePoseResult r = EstimateRelativePose(xa, xb, ro);
      if (r.ok && (!rp.ok || r.num_inliers > rp.num_inliers)) rp = std::move(r);
    }
    if (!rp.ok) return 0;
    // Conditioning: the median triangulation angle of the inliers.
    std::vector<double> angles;
    for (size_t i = 0; i < xa.size(); ++i) {
      if (!rp.inliers[i]) continue;
      const Eigen::Vector3d ray_b_in_a = rp.b_from_a.rotation.conjugate() * xb[i];
      angles.push_back(std::acos(std::clamp(xa[i].dot(ray_b_in_a), -1.0, 1.0)));
    }
    if (angles.empty()) return 0;
    std::nth_element(angles.begin(), angles.begin() + angles.size() / 2, angles.end());
    if (angles[angles.size() / 2] * 180 / M_PI < opt_.min_seed_parallax_deg) return 0;
    *b_from_a = rp.b_from_a;
    return rp.num_inliers;
  }

  // 2-marker wand: for each registered view after the first, whether its
  // labels are swapped relative to the first (the smaller two-view error).
  void AlignLabels(const RegistrationItem& it, const std::vector<int>& reg,
                   std::vector<char>* swap) const {
    const RegistrationView& v0 = it.views[reg[0]];
    for (size_t j = 1; j < reg.size(); ++j) {
      const RegistrationView& vj = it.views[reg[j]];
      double cost[2] = {0, 0};
      for (int s = 0; s < 2; ++s) {
        for (int k = 0; k < 2; ++k) {
          const std::vector<const Camera*> cams = {&cameras_[v0.camera], &cameras_[vj.camera]};
          const std::vector<Rigid3d> poses = {*pose_[v0.camera], *pose_[vj.camera]};
          const Eigen::Vector2d uvj = vj.uv[s ? 1 - k : k];
          Eigen::Vector3d X;
          if (!TriangulatePoint(cams, poses, {v0.uv[k], uvj}, &X, 2)) {
            cost[s] += 1e12;
            continue;
          }
          const auto p0 = Project(*cams[0], poses[0], X);
          const auto pj = Project(*cams[1], poses[1], X);
          cost[s] += (p0 && pj) ? (*p0 - v0.uv[k]).squaredNorm() + (*pj - uvj).squaredNorm() : 1e12;
        }
      }
      (*swap)[reg[j]] = cost[1] < cost[0] ? 1 : 0;
    }
  }

  // PnP RANSAC of camera c on the triangulated items it sees; a 2-marker
  // wand's markers enter with both assignments.
  bool Resect(int c) {
    const Camera& cam = cameras_[c];
    std::vector<Eigen::Vector2d> pix;
    std::vector<Eigen::Vector3d> pts;
    for (size_t i = 0; i < items_.size(); ++i) {
      if (!have_X_[i]) continue;
      const RegistrationView* v = ViewOf(items_[i], c);
      if (!v) continue;
      const int nk = static_cast<int>(X_[i].size());
      const bool amb = !items_[i].is_point && opt_.labels_ambiguous && nk == 2;
      for (int k = 0; k < nk; ++k) {
        for (int h = 0; h < (amb ? 2 : 1); ++h) {
          const Eigen::Vector2d& uv = v->uv[h ? nk - 1 - k : k];
          const auto ray = cam.CamFromImg(uv);
          if (!ray || !(ray->z() > 0.05)) continue;
          pix.push_back(uv);
          pts.push_back(X_[i][k]);
        }
      }
    }
    ResectionOptions ro;
    ro.threshold_px = opt_.ransac_sigmas * std::max(opt_.pixel_sigma, 0.3);
    ro.max_trials = 2000;
    ro.refine = true;
    ro.min_inliers = opt_.min_resection_inliers;
    Rigid3d pose;
    if (!ResectCamera(cam, pts, pix, ro, &pose)) return false;
    // Inliers in pixels (the model's own projection), a final check.
    int good = 0;
    const double gate = opt_.ransac_sigmas * std::max(opt_.pixel_sigma, 0.3);
    for (size_t i = 0; i < pts.size(); ++i) {
      const auto p = Project(cam, pose, pts[i]);
      if (p && (pose * pts[i]).z() > 0 && (*p - pix[i]).norm() < gate) ++good;
    }
    // Most of the distinct correspondences must agree (a 2-marker wand's
    // wrong assignments are half of the candidates).
    int distinct = static_cast<int>(pts.size());
    for (size_t i = 0; i < items_.size(); ++i)
      if (have_X_[i] && ViewOf(items_[i], c) && !items_[i].is_point && opt_.labels_ambiguous &&
          X_[i].size() == 2)
        distinct -= 2;
    if (good < opt_.min_resection_inliers || good < 0.6 * distinct) return false;
    pose_[c] = pose;
    char buf[128];
    std::snprintf(buf, sizeof buf, "incremental: resection on %d markers and points (%d inliers)",
                  static_cast<int>(pts.size()), good);
    how_[c] = buf;
    return true;
  }

  const std::vector<Camera>& cameras_;
  const std::vector<RegistrationItem>& items_;
  const std::vector<double>& offsets_;
  const RegistrationOptions& opt_;
  const int m_;
  std::vector<std::optional<Rigid3d>> pose_;  // cam_from_origin
  std::vector<std::string> how_;
  std::vector<std::vector<Eigen::Vector3d>> X_;  // per item, per marker (origin frame)
  std::vector<char> have_X_;
  std::vector<std::vector<char>> swap_;  // per item, per view: 2-marker labels swapped
  bool scaled_ = false;
  std::map<std::pair<int, int>, std::pair<int, Rigid3d>> two_view_;  // TwoView cache
};

}  // namespace

RegistrationResult RegisterCameras(const std::vector<Camera>& cameras,
                                   const std::vector<RegistrationItem>& items,
                                   const std::vector<double>& offsets, int reference,
                                   const std::vector<std::optional<Rigid3d>>& poses,
                                   const RegistrationOptions& options) {
  RegistrationResult out;
  out.cam_from_ref = poses;
  out.how.assign(cameras.size(), "");
  Registrar reg(cameras, items, offsets, options);
  reg.poses() = poses;
  // The given poses carry the wand's scale (the vision graph's pairs).
  const bool given_scaled = reg.NumRegistered() >= 2;
  int origin = reference;
  auto grow = [&reg, &origin]() {
    for (;;) {
      reg.Triangulate();
      reg.Refine(origin);
      reg.Triangulate();
      if (!reg.AddOne()) break;
    }
  };
  if (given_scaled) {
    grow();
  } else {
    // Several seeds, each grown: the one that registers most cameras with
    // the smallest median reprojection error wins (a two-view start from a
    // few noisy frames can be the wrong one of its twisted pairs).
    const auto seeds = reg.SeedCandidates(3);
    if (seeds.empty()) {
      out.why = "no camera pair shares enough correspondences for a two-view start";
      return out;
    }
    int best = -1, best_n = 0;
    double best_med = HUGE_VAL;
    for (size_t k = 0; k < seeds.size(); ++k) {
      reg.SeedWith(seeds[k].first, seeds[k].second);
      origin = seeds[k].first;
      grow();
      const int n = reg.NumRegistered();
      const double med = reg.MedianResidual();
      const bool sane = med < 3 * options.ransac_sigmas * options.pixel_sigma;
      if (sane && (n > best_n || (n == best_n && med < best_med))) {
        best = static_cast<int>(k);
        best_n = n;
        best_med = med;
      }
    }
    if (best < 0) {
      out.why = "no two-view start gives a consistent reconstruction";
      return out;
    }
    reg.SeedWith(seeds[best].first, seeds[best].second);
    origin = seeds[best].first;
    grow();
  }
  const auto& p = reg.poses();
  out.reference = reference;
  if (!p[reference]) {
    // The gauge moves to the first registered camera (a seed never holds
    // given poses, so nothing else changes).
    out.reference = -1;
    for (size_t c = 0; c < cameras.size() && out.reference < 0; ++c)
      if (p[c]) out.reference = static_cast<int>(c);
    if (given_scaled || out.reference < 0) {
      out.why = "the reference camera " + std::to_string(reference) +
                " could not be registered (it shares too little with the others)";
      return out;
    }
    reference = out.reference;
  }
  // Into the reference camera's frame.
  const Rigid3d origin_from_ref = p[reference]->Inverse();
  for (size_t c = 0; c < cameras.size(); ++c) {
    if (!p[c] || poses[c]) continue;
    out.cam_from_ref[c] = *p[c] * origin_from_ref;
    out.how[c] = reg.how()[c];
  }
  if (!given_scaled) {
    // A seed replaces the given poses (only the reference's, the identity).
    for (size_t c = 0; c < cameras.size(); ++c) {
      if (p[c])
        out.cam_from_ref[c] = *p[c] * origin_from_ref;
      else
        out.cam_from_ref[c] = std::nullopt;
      out.how[c] = reg.how()[c];
    }
  }
  out.scaled = given_scaled || reg.scaled();
  return out;
}

}  // namespace vsn
