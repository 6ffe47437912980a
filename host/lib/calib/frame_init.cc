// The initial values of the wand frames and points and the labels of the
// partly seen wands (contract: frame_init.h).
#include "host/lib/calib/frame_init.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include <Eigen/Cholesky>

#include "host/lib/estimators/projection_match.h"
#include "host/lib/geometry/triangulation.h"
#include "host/lib/optim/frame_fit.h"

namespace vsn {

BlobIndex::BlobIndex(const std::vector<BlobObservation>& blobs) : blobs_(blobs) {
  ForEachCameraFrame(blobs, [&](int64_t frame, int camera, size_t first, size_t last) {
    keys_.push_back({frame, camera});
    ranges_.push_back({first, last});
  });
}

std::pair<size_t, size_t> BlobIndex::Find(int64_t frame, int camera) const {
  const std::pair<int64_t, int> key(frame, camera);
  auto it = std::lower_bound(keys_.begin(), keys_.end(), key);
  if (it == keys_.end() || *it != key) return {0, 0};
  return ranges_[it - keys_.begin()];
}

namespace {

using View = RegistrationView;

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

// Triangulates the markers of a frame from the given full views (linear, on
// bearings, then Gauss-Newton); the wand length's error against its own
// predicted standard deviation (from the two end markers' covariances at
// `sigma` px) in *z (|error| / std), and the fitted frame.
bool TriangulateWand(const BundleState& st, const std::vector<View>& views, double sigma,
                     WandFrame* frame, double* length_error, double* length_std) {
  const int nm = static_cast<int>(st.offsets.size());
  std::vector<Eigen::Vector3d> X(nm);
  std::vector<Eigen::Matrix3d> info(nm);
  for (int k = 0; k < nm; ++k) {
    std::vector<const Camera*> cams;
    std::vector<Rigid3d> poses;
    std::vector<Eigen::Vector2d> uv;
    for (const View& v : views) {
      cams.push_back(&st.cameras[v.camera]);
      poses.push_back(st.cam_from_ref[v.camera]);
      uv.push_back(v.uv[k]);
    }
    // Linear only for the first, loose pass; refined with its covariance for
    // the chi-square gate.
    if (!TriangulatePoint(cams, poses, uv, &X[k], sigma > 0 ? 2 : 0,
                          sigma > 0 ? &info[k] : nullptr))
      return false;
  }
  const double L = st.offsets.back();
  const Eigen::Vector3d d = (X[nm - 1] - X[0]).normalized();
  *length_error = (X[nm - 1] - X[0]).norm() - L;
  *length_std = HUGE_VAL;
  if (sigma > 0) {
    Eigen::LDLT<Eigen::Matrix3d> a(info[0]), c(info[nm - 1]);
    if (a.info() == Eigen::Success && c.info() == Eigen::Success) {
      const double var = sigma * sigma * (d.dot(a.solve(d)) + d.dot(c.solve(d)));
      if (std::isfinite(var) && var > 0) *length_std = std::sqrt(var);
    }
  }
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

}  // namespace

std::vector<std::pair<int64_t, std::vector<View>>> GroupFullViews(
    const WandObservations& full_views, int m, int nm) {
  std::vector<std::pair<int64_t, std::vector<View>>> frames;
  const auto& obs = full_views.obs;
  for (size_t i = 0; i < obs.size();) {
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
      if (c >= 0 && c < m && std::all_of(seen.begin(), seen.end(), [](char s) { return s != 0; }))
        views.push_back(std::move(v));
    }
    if (!views.empty()) frames.emplace_back(f, std::move(views));
  }
  return frames;
}

bool InitFrame(const BundleState& st, const std::vector<View>& views, double length_tol,
               double sigma, double chi2, WandFrame* frame) {
  const double L = st.offsets.back();
  auto passes = [&](double err, double sd) {
    return std::abs(err) <= length_tol * L || (std::isfinite(sd) && err * err <= chi2 * sd * sd);
  };
  WandFrame f = *frame;  // keeps the frame's id
  double err = 0, sd = 0;
  if (TriangulateWand(st, views, sigma, &f, &err, &sd) && passes(err, sd)) {
    *frame = f;
    frame->active = true;
    return true;
  }
  if (views.size() < 3) return false;
  double best = HUGE_VAL;
  bool found = false;
  for (size_t skip = 0; skip < views.size(); ++skip) {
    std::vector<View> sub;
    for (size_t j = 0; j < views.size(); ++j)
      if (j != skip) sub.push_back(views[j]);
    if (!TriangulateWand(st, sub, sigma, &f, &err, &sd) || !passes(err, sd)) continue;
    const double score = std::abs(err) / (std::isfinite(sd) ? sd : L);
    if (score < best) {
      best = score;
      const int64_t id = frame->frame;
      *frame = f;
      frame->frame = id;
      found = true;
    }
  }
  if (found) frame->active = true;
  return found;
}

bool InitFrameOneView(const BundleState& st, const View& view,
                      const std::vector<Eigen::Vector2d>* other_blobs, double gate, double sigma,
                      WandFrame* frame, std::vector<BundleObservation>* labels) {
  const int nm = static_cast<int>(st.offsets.size());
  const int m = static_cast<int>(st.cameras.size());
  const int c1 = view.camera;
  const Rigid3d& P1 = st.cam_from_ref[c1];
  const Eigen::Vector3d C1 = P1.Center();
  std::vector<Eigen::Vector3d> ray(nm);
  for (int k = 0; k < nm; ++k) {
    const auto r = st.cameras[c1].CamFromImg(view.uv[k]);
    if (!r) return false;
    ray[k] = P1.rotation.conjugate() * r->normalized();
  }
  struct Candidate {
    WandFrame f;
  };
  std::vector<Candidate> cands;
  for (int c2 = 0; c2 < m; ++c2) {
    if (c2 == c1 || !st.camera_active[c2]) continue;
    for (const Eigen::Vector2d& b : other_blobs[c2]) {
      for (int k = 0; k < nm; ++k) {
        Eigen::Vector3d Xk;
        const std::vector<const Camera*> cams = {&st.cameras[c1], &st.cameras[c2]};
        const std::vector<Rigid3d> poses = {P1, st.cam_from_ref[c2]};
        if (!TriangulatePoint(cams, poses, {view.uv[k], b}, &Xk, 3)) continue;
        const auto p1 = Project(st.cameras[c1], P1, Xk);
        const auto p2 = Project(st.cameras[c2], st.cam_from_ref[c2], Xk);
        if (!p1 || !p2 || (*p1 - view.uv[k]).norm() > gate || (*p2 - b).norm() > gate) continue;
        // The other markers on their rays at |offset_l - offset_k| from Xk:
        // s^2 - 2 s r.(Xk - C1) + |Xk - C1|^2 - D^2 = 0, both roots.
        std::vector<std::vector<Eigen::Vector3d>> options(nm);
        for (int l = 0; l < nm; ++l) {
          if (l == k) {
            options[l] = {Xk};
            continue;
          }
          const double D = std::abs(st.offsets[l] - st.offsets[k]);
          const Eigen::Vector3d w = Xk - C1;
          const double bq = ray[l].dot(w), cq = w.squaredNorm() - D * D;
          const double disc = bq * bq - cq;
          if (disc < 0) continue;
          for (double sgn : {-1.0, 1.0}) {
            const double sl = bq + sgn * std::sqrt(disc);
            if (sl > 0) options[l].push_back(C1 + sl * ray[l]);
          }
        }
        // Every combination of the roots (at most 4).
        std::vector<int> idx(nm, 0);
        for (;;) {
          bool valid = true;
          std::vector<Eigen::Vector3d> X(nm);
          for (int l = 0; l < nm; ++l) {
            if (options[l].empty()) {
              valid = false;
              break;
            }
            X[l] = options[l][idx[l]];
          }
          if (valid) {
            WandFrame f;
            if (FitWand(X, st.offsets, &f)) {
              // Nearly collinear at the wand's spacing (3 markers): only a
              // pre-filter of the hypotheses, which the fit and its
              // chi-square test below judge. A far second view puts the
              // triangulated marker centimetres off along the view's ray,
              // and the wand built from it is that far from straight: a
              // tight tolerance here (2 % of the length) refused 440 of the
              // annex camera's 1700 frames on one seed.
              double worst = 0;
              for (int l = 0; l < nm; ++l)
                worst = std::max(worst, (f.point + st.offsets[l] * f.dir - X[l]).norm());
              if (worst < 0.25 * st.offsets.back()) cands.push_back({f});
            }
          }
          int l = 0;
          while (l < nm && ++idx[l] >= static_cast<int>(std::max<size_t>(1, options[l].size()))) {
            idx[l] = 0;
            ++l;
          }
          if (l == nm) break;
        }
      }
    }
  }
  if (cands.empty()) return false;
  // Each candidate: its blobs assigned (one per marker, the nearest within
  // the gate), the wand fitted, assigned again at the fit, fitted again.
  struct Hypothesis {
    WandFrame f;
    std::vector<BundleObservation> obs;  // the view's, then the assigned blobs
    double cost = HUGE_VAL;
    int assigned = 0;
  };
  auto assign = [&](const WandFrame& f, std::vector<BundleObservation>* obs) {
    obs->clear();
    for (int k = 0; k < nm; ++k) obs->push_back({0, c1, k, view.uv[k], false, true});
    int n = 0;
    for (int c = 0; c < m; ++c) {
      if (c == c1 || !st.camera_active[c] || other_blobs[c].empty()) continue;
      std::vector<int> owner(nm, -1);
      std::vector<double> dist(nm, gate);
      for (int k = 0; k < nm; ++k) {
        const auto p = Project(st.cameras[c], st.cam_from_ref[c], f.point + st.offsets[k] * f.dir);
        if (!p) continue;
        for (size_t b = 0; b < other_blobs[c].size(); ++b) {
          const double d = (other_blobs[c][b] - *p).norm();
          if (d < dist[k]) {
            dist[k] = d;
            owner[k] = static_cast<int>(b);
          }
        }
      }
      for (int k = 0; k < nm; ++k) {
        if (owner[k] < 0) continue;
        bool taken = false;  // a blob nearer to another marker goes there
        for (int l = 0; l < nm; ++l)
          if (l != k && owner[l] == owner[k] && dist[l] <= dist[k]) taken = true;
        if (taken) continue;
        obs->push_back({0, c, k, other_blobs[c][owner[k]], true, true});
        ++n;
      }
    }
    return n;
  };
  // the same blobs as the same markers of the same cameras
  auto same_labels = [](const std::vector<BundleObservation>& a,
                        const std::vector<BundleObservation>& b) {
    return a.size() == b.size() &&
           std::equal(a.begin(), a.end(), b.begin(), [](const auto& x, const auto& y) {
             return x.camera == y.camera && x.marker == y.marker && x.uv == y.uv;
           });
  };
  std::vector<Hypothesis> hyps;
  for (const Candidate& cand : cands) {
    Hypothesis h;
    h.f = cand.f;
    if (assign(h.f, &h.obs) == 0) continue;
    h.cost = FitFrame(st, h.obs, &h.f);
    if (!std::isfinite(h.cost)) continue;
    std::vector<BundleObservation> again;
    h.assigned = assign(h.f, &again);
    if (h.assigned == 0) continue;
    if (!same_labels(again, h.obs)) {
      h.obs = std::move(again);
      h.cost = FitFrame(st, h.obs, &h.f);
      if (!std::isfinite(h.cost)) continue;
    }
    hyps.push_back(std::move(h));
  }
  if (hyps.empty()) return false;
  std::sort(hyps.begin(), hyps.end(), [](const Hypothesis& a, const Hypothesis& b) {
    return a.assigned != b.assigned ? a.assigned > b.assigned : a.cost < b.cost;
  });
  const Hypothesis& best = hyps[0];
  const int scalars = 2 * static_cast<int>(best.obs.size());
  if (scalars <= 5) return false;  // no more scalars than the frame's parameters
  // chi-square test of the fit (dof = scalars - 5; about the 0.999 quantile)
  const double s2 = std::max(sigma, 0.05) * std::max(sigma, 0.05);
  const double dof = scalars - 5;
  if (best.cost > s2 * (dof + 4.4 * std::sqrt(2 * dof) + 6)) return false;
  for (size_t i = 1; i < hyps.size(); ++i) {
    const Hypothesis& o = hyps[i];
    if (o.assigned < best.assigned) break;
    if (!same_labels(o.obs, best.obs) && o.cost < best.cost + 9 * s2) return false;  // ambiguous
  }
  const int64_t id = frame->frame;
  *frame = best.f;
  frame->frame = id;
  frame->active = true;
  labels->assign(best.obs.begin() + nm, best.obs.end());
  return true;
}

bool InitPoint(BundleState* state, int f, const std::vector<int>& obs_of_point, double gate) {
  const BundleState& st = *state;
  std::vector<const Camera*> cams;
  std::vector<Rigid3d> poses;
  std::vector<Eigen::Vector2d> uv;
  for (int i : obs_of_point) {
    const BundleObservation& o = st.obs[i];
    if (!st.camera_active[o.camera]) continue;
    cams.push_back(&st.cameras[o.camera]);
    poses.push_back(st.cam_from_ref[o.camera]);
    uv.push_back(o.uv);
  }
  Eigen::Vector3d X;
  if (cams.size() < 2 || !TriangulatePoint(cams, poses, uv, &X, 5)) return false;
  for (size_t j = 0; j < cams.size(); ++j) {
    const auto p = Project(*cams[j], poses[j], X);
    if (!p || !((poses[j] * X).z() > 0) || (*p - uv[j]).norm() > gate) return false;
  }
  state->frames[f].point = X;
  state->frames[f].active = true;
  return true;
}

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

// Labels the blobs of cameras without a full view in an active frame by
// projecting the frame's markers: a blob and a projected marker that are
// each other's nearest, within `gate` px, with every runner-up farther by a
// gate in squared distance (projection_match.h), become an observation.
int LabelPartialViews(const BlobIndex& blobs, const std::vector<std::vector<char>>& has_full,
                      double gate, BundleState* st) {
  const int nm = static_cast<int>(st->offsets.size());
  const int m = static_cast<int>(st->cameras.size());
  int added = 0;
  // (frame, camera) pairs labelled before are left as they are
  std::vector<std::vector<char>> done(st->frames.size());
  for (const BundleObservation& o : st->obs) {
    if (!o.partial) continue;
    if (done[o.frame_index].empty()) done[o.frame_index].assign(m, 0);
    done[o.frame_index][o.camera] = 1;
  }
  ProjectionMatchOptions match_options;
  match_options.gate_px = gate;
  match_options.margin_px = gate;
  std::vector<BundleObservation> extra;
  for (size_t f = 0; f < st->frames.size(); ++f) {
    if (!st->frames[f].active || st->frames[f].is_point) continue;
    for (int c = 0; c < m; ++c) {
      if (!st->camera_active[c] || has_full[f][c]) continue;
      if (!done[f].empty() && done[f][c]) continue;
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
      std::vector<Eigen::Vector2d> uv;
      uv.reserve(e - b);
      for (size_t i = b; i < e; ++i) uv.push_back(blobs[i].uv);
      const std::vector<int> match = MatchProjections(proj, ok, uv, match_options);
      for (int k = 0; k < nm; ++k) {
        if (match[k] < 0) continue;
        BundleObservation o;
        o.frame_index = static_cast<int>(f);
        o.camera = c;
        o.marker = k;
        o.uv = uv[match[k]];
        o.partial = true;
        extra.push_back(o);
        ++added;
      }
    }
  }
  st->obs.insert(st->obs.end(), extra.begin(), extra.end());
  return added;
}

}  // namespace vsn
