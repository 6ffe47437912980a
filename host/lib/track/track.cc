// Live 3-D tracking; see track.h for the pipeline.
#include "host/lib/track/track.h"

#include <ceres/jet.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <tuple>

#include <Eigen/Eigenvalues>

#include "host/lib/estimators/cost_functions.h"

namespace vsn {

namespace {

// Smallest eigenvalue of sum(I - d d^T) over the rays: 1 - cos(angle) for two
// rays, so this refuses rays closer than about 0.8 degrees (no depth).
constexpr double kMinRayConditioning = 1e-4;
// A point must be at least this far in front of every camera used (m).
constexpr double kMinDepth = 0.05;
// Free-running cameras: the recent points a track keeps for its velocity fit
// (besides the current one); a quadratic fit from kQuadraticFrom points on.
constexpr size_t kRecentPoints = 6;
constexpr size_t kQuadraticFrom = 5;

// Residual (predicted - observed, px) and its Jacobian with respect to the
// point, from the shared PointReprojection functor evaluated on jets.
template <typename Model>
bool ResidualJacobian(const Camera& camera, const PoseBlock& pose, const Eigen::Vector2d& uv,
                      const Eigen::Vector3d& x, Eigen::Vector2d* r,
                      Eigen::Matrix<double, 2, 3>* J) {
  using Jet = ceres::Jet<double, 3>;
  constexpr int kN = Model::kNumParams;
  std::array<Jet, kN> intrinsics;
  for (int i = 0; i < kN; ++i) intrinsics[i] = Jet(camera.params[i]);
  Jet q[4], t[3], p[3], res[2];
  for (int i = 0; i < 4; ++i) q[i] = Jet(pose.q[i]);
  for (int i = 0; i < 3; ++i) {
    t[i] = Jet(pose.t[i]);
    p[i] = Jet(x[i], i);
  }
  const PointReprojection<Model> functor(uv);
  if (!functor(intrinsics.data(), q, t, p, res)) return false;
  for (int k = 0; k < 2; ++k) {
    (*r)[k] = res[k].a;
    J->row(k) = res[k].v.transpose();
  }
  return r->allFinite() && J->allFinite();
}

}  // namespace

Tracker::Tracker(const std::vector<Camera>& cameras, const std::vector<Rigid3d>& cam_from_world,
                 const std::vector<bool>& usable, const TrackerOptions& options)
    : opt_(options) {
  const size_t M = cameras.size();
  cams_.resize(M);
  for (size_t i = 0; i < M; ++i) {
    Cam& c = cams_[i];
    c.usable = i < usable.size() && usable[i] && i < cam_from_world.size() &&
               static_cast<int>(cameras[i].params.size()) == CameraModelNumParams(cameras[i].model);
    c.camera = cameras[i];
    if (i < cam_from_world.size()) c.cam_from_world = cam_from_world[i];
    c.R_world_from_cam = c.cam_from_world.R().transpose();
    c.center = c.cam_from_world.Center();
    c.focal = c.usable ? std::max(1.0, c.camera.MeanFocal()) : 1.0;
  }
  cam_begin_.assign(M + 1, 0);
}

void Tracker::SetCameraEnabled(int c, bool enabled) {
  if (c >= 0 && c < num_cameras()) cams_[c].enabled = enabled;
}

void Tracker::SetCameraPose(int c, const Rigid3d& cam_from_world) {
  if (c < 0 || c >= num_cameras()) return;
  Cam& cam = cams_[c];
  cam.cam_from_world = cam_from_world;
  cam.R_world_from_cam = cam_from_world.R().transpose();
  cam.center = cam_from_world.Center();
}

bool Tracker::Ray(int c, const Eigen::Vector2d& uv, Eigen::Vector3d* ray) const {
  const auto b = cams_[c].camera.CamFromImg(uv);
  if (!b) return false;
  *ray = (cams_[c].R_world_from_cam * *b).normalized();
  return ray->allFinite();
}

bool Tracker::Project(int c, const Eigen::Vector3d& x, Eigen::Vector2d* uv) const {
  const Cam& cam = cams_[c];
  const Eigen::Vector3d p = cam.cam_from_world * x;
  if (!(p.z() > kMinDepth)) return false;
  if (!cam.camera.ImgFromCam(p, uv)) return false;
  return cam.camera.InImage(*uv);
}

bool Tracker::Residual(int c, const Eigen::Vector3d& x, const Eigen::Vector2d& uv,
                       Eigen::Vector2d* r, Eigen::Matrix<double, 2, 3>* J) const {
  if (!usable(c)) return false;
  const Cam& cam = cams_[c];
  if (!((cam.cam_from_world * x).z() > kMinDepth)) return false;
  const PoseBlock pose(cam.cam_from_world);
  return VisitCameraModel(cam.camera.model, [&](auto m) {
    return ResidualJacobian<decltype(m)>(cam.camera, pose, uv, x, r, J);
  });
}

bool Tracker::Refine(const std::vector<PointObservation>& obs, const std::vector<int>& use,
                     Eigen::Vector3d* x, Eigen::Matrix3d* JtJ, std::vector<double>* r2) const {
  Eigen::Vector3d X = *x;
  r2->assign(use.size(), 0.0);
  for (int it = 0; it <= opt_.refine_iterations; ++it) {
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    for (size_t k = 0; k < use.size(); ++k) {
      const PointObservation& o = obs[use[k]];
      const Cam& cam = cams_[o.camera];
      const PoseBlock pose(cam.cam_from_world);
      Eigen::Vector2d r;
      Eigen::Matrix<double, 2, 3> J;
      const bool ok = VisitCameraModel(cam.camera.model, [&](auto m) {
        return ResidualJacobian<decltype(m)>(cam.camera, pose, o.uv, X + o.shift, &r, &J);
      });
      if (!ok) return false;
      (*r2)[k] = r.squaredNorm();
      H += J.transpose() * J;
      g += J.transpose() * r;
    }
    *JtJ = H;
    // The last pass only evaluates the residuals and J^T J at the solution.
    if (it == opt_.refine_iterations) break;
    const Eigen::Vector3d step = H.ldlt().solve(g);
    if (!step.allFinite()) return false;
    X -= step;
    // Converged: go straight to the evaluation pass.
    if (step.norm() < 1e-10 * (1 + X.norm())) it = std::max(it, opt_.refine_iterations - 1);
  }
  if (!X.allFinite()) return false;
  *x = X;
  return true;
}

bool Tracker::Triangulate(const std::vector<PointObservation>& obs, Eigen::Vector3d* x,
                          double* rms_px, Eigen::Matrix3d* cov_per_px2,
                          std::vector<int>* kept) const {
  std::vector<int> use(obs.size());
  for (size_t i = 0; i < obs.size(); ++i) use[i] = static_cast<int>(i);
  const double gate2 = opt_.reprojection_gate_px * opt_.reprojection_gate_px;
  std::vector<double> r2;
  while (static_cast<int>(use.size()) >= std::max(2, opt_.min_cameras)) {
    // Linear: the point nearest to all rays, sum (I - d d^T) (X - C) = 0.
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    for (int i : use) {
      const Eigen::Vector3d& d = obs[i].ray;
      const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - d * d.transpose();
      A += P;
      b += P * (cams_[obs[i].camera].center - obs[i].shift);
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
    eig.computeDirect(A, Eigen::EigenvaluesOnly);
    if (!(eig.eigenvalues()[0] > kMinRayConditioning)) return false;
    Eigen::Vector3d X = A.ldlt().solve(b);
    bool in_front = X.allFinite();
    for (int i : use)
      in_front =
          in_front && (X + obs[i].shift - cams_[obs[i].camera].center).dot(obs[i].ray) > kMinDepth;
    Eigen::Matrix3d JtJ;
    if (in_front && Refine(obs, use, &X, &JtJ, &r2)) {
      const auto worst = std::max_element(r2.begin(), r2.end());
      if (*worst <= gate2) {
        double sum = 0;
        for (double v : r2) sum += v;
        *x = X;
        *rms_px = std::sqrt(sum / static_cast<double>(r2.size()));
        *cov_per_px2 = JtJ.inverse();
        *kept = use;
        return true;
      }
      use.erase(use.begin() + (worst - r2.begin()));
      continue;
    }
    // The linear point is behind a camera or cannot be projected: with two
    // rays nothing can be dropped; otherwise drop the ray farthest from it.
    if (use.size() <= 2 || !X.allFinite()) return false;
    size_t far = 0;
    double far_d = -1;
    for (size_t k = 0; k < use.size(); ++k) {
      const Eigen::Vector3d v = X + obs[use[k]].shift - cams_[obs[use[k]].camera].center;
      const double d = (v - v.dot(obs[use[k]].ray) * obs[use[k]].ray).norm() / (v.norm() + 1e-9);
      if (d > far_d) far_d = d, far = k;
    }
    use.erase(use.begin() + static_cast<long>(far));
  }
  return false;
}

bool Tracker::MakePoint(const std::vector<int>& blob_ids, Point* p,
                        const Eigen::Vector3d* velocity) {
  std::vector<PointObservation> obs(blob_ids.size());
  for (size_t k = 0; k < blob_ids.size(); ++k) {
    const Blob& b = blobs_[blob_ids[k]];
    obs[k].camera = b.camera;
    obs[k].uv = b.uv;
    obs[k].ray = b.ray;
    if (dt_ && velocity && opt_.time_shift) obs[k].shift = *velocity * (*dt_)[b.camera];
  }
  std::vector<int> kept;
  if (!Triangulate(obs, &p->x, &p->rms_px, &p->cov, &kept)) return false;
  stats_.cameras_dropped += static_cast<int64_t>(blob_ids.size() - kept.size());
  p->blobs.clear();
  for (int k : kept) p->blobs.push_back(blob_ids[k]);
  return true;
}

void Tracker::Predict(int64_t trigger, const std::vector<uint8_t>& present) {
  const int M = num_cameras();
  struct Cand {
    double d2;
    int track, blob;
  };
  std::vector<Cand> cands;
  for (int t = 0; t < static_cast<int>(tracks_.size()); ++t) {
    const Track& tr = tracks_[t];
    const double dk = static_cast<double>(trigger - tr.last_trigger);
    const Eigen::Vector3d pred = tr.position + tr.velocity * dk;
    const double gate = opt_.predict_gate_px * (1 + tr.misses);
    for (int c = 0; c < M; ++c) {
      if (!present[c] || !cams_[c].usable) continue;
      Eigen::Vector2d uv;
      const Eigen::Vector3d at =
          dt_ && opt_.time_shift ? Eigen::Vector3d(pred + tr.velocity * (*dt_)[c]) : pred;
      if (!Project(c, at, &uv)) continue;
      for (int b = cam_begin_[c]; b < cam_begin_[c + 1]; ++b) {
        const double d2 = (blobs_[b].uv - uv).squaredNorm();
        if (d2 < gate * gate) cands.push_back({d2, t, b});
      }
    }
  }
  std::sort(cands.begin(), cands.end(), [](const Cand& a, const Cand& b) {
    return std::tie(a.d2, a.track, a.blob) < std::tie(b.d2, b.track, b.blob);
  });
  std::vector<std::vector<int>> assigned(tracks_.size());
  std::vector<uint8_t> track_cam(tracks_.size() * M, 0);
  for (const Cand& c : cands) {
    Blob& b = blobs_[c.blob];
    uint8_t& tc = track_cam[static_cast<size_t>(c.track) * M + b.camera];
    if (b.used >= 0 || tc) continue;
    tc = 1;
    b.used = 0;  // claimed; the point index is set below
    assigned[c.track].push_back(c.blob);
  }
  for (int t = 0; t < static_cast<int>(tracks_.size()); ++t) {
    std::vector<int>& ids = assigned[t];
    for (int b : ids) blobs_[b].used = -1;
    if (static_cast<int>(ids.size()) < opt_.min_cameras) continue;
    Point p;
    if (!MakePoint(ids, &p, &tracks_[t].velocity)) continue;
    p.track = t;
    for (int b : p.blobs) blobs_[b].used = static_cast<int>(points_.size());
    points_.push_back(std::move(p));
  }
}

void Tracker::Discover(const std::vector<uint8_t>& present) {
  const int M = num_cameras();
  struct Hyp {
    int count;
    double err;
    std::vector<int> blobs;
  };
  std::vector<Hyp> hyps;
  const double gate = opt_.epipolar_gate_px;
  const double support_gate2 = 4 * opt_.reprojection_gate_px * opt_.reprojection_gate_px;
  for (int ci = 0; ci < M; ++ci) {
    if (!present[ci] || !cams_[ci].usable) continue;
    for (int cj = ci + 1; cj < M; ++cj) {
      if (!present[cj] || !cams_[cj].usable) continue;
      const Eigen::Vector3d w0 = cams_[ci].center - cams_[cj].center;
      for (int a = cam_begin_[ci]; a < cam_begin_[ci + 1]; ++a) {
        if (blobs_[a].used >= 0) continue;
        const Eigen::Vector3d& d1 = blobs_[a].ray;
        const double d = d1.dot(w0);
        for (int b = cam_begin_[cj]; b < cam_begin_[cj + 1]; ++b) {
          if (blobs_[b].used >= 0) continue;
          if (static_cast<int>(hyps.size()) >= opt_.max_hypotheses) break;
          // Closest points of the two rays Ci + s d1 and Cj + t d2.
          const Eigen::Vector3d& d2 = blobs_[b].ray;
          const double bb = d1.dot(d2);
          const double denom = 1 - bb * bb;
          if (denom < kMinRayConditioning) continue;
          const double e = d2.dot(w0);
          const double s = (bb * e - d) / denom;
          const double t = (e - bb * d) / denom;
          if (s < kMinDepth || t < kMinDepth) continue;
          const Eigen::Vector3d p1 = cams_[ci].center + s * d1;
          const Eigen::Vector3d p2 = cams_[cj].center + t * d2;
          const double dist = (p1 - p2).norm();
          // The gap as an angle at each camera, in that camera's pixels.
          const double ei = dist / s * cams_[ci].focal, ej = dist / t * cams_[cj].focal;
          // Free-running cameras: the marker may have moved between the two frames.
          const double moved =
              dt_ ? opt_.max_speed_per_trigger * std::abs((*dt_)[ci] - (*dt_)[cj]) : 0.0;
          if (ei > gate + moved / s * cams_[ci].focal || ej > gate + moved / t * cams_[cj].focal)
            continue;
          const Eigen::Vector3d X = 0.5 * (p1 + p2);
          Hyp h{2, ei + ej, {a, b}};
          for (int ck = 0; ck < M; ++ck) {
            if (ck == ci || ck == cj || !present[ck] || !cams_[ck].usable) continue;
            Eigen::Vector2d uv;
            if (!Project(ck, X, &uv)) continue;
            int best = -1;
            double best_d2 = support_gate2;
            for (int k = cam_begin_[ck]; k < cam_begin_[ck + 1]; ++k) {
              if (blobs_[k].used >= 0) continue;
              const double d2k = (blobs_[k].uv - uv).squaredNorm();
              if (d2k < best_d2) best_d2 = d2k, best = k;
            }
            if (best >= 0) {
              h.blobs.push_back(best);
              h.count++;
              h.err += std::sqrt(best_d2);
            }
          }
          hyps.push_back(std::move(h));
        }
      }
    }
  }
  std::sort(hyps.begin(), hyps.end(), [](const Hyp& a, const Hyp& b) {
    if (a.count != b.count) return a.count > b.count;
    if (a.err != b.err) return a.err < b.err;
    return a.blobs < b.blobs;
  });
  std::vector<int> ids;
  for (const Hyp& h : hyps) {
    if (blobs_[h.blobs[0]].used >= 0 || blobs_[h.blobs[1]].used >= 0) continue;
    ids.clear();
    for (int b : h.blobs)
      if (blobs_[b].used < 0) ids.push_back(b);
    if (static_cast<int>(ids.size()) < opt_.min_cameras) continue;
    Point p;
    if (!MakePoint(ids, &p)) continue;
    for (int b : p.blobs) blobs_[b].used = static_cast<int>(points_.size());
    points_.push_back(std::move(p));
  }
}

Eigen::Vector3d Tracker::FitVelocity(const Track& tr, int64_t trigger,
                                     const Eigen::Vector3d& x) const {
  // Least squares of position against tau = trigger_i - trigger, this frame
  // at tau = 0: a line, or a parabola from kQuadraticFrom points on; the
  // velocity is the slope at tau = 0.
  const size_t n = tr.recent.size() + 1;
  if (n < 2) return Eigen::Vector3d::Zero();
  const int k = n >= kQuadraticFrom ? 3 : 2;
  Eigen::Matrix3d AtA = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d AtP = Eigen::Matrix3d::Zero();  // rows: basis, columns: x, y, z
  auto add = [&](double tau, const Eigen::Vector3d& p) {
    const Eigen::Vector3d a(1.0, tau, tau * tau);
    AtA.topLeftCorner(k, k) += a.head(k) * a.head(k).transpose();
    AtP.topRows(k) += a.head(k) * p.transpose();
  };
  for (const auto& e : tr.recent) add(static_cast<double>(e.first - trigger), e.second - x);
  add(0.0, Eigen::Vector3d::Zero());
  Eigen::Matrix3d coef = Eigen::Matrix3d::Zero();
  if (k == 3)
    coef = AtA.ldlt().solve(AtP);
  else
    coef.topRows(2) = AtA.topLeftCorner(2, 2).ldlt().solve(AtP.topRows(2));
  const Eigen::Vector3d v = coef.row(1).transpose();
  return v.allFinite() ? v : Eigen::Vector3d::Zero();
}

void Tracker::Process(int64_t trigger, const std::vector<uint8_t>& present_in,
                      const std::vector<std::vector<Eigen::Vector2d>>& uv, TrackFrame* out,
                      const std::vector<double>* dt) {
  const int M = num_cameras();
  dt_ = dt && static_cast<int>(dt->size()) >= M ? dt : nullptr;
  std::vector<uint8_t> present(M, 0);
  out->trigger = trigger;
  out->cameras_present = 0;
  out->tentative = 0;
  out->markers.clear();
  // ---- 1. bearings ---------------------------------------------------------
  blobs_.clear();
  points_.clear();
  for (int c = 0; c < M; ++c) {
    cam_begin_[c] = static_cast<int>(blobs_.size());
    present[c] = c < static_cast<int>(present_in.size()) && present_in[c] &&
                 c < static_cast<int>(uv.size()) && cams_[c].usable && cams_[c].enabled;
    if (!present[c]) continue;
    out->cameras_present++;
    for (const Eigen::Vector2d& p : uv[c]) {
      Eigen::Vector3d ray;
      if (!p.allFinite() || !Ray(c, p, &ray)) continue;
      blobs_.push_back({c, p, ray, -1});
    }
  }
  cam_begin_[M] = static_cast<int>(blobs_.size());
  for (Track& t : tracks_) t.updated = false;

  // ---- 2. tracks' predictions, 3. discovery on the blobs left ---------------
  Predict(trigger, present);
  Discover(present);

  // ---- 5. identities: discovered points join lost tracks, or start new ones --
  std::vector<uint8_t> has_point(tracks_.size(), 0);
  for (const Point& p : points_)
    if (p.track >= 0) has_point[p.track] = 1;
  struct Link {
    double d;
    int point, track;
  };
  std::vector<Link> links;
  for (int i = 0; i < static_cast<int>(points_.size()); ++i) {
    if (points_[i].track >= 0) continue;
    for (int t = 0; t < static_cast<int>(tracks_.size()); ++t) {
      if (has_point[t]) continue;
      const Track& tr = tracks_[t];
      const Eigen::Vector3d pred =
          tr.position + tr.velocity * static_cast<double>(trigger - tr.last_trigger);
      const double d = (points_[i].x - pred).norm();
      if (d < opt_.relink_gate_m * (1 + tr.misses)) links.push_back({d, i, t});
    }
  }
  std::sort(links.begin(), links.end(), [](const Link& a, const Link& b) {
    return std::tie(a.d, a.point, a.track) < std::tie(b.d, b.point, b.track);
  });
  for (const Link& l : links) {
    if (points_[l.point].track >= 0 || has_point[l.track]) continue;
    points_[l.point].track = l.track;
    has_point[l.track] = 1;
  }
  for (Point& p : points_) {
    if (p.track >= 0) continue;
    Track t;
    t.position = p.x;
    t.velocity.setZero();
    t.last_trigger = trigger;
    p.track = static_cast<int>(tracks_.size());
    tracks_.push_back(t);
    stats_.tracks_started++;
  }

  // ---- update the tracks with their points ----------------------------------
  std::vector<int> point_of(tracks_.size(), -1);
  for (int i = 0; i < static_cast<int>(points_.size()); ++i) point_of[points_[i].track] = i;
  for (int t = 0; t < static_cast<int>(tracks_.size()); ++t) {
    Track& tr = tracks_[t];
    const int i = point_of[t];
    if (i < 0) {
      tr.hits = 0;
      tr.misses++;
      continue;
    }
    Point& p = points_[i];
    const int64_t dk = trigger - tr.last_trigger;
    if (dt_) {
      // Free-running cameras: the velocity from the recent points and this
      // one, the point solved again with it (the same blobs).
      if (tr.age > 0) {
        const Eigen::Vector3d v = FitVelocity(tr, trigger, p.x);
        Point q;
        if (opt_.time_shift && MakePoint(p.blobs, &q, &v)) {
          p.x = q.x;
          p.rms_px = q.rms_px;
          p.cov = q.cov;
          p.blobs = q.blobs;
        }
        tr.velocity = FitVelocity(tr, trigger, p.x);
      } else {
        tr.velocity.setZero();
        tr.recent.clear();
      }
      tr.recent.emplace_back(trigger, p.x);
      if (tr.recent.size() > kRecentPoints) tr.recent.erase(tr.recent.begin());
    } else {
      tr.velocity = tr.age > 0 && dk > 0 ? Eigen::Vector3d((p.x - tr.position) / dk)
                                         : Eigen::Vector3d::Zero();
    }
    tr.position = p.x;
    tr.last_trigger = trigger;
    tr.hits++;
    tr.misses = 0;
    tr.age++;
    tr.updated = true;
    if (tr.id < 0 && tr.hits >= opt_.confirm_frames) {
      tr.id = next_id_++;
      stats_.tracks_confirmed++;
    }
    if (tr.id < 0) {
      out->tentative++;
      continue;
    }
    TrackedMarker m;
    m.id = tr.id;
    m.position = p.x;
    m.velocity = tr.velocity;
    m.rms_px = p.rms_px;
    m.cov_per_px2 = p.cov;
    m.age = tr.age;
    std::vector<int> by_camera = p.blobs;
    std::sort(by_camera.begin(), by_camera.end(),
              [&](int a, int b) { return blobs_[a].camera < blobs_[b].camera; });
    for (int b : by_camera) {
      m.cameras.push_back(blobs_[b].camera);
      m.uv.push_back(blobs_[b].uv);
    }
    out->markers.push_back(std::move(m));
  }
  std::sort(out->markers.begin(), out->markers.end(),
            [](const TrackedMarker& a, const TrackedMarker& b) { return a.id < b.id; });

  // ---- drop dead tracks: tentative at their first miss, confirmed after coasting
  size_t w = 0;
  for (size_t t = 0; t < tracks_.size(); ++t) {
    const Track& tr = tracks_[t];
    const bool dead = tr.misses > 0 && (tr.id < 0 || tr.misses > opt_.max_coast_frames);
    if (dead && tr.id >= 0) stats_.tracks_lost++;
    if (!dead) tracks_[w++] = tr;
  }
  tracks_.resize(w);

  out->points = static_cast<int>(points_.size());
  out->unused_blobs = 0;
  for (const Blob& b : blobs_) out->unused_blobs += b.used < 0;
  stats_.frames++;
  stats_.markers_out += static_cast<int64_t>(out->markers.size());
  dt_ = nullptr;
}

}  // namespace vsn
