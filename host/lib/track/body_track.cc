// Rigid-body identification and pose; see body_track.h for the pipeline.
#include "host/lib/track/body_track.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/LU>

namespace vsn {

namespace {

constexpr int kMaxSearchHypotheses = 20000;  // bounds the search's worst case per body and frame

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

Eigen::Quaterniond ExpMap(const Eigen::Vector3d& w) {
  const double a = w.norm();
  if (a < 1e-12) return Eigen::Quaterniond::Identity();
  return Eigen::Quaterniond(Eigen::AngleAxisd(a, w / a));
}

Eigen::Vector3d LogMap(const Eigen::Quaterniond& q) {
  const Eigen::AngleAxisd aa(q.normalized());
  double a = aa.angle();
  Eigen::Vector3d axis = aa.axis();
  if (a > M_PI) {
    a = 2 * M_PI - a;
    axis = -axis;
  }
  return a * axis;
}

}  // namespace

BodyTracker::BodyTracker(const Tracker* tracker, std::vector<RigidBody> bodies,
                         const BodyTrackerOptions& options)
    : tracker_(tracker), bodies_(std::move(bodies)), opt_(options), states_(bodies_.size()) {
  for (const RigidBody& b : bodies_) {
    const int n = static_cast<int>(b.markers.size());
    Eigen::MatrixXd d(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) d(i, j) = (b.markers[i] - b.markers[j]).norm();
    distances_.push_back(d);
  }
}

double BodyTracker::sigma_px() const {
  if (opt_.sigma_px > 0) return opt_.sigma_px;
  if (pooled_dof_ > 0) return std::sqrt(pooled_r2_ / pooled_dof_);
  return 1.0;
}

Rigid3d BodyTracker::Predict(const State& s, int64_t trigger) const {
  const double dt = static_cast<double>(trigger - s.last_trigger);
  return Rigid3d(ExpMap(s.omega * dt) * s.pose.rotation, s.pose.translation + s.velocity * dt);
}

bool BodyTracker::Information(const RigidBody& body, const std::vector<BodyObservation>& obs,
                              const Rigid3d& world_from_body, Matrix6d* JtJ) const {
  JtJ->setZero();
  const Eigen::Matrix3d R = world_from_body.R();
  for (const BodyObservation& o : obs) {
    if (o.marker < 0 || o.marker >= static_cast<int>(body.markers.size())) return false;
    const Eigen::Vector3d Rp = R * body.markers[o.marker];
    Eigen::Vector2d r;
    Eigen::Matrix<double, 2, 3> J;
    if (!tracker_->Residual(o.camera, Rp + world_from_body.translation, o.uv, &r, &J)) return false;
    Eigen::Matrix<double, 2, 6> J6;
    J6 << -J * Skew(Rp), J;
    JtJ->noalias() += J6.transpose() * J6;
  }
  return JtJ->allFinite();
}

bool BodyTracker::Refine(const RigidBody& body, const std::vector<BodyObservation>& obs,
                         bool drop_outliers, Rigid3d* world_from_body, Matrix6d* JtJ,
                         double* sum_r2, std::vector<int>* used) const {
  std::vector<int> use(obs.size());
  for (size_t i = 0; i < obs.size(); ++i) use[i] = static_cast<int>(i);
  Rigid3d P = *world_from_body;
  const double gate2 = opt_.reprojection_gate_px * opt_.reprojection_gate_px;
  for (int pass = 0; pass < 3; ++pass) {
    std::vector<double> r2(use.size(), 0.0);
    for (int it = 0; it <= opt_.refine_iterations; ++it) {
      Matrix6d H = Matrix6d::Zero();
      Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
      const Eigen::Matrix3d R = P.R();
      for (size_t k = 0; k < use.size(); ++k) {
        const BodyObservation& o = obs[use[k]];
        if (o.marker < 0 || o.marker >= static_cast<int>(body.markers.size())) return false;
        const Eigen::Vector3d Rp = R * body.markers[o.marker];
        Eigen::Vector2d r;
        Eigen::Matrix<double, 2, 3> J;
        if (!tracker_->Residual(o.camera, Rp + P.translation, o.uv, &r, &J)) return false;
        Eigen::Matrix<double, 2, 6> J6;
        J6 << -J * Skew(Rp), J;
        H.noalias() += J6.transpose() * J6;
        g += J6.transpose() * r;
        r2[k] = r.squaredNorm();
      }
      *JtJ = H;
      if (it == opt_.refine_iterations) break;
      const Eigen::Matrix<double, 6, 1> step = -H.ldlt().solve(g);
      if (!step.allFinite()) return false;
      P = Rigid3d(ExpMap(step.head<3>()) * P.rotation, P.translation + step.tail<3>());
      // Converged (well below the noise: 1e-9 m and rad): the evaluation pass.
      if (step.norm() < 1e-9) it = std::max(it, opt_.refine_iterations - 1);
    }
    // Outliers: drop the blobs above the gate and solve again.
    std::vector<int> keep;
    for (size_t k = 0; k < use.size(); ++k)
      if (!drop_outliers || r2[k] <= gate2) keep.push_back(use[k]);
    if (keep.size() == use.size() || pass == 2) {
      *sum_r2 = 0;
      for (double v : r2) *sum_r2 += v;
      break;
    }
    use = keep;
  }
  // At least 3 distinct markers (else the pose is not determined).
  std::vector<int> ms;
  for (int k : use) ms.push_back(obs[k].marker);
  std::sort(ms.begin(), ms.end());
  ms.erase(std::unique(ms.begin(), ms.end()), ms.end());
  if (ms.size() < 3 || !P.translation.allFinite() || !P.rotation.coeffs().allFinite()) return false;
  if ((P.translation - world_from_body->translation).norm() > 0.05) return false;  // diverged
  *world_from_body = P;
  *used = use;
  return true;
}

bool BodyTracker::FitAndGate(const RigidBody& body, const std::vector<Eigen::Vector3d>& points,
                             Hypothesis* h) const {
  while (h->markers.size() >= 3) {
    std::vector<Eigen::Vector3d> src, dst;
    for (size_t k = 0; k < h->markers.size(); ++k) {
      src.push_back(body.markers[h->markers[k]]);
      dst.push_back(points[h->points[k]]);
    }
    if (!FitRigid(src, dst, &h->pose)) return false;
    size_t worst = 0;
    double worst_d = -1, sum2 = 0;
    for (size_t k = 0; k < src.size(); ++k) {
      const double d = (h->pose * src[k] - dst[k]).norm();
      sum2 += d * d;
      if (d > worst_d) worst_d = d, worst = k;
    }
    h->rms = std::sqrt(sum2 / static_cast<double>(src.size()));
    if (worst_d <= opt_.fit_gate_m) return true;
    h->markers.erase(h->markers.begin() + static_cast<long>(worst));
    h->points.erase(h->points.begin() + static_cast<long>(worst));
  }
  return false;
}

bool BodyTracker::Search(int b, const std::vector<Eigen::Vector3d>& points,
                         const std::vector<uint8_t>& free, Hypothesis* best,
                         bool* ambiguous) const {
  const RigidBody& body = bodies_[b];
  const Eigen::MatrixXd& D = distances_[b];
  const int n = static_cast<int>(body.markers.size());
  const double tol = opt_.match_tolerance_m;
  std::vector<int> F;
  for (size_t a = 0; a < points.size(); ++a)
    if (free[a]) F.push_back(static_cast<int>(a));
  std::vector<Hypothesis> found;
  int tried = 0;
  for (size_t ia = 0; ia < F.size(); ++ia)
    for (size_t ib = ia + 1; ib < F.size(); ++ib) {
      const int pa = F[ia], pb = F[ib];
      const double dab = (points[pa] - points[pb]).norm();
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          if (i == j || std::abs(dab - D(i, j)) > tol) continue;
          for (int pc : F) {
            if (pc == pa || pc == pb) continue;
            const double dac = (points[pa] - points[pc]).norm();
            const double dbc = (points[pb] - points[pc]).norm();
            for (int k = 0; k < n; ++k) {
              if (k == i || k == j || std::abs(dac - D(i, k)) > tol ||
                  std::abs(dbc - D(j, k)) > tol)
                continue;
              if (++tried > kMaxSearchHypotheses) goto done;
              Hypothesis h;
              h.markers = {i, j, k};
              h.points = {pa, pb, pc};
              if (!FitAndGate(body, points, &h)) continue;
              // Every other marker near the triangle's pose.
              for (int m = 0; m < n; ++m) {
                if (m == i || m == j || m == k) continue;
                const Eigen::Vector3d x = h.pose * body.markers[m];
                int near = -1;
                double nd = opt_.fit_gate_m;
                for (int p : F) {
                  if (std::find(h.points.begin(), h.points.end(), p) != h.points.end()) continue;
                  const double d = (points[p] - x).norm();
                  if (d < nd) nd = d, near = p;
                }
                if (near >= 0) {
                  h.markers.push_back(m);
                  h.points.push_back(near);
                }
              }
              if (!FitAndGate(body, points, &h)) continue;
              // Canonical order (by marker) so equal assignments compare equal.
              std::vector<std::pair<int, int>> mp;
              for (size_t q = 0; q < h.markers.size(); ++q)
                mp.emplace_back(h.markers[q], h.points[q]);
              std::sort(mp.begin(), mp.end());
              for (size_t q = 0; q < mp.size(); ++q)
                h.markers[q] = mp[q].first, h.points[q] = mp[q].second;
              found.push_back(std::move(h));
            }
          }
        }
    }
done:
  if (found.empty()) return false;
  size_t bi = 0;
  for (size_t q = 1; q < found.size(); ++q)
    if (found[q].markers.size() > found[bi].markers.size() ||
        (found[q].markers.size() == found[bi].markers.size() && found[q].rms < found[bi].rms))
      bi = q;
  *best = found[bi];
  *ambiguous = false;
  for (const Hypothesis& h : found)
    if (h.markers.size() == best->markers.size() &&
        (h.markers != best->markers || h.points != best->points) && h.rms < 2 * best->rms + 0.0005)
      *ambiguous = true;
  return true;
}

void BodyTracker::Measure(int b, const Hypothesis& h, const TrackFrame& markers, BodyPose* pose) {
  const RigidBody& body = bodies_[b];
  std::vector<BodyObservation> obs;
  for (size_t k = 0; k < h.markers.size(); ++k) {
    const TrackedMarker& m = markers.markers[h.points[k]];
    for (size_t c = 0; c < m.cameras.size() && c < m.uv.size(); ++c)
      obs.push_back({h.markers[k], m.cameras[c], m.uv[c]});
  }
  pose->measured = true;
  pose->flags &= ~(kBodyLost | kBodyCoasting);
  pose->world_from_body_3d = h.pose;
  pose->world_from_body = h.pose;
  pose->markers = h.markers;
  pose->points = h.points;
  Matrix6d JtJ;
  double r2 = 0;
  std::vector<int> used;
  Rigid3d P = h.pose;
  if (Refine(body, obs, true, &P, &JtJ, &r2, &used)) {
    pose->world_from_body = P;
    const double dof = 2.0 * static_cast<double>(used.size()) - 6;
    if (dof > 0) {
      pooled_r2_ += r2;
      pooled_dof_ += dof;
    }
    pose->rms_px = std::sqrt(r2 / std::max<size_t>(1, used.size()));
    const double s = sigma_px();
    pose->covariance = s * s * JtJ.inverse();
    for (int k : used) pose->cameras.push_back(obs[k].camera);
    std::sort(pose->cameras.begin(), pose->cameras.end());
    pose->cameras.erase(std::unique(pose->cameras.begin(), pose->cameras.end()),
                        pose->cameras.end());
  } else {
    // The 3-D fit only: covariance from the markers' propagated ones is not
    // kept; flag it as not to be trusted.
    pose->flags |= kBodyAmbiguous;
    pose->covariance.setZero();
  }
  pose->std_pos_mm =
      std::sqrt(std::max(0.0, pose->covariance.bottomRightCorner<3, 3>().trace())) * 1e3;
  pose->std_rot_deg =
      std::sqrt(std::max(0.0, pose->covariance.topLeftCorner<3, 3>().trace())) * 180.0 / M_PI;
  State& s = states_[b];
  const int64_t dt = markers.trigger - s.last_trigger;
  if (s.seen && dt > 0 && s.misses <= opt_.max_coast_frames) {
    s.velocity = (pose->world_from_body.translation - s.pose.translation) / static_cast<double>(dt);
    s.omega = LogMap(pose->world_from_body.rotation * s.pose.rotation.conjugate()) /
              static_cast<double>(dt);
  } else {
    s.velocity.setZero();
    s.omega.setZero();
  }
  s.seen = true;
  s.misses = 0;
  s.pose = pose->world_from_body;
  s.last_trigger = markers.trigger;
  s.covariance = pose->covariance;
}

bool BodyTracker::OwnedByOther(int b, int track_id) const {
  for (const auto& o : owner_)
    if (o.first == track_id)
      return o.second != b && states_[o.second].misses <= opt_.max_coast_frames;
  return false;
}

void BodyTracker::Process(const TrackFrame& markers, BodyFrame* out) {
  const int B = static_cast<int>(bodies_.size());
  const int P = static_cast<int>(markers.markers.size());
  out->trigger = markers.trigger;
  out->bodies.assign(B, BodyPose());
  out->in_body.assign(P, 0);
  std::vector<Eigen::Vector3d> points;
  for (const TrackedMarker& m : markers.markers) points.push_back(m.position);
  std::vector<uint8_t> free(P, 1);
  // Per body, the points it may take: not another (not lost) body's tracks.
  std::vector<std::vector<uint8_t>> allowed(B, std::vector<uint8_t>(P, 1));
  for (int b = 0; b < B; ++b)
    for (int p = 0; p < P; ++p) allowed[b][p] = !OwnedByOther(b, markers.markers[p].id);
  std::vector<Hypothesis> hyp(B);
  std::vector<bool> found(B, false), ambiguous(B, false);

  // ---- 1. prediction: nearest (body marker, point) pairs first
  struct Cand {
    double d;
    int b, m, p;
  };
  std::vector<Cand> cands;
  std::vector<Rigid3d> predicted(B);
  for (int b = 0; b < B; ++b) {
    const State& s = states_[b];
    if (!s.seen || s.misses > opt_.max_coast_frames) continue;
    predicted[b] = Predict(s, markers.trigger);
    const double gate = opt_.predict_gate_m * (1 + 0.5 * s.misses);
    for (size_t m = 0; m < bodies_[b].markers.size(); ++m) {
      const Eigen::Vector3d x = predicted[b] * bodies_[b].markers[m];
      for (int p = 0; p < P; ++p) {
        if (!allowed[b][p]) continue;
        const double d = (points[p] - x).norm();
        if (d < gate) cands.push_back({d, b, static_cast<int>(m), p});
      }
    }
  }
  std::sort(cands.begin(), cands.end(), [](const Cand& a, const Cand& c) {
    return std::tie(a.d, a.b, a.m, a.p) < std::tie(c.d, c.b, c.m, c.p);
  });
  std::vector<int> point_taker(P, -1);
  std::vector<double> point_d(P, 0);
  std::vector<std::vector<uint8_t>> marker_taken(B);
  for (int b = 0; b < B; ++b) marker_taken[b].assign(bodies_[b].markers.size(), 0);
  for (const Cand& c : cands) {
    if (point_taker[c.p] >= 0) {
      // The point was as good a match for another body's marker: ambiguous.
      if (point_taker[c.p] != c.b && c.d < point_d[c.p] + 0.003) {
        ambiguous[c.b] = true;
        ambiguous[point_taker[c.p]] = true;
      }
      continue;
    }
    if (marker_taken[c.b][c.m]) continue;
    point_taker[c.p] = c.b;
    point_d[c.p] = c.d;
    marker_taken[c.b][c.m] = 1;
    hyp[c.b].markers.push_back(c.m);
    hyp[c.b].points.push_back(c.p);
  }
  for (int b = 0; b < B; ++b) {
    if (hyp[b].markers.size() < 3 || !FitAndGate(bodies_[b], points, &hyp[b])) {
      hyp[b] = Hypothesis();
      continue;
    }
    found[b] = true;
    for (int p : hyp[b].points) free[p] = 0;
  }
  // ---- 2. search for the others among the points left
  for (int b = 0; b < B; ++b) {
    if (found[b]) continue;
    stats_.searches++;
    bool amb = false;
    Hypothesis h;
    std::vector<uint8_t> avail(P);
    for (int p = 0; p < P; ++p) avail[p] = free[p] && allowed[b][p];
    if (!Search(b, points, avail, &h, &amb)) continue;
    const State& s = states_[b];
    if (s.seen && s.misses <= opt_.max_coast_frames) {
      // A body coasting must be found near its prediction.
      const Rigid3d pred = Predict(s, markers.trigger);
      if ((h.pose.translation - pred.translation).norm() > 0.05 * (1 + s.misses) ||
          Eigen::AngleAxisd(h.pose.rotation * pred.rotation.conjugate()).angle() > 0.35)
        continue;
    }
    if (h.markers.size() < 4) amb = true;
    hyp[b] = h;
    found[b] = true;
    ambiguous[b] = ambiguous[b] || amb;
    for (int p : h.points) free[p] = 0;
  }
  // ---- 3. refinement on the blobs; coasting and lost bodies
  for (int b = 0; b < B; ++b) {
    BodyPose& o = out->bodies[b];
    o.body = b;
    State& s = states_[b];
    if (found[b]) {
      o.flags = 0;
      Measure(b, hyp[b], markers, &o);
      for (int p : o.points) {
        const int id = markers.markers[p].id;
        auto it = std::find_if(owner_.begin(), owner_.end(),
                               [&](const std::pair<int, int>& e) { return e.first == id; });
        if (it == owner_.end())
          owner_.emplace_back(id, b);
        else
          it->second = b;
      }
      if (ambiguous[b]) o.flags |= kBodyAmbiguous;
      for (int p : o.points) out->in_body[p] = 1;
      stats_.measured++;
    } else {
      if (s.seen) s.misses++;
      if (s.seen && s.misses <= opt_.max_coast_frames) {
        o.flags = kBodyCoasting;
        o.world_from_body = Predict(s, markers.trigger);
        o.covariance = s.covariance;
        stats_.coasting++;
      } else {
        o.flags = kBodyLost;
        o.world_from_body = s.pose;
        stats_.lost++;
      }
      o.world_from_body_3d = o.world_from_body;
      o.std_pos_mm = std::sqrt(std::max(0.0, o.covariance.bottomRightCorner<3, 3>().trace())) * 1e3;
      o.std_rot_deg =
          std::sqrt(std::max(0.0, o.covariance.topLeftCorner<3, 3>().trace())) * 180.0 / M_PI;
    }
    if (o.flags & kBodyAmbiguous) stats_.ambiguous++;
  }
  // Forget the tracks of lost bodies.
  owner_.erase(std::remove_if(owner_.begin(), owner_.end(),
                              [&](const std::pair<int, int>& e) {
                                return states_[e.second].misses > opt_.max_coast_frames;
                              }),
               owner_.end());
  stats_.frames++;
}

}  // namespace vsn
