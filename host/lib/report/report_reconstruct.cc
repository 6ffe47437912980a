// The report's re-triangulation of the wand markers from the calibrated
// cameras, without labels (ReconstructForReport, report.h).
#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "host/lib/report/report.h"

namespace vsn {

namespace {

struct CamGeom {
  bool ok = false;
  const Camera* cam = nullptr;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d Rt = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero(), C = Eigen::Vector3d::Zero();

  bool Project(const Eigen::Vector3d& X, Eigen::Vector2d* uv) const {
    const Eigen::Vector3d pc = R * X + t;
    if (!(pc.z() > 1e-9)) return false;
    return cam->ImgFromCam(pc, uv) && uv->allFinite();
  }
  // The same with d(uv)/d(X) (the model's Jacobian times R).
  bool Project(const Eigen::Vector3d& X, Eigen::Vector2d* uv,
               Eigen::Matrix<double, 2, 3>* d_uv_d_X) const {
    const Eigen::Vector3d pc = R * X + t;
    if (!(pc.z() > 1e-9)) return false;
    Eigen::Matrix<double, 2, 3> J;
    if (!cam->ImgFromCam(pc, uv, &J) || !uv->allFinite() || !J.allFinite()) return false;
    *d_uv_d_X = J * R;
    return true;
  }
  // Pixels per radian near the axis (a bound's scale for cheap pre-checks).
  double focal = 0;
};

std::vector<CamGeom> CameraGeometry(const ReportCalibration& calib) {
  std::vector<CamGeom> g(calib.num_cameras);
  for (int i = 0; i < calib.num_cameras; ++i) {
    const ReportCamera& c = calib.cameras[i];
    if (!c.calibrated || !c.has_intrinsics) continue;
    g[i].ok = true;
    g[i].cam = &c.camera;
    g[i].R = c.cam_from_world.R();
    g[i].Rt = g[i].R.transpose();
    g[i].t = c.cam_from_world.translation;
    g[i].C = c.cam_from_world.Center();
    g[i].focal = c.camera.MeanFocal();
  }
  return g;
}

struct RayBlob {
  int cam;
  Eigen::Vector2d uv;
  Eigen::Vector3d dir;  // unit, world
};

// Gauss-Newton on the reprojection error of X over the member blobs
// (the camera models' Jacobians; 3 unknowns).
Eigen::Vector3d RefinePoint(const std::vector<CamGeom>& geo, const std::vector<RayBlob>& blobs,
                            const std::vector<int>& members, Eigen::Vector3d X) {
  for (int it = 0; it < 6; ++it) {
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    bool ok = true;
    for (int m : members) {
      Eigen::Vector2d p0;
      Eigen::Matrix<double, 2, 3> J;
      if (!geo[blobs[m].cam].Project(X, &p0, &J)) {
        ok = false;
        break;
      }
      const Eigen::Vector2d r = blobs[m].uv - p0;
      H += J.transpose() * J;
      g += J.transpose() * r;
    }
    if (!ok) break;
    const Eigen::Vector3d dx = (H + 1e-9 * Eigen::Matrix3d::Identity()).ldlt().solve(g);
    if (!dx.allFinite()) break;
    X += dx;
    if (dx.norm() < 1e-9 * std::max(1.0, X.norm())) break;
  }
  return X;
}

// How far the points a, b[, c] are from the wand's shape (metres): for 3
// markers the middle one's distances against L_AB and L_BC (either order) and
// the bend (AB + BC - AC); for 2 markers the length against L_AB. *length:
// the end-to-end distance.
double WandGeometryCost(const std::vector<Eigen::Vector3d>& pts, int a, int b, int c,
                        const WandSpec& wand, double* length) {
  if (c < 0) {
    *length = (pts[a] - pts[b]).norm();
    return std::fabs(*length - wand.L_AB);
  }
  const int idx[3] = {a, b, c};
  double best = 1e300;
  for (int mid = 0; mid < 3; ++mid) {
    const Eigen::Vector3d& m = pts[idx[mid]];
    const Eigen::Vector3d& e1 = pts[idx[(mid + 1) % 3]];
    const Eigen::Vector3d& e2 = pts[idx[(mid + 2) % 3]];
    const double d1 = (m - e1).norm(), d2 = (m - e2).norm(), ends = (e1 - e2).norm();
    const double bend = d1 + d2 - ends;
    const double fit = std::min(std::fabs(d1 - wand.L_AB) + std::fabs(d2 - wand.L_BC),
                                std::fabs(d2 - wand.L_AB) + std::fabs(d1 - wand.L_BC));
    if (fit + bend < best) {
      best = fit + bend;
      *length = ends;
    }
  }
  return best;
}

}  // namespace

ReportReconstruction ReconstructForReport(const ReportCalibration& calib, const Dataset& dataset,
                                          const ReportOptions& options) {
  // A pair of rays missing each other by more than this many tolerances
  // (as angle x focal length) is not projected.
  constexpr double kPreCheckMargin = 4.0;
  // An extended candidate whose mean error is below this many tolerances
  // settles its blobs: seeds of two of them are not extended again.
  constexpr double kSettledErr = 0.2;
  ReportReconstruction rec;
  const std::vector<CamGeom> geo = CameraGeometry(calib);
  double tol = options.match_tolerance_px;
  if (calib.reprojection_rms > 0) tol = std::max(tol, 6 * calib.reprojection_rms);
  const int M = calib.num_cameras;
  const auto& all = dataset.blobs;
  size_t begin = 0;
  while (begin < all.size()) {
    size_t end = begin;
    while (end < all.size() && all[end].frame == all[begin].frame) ++end;
    const int64_t frame = all[begin].frame;
    // Rays of this frame's blobs in calibrated cameras.
    std::vector<RayBlob> blobs;
    std::vector<std::vector<int>> by_cam(M);
    for (size_t k = begin; k < end; ++k) {
      const BlobObservation& b = all[k];
      if (b.camera < 0 || b.camera >= M || !geo[b.camera].ok) continue;
      const auto bearing = geo[b.camera].cam->CamFromImg(b.uv);
      if (!bearing) continue;
      by_cam[b.camera].push_back(static_cast<int>(blobs.size()));
      blobs.push_back({b.camera, b.uv, (geo[b.camera].Rt * *bearing).normalized()});
    }
    begin = end;
    // Two-view seeds: pairs of rays whose closest approach may reproject
    // within the tolerance, by a cheap bound (the miss between the rays as an
    // angle times the focal length, with a wide margin for distortion); the
    // projections are checked only for the seeds that get extended.
    struct Candidate {
      std::vector<int> members;
      Eigen::Vector3d X;
      double err;
      double cos_angle;  // of the seed pair's rays (nearer 0 = better conditioned)
    };
    std::vector<Candidate> seeds;
    for (size_t i = 0; i < blobs.size(); ++i) {
      for (size_t j = i + 1; j < blobs.size(); ++j) {
        const RayBlob &a = blobs[i], &b = blobs[j];
        if (a.cam == b.cam) continue;
        const Eigen::Vector3d w0 = geo[a.cam].C - geo[b.cam].C;
        const double bb = a.dir.dot(b.dir), d = a.dir.dot(w0), e = b.dir.dot(w0);
        const double den = 1 - bb * bb;
        if (den < 1e-10) continue;
        const double s = (bb * e - d) / den, t = (e - bb * d) / den;
        if (s <= 0 || t <= 0) continue;
        const Eigen::Vector3d Pa = geo[a.cam].C + s * a.dir, Pb = geo[b.cam].C + t * b.dir;
        const double half_miss = 0.5 * (Pa - Pb).norm();
        if (geo[a.cam].focal * half_miss / s > kPreCheckMargin * tol ||
            geo[b.cam].focal * half_miss / t > kPreCheckMargin * tol)
          continue;
        seeds.push_back({{static_cast<int>(i), static_cast<int>(j)}, 0.5 * (Pa + Pb), 0, bb});
      }
    }
    // Extended to every camera that agrees, the best-conditioned seeds first;
    // a seed whose two blobs already sit together in an extended candidate
    // that fits well would only find that candidate again (32 cameras: ~500
    // seeds per marker). Where it does not fit well (markers close together
    // in some images), every seed is extended and the greedy choice below
    // picks among them.
    std::sort(seeds.begin(), seeds.end(), [](const Candidate& x, const Candidate& y) {
      return std::fabs(x.cos_angle) < std::fabs(y.cos_angle);
    });
    std::vector<Candidate> cands;
    std::vector<char> settled(blobs.size(), 0);  // in a well-fitting extended candidate
    for (Candidate& c : seeds) {
      const int i = c.members[0], j = c.members[1];
      if (settled[i] && settled[j]) continue;  // both already in well-fitting points
      Eigen::Vector2d pa, pb;
      if (!geo[blobs[i].cam].Project(c.X, &pa) || !geo[blobs[j].cam].Project(c.X, &pb) ||
          (pa - blobs[i].uv).norm() > tol || (pb - blobs[j].uv).norm() > tol)
        continue;
      // Extended from the seed's point, then once more from the point refined
      // on those members (a seed's depth can be poor).
      const int cam_a = blobs[i].cam, cam_b = blobs[j].cam;
      auto extend = [&](const Eigen::Vector3d& X, Candidate* out) {
        out->members = {i, j};
        out->err = 0;
        for (int cam = 0; cam < M; ++cam) {
          Eigen::Vector2d p;
          if (by_cam[cam].empty() || !geo[cam].Project(X, &p)) continue;
          int best = -1;
          double best_e = tol;
          for (int k : by_cam[cam]) {
            const double ek = (p - blobs[k].uv).norm();
            if (ek <= best_e) {
              best_e = ek;
              best = k;
            }
          }
          if (cam == cam_a || cam == cam_b) {
            out->err += best >= 0 ? best_e : tol;
          } else if (best >= 0) {
            out->members.push_back(best);
            out->err += best_e;
          }
        }
        out->err /= out->members.size();
      };
      extend(c.X, &c);
      if (c.members.size() > 2) {
        const Eigen::Vector3d X = RefinePoint(geo, blobs, c.members, c.X);
        Candidate again = c;
        again.X = X;
        if (X.allFinite()) extend(X, &again);
        if (again.members.size() >= c.members.size()) c = std::move(again);
      }
      if (c.members.size() >= 3 && c.err <= kSettledErr * tol)
        for (int m : c.members) settled[m] = 1;
      cands.push_back(std::move(c));
    }
    std::sort(cands.begin(), cands.end(), [](const Candidate& x, const Candidate& y) {
      if (x.members.size() != y.members.size()) return x.members.size() > y.members.size();
      return x.err < y.err;
    });
    std::vector<char> used(blobs.size(), 0);
    std::vector<Eigen::Vector3d> frame_points;
    for (Candidate& c : cands) {
      // Blobs taken by a point accepted before leave the candidate (two
      // markers merged into one blob belong to one point); what remains is
      // accepted while it keeps two cameras and half of its members.
      const size_t had = c.members.size();
      c.members.erase(
          std::remove_if(c.members.begin(), c.members.end(), [&](int m) { return used[m] != 0; }),
          c.members.end());
      if (c.members.size() < 2 || 2 * c.members.size() < had) continue;
      for (int m : c.members) used[m] = 1;
      const Eigen::Vector3d X = RefinePoint(geo, blobs, c.members, c.X);
      std::vector<ReportResidual> res;
      bool ok = X.allFinite();
      for (int m : c.members) {
        Eigen::Vector2d p;
        if (!ok || !geo[blobs[m].cam].Project(X, &p)) {
          ok = false;
          break;
        }
        res.push_back({frame, blobs[m].cam, blobs[m].uv, blobs[m].uv - p,
                       static_cast<int>(rec.points.size())});
      }
      if (!ok) continue;
      rec.residuals.insert(rec.residuals.end(), res.begin(), res.end());
      rec.points.push_back(X);
      frame_points.push_back(X);
    }
    if (!frame_points.empty()) ++rec.frames_with_points;
    const int nm = dataset.wand.markers;
    const int np = static_cast<int>(frame_points.size());
    if (np >= nm && np <= 10 && dataset.wand.Length() > 0) {
      ++rec.wand_frames_tried;
      double best_cost = 1e300, best_len = 0;
      for (int a = 0; a < np; ++a)
        for (int b = a + 1; b < np; ++b)
          for (int c = (nm == 3 ? b + 1 : np); c < (nm == 3 ? np : np + 1); ++c) {
            double len = 0;
            const double cost =
                WandGeometryCost(frame_points, a, b, nm == 3 ? c : -1, dataset.wand, &len);
            if (cost < best_cost) {
              best_cost = cost;
              best_len = len;
            }
          }
      if (best_cost <= options.wand_gate * dataset.wand.Length())
        rec.wand_length_error.push_back(best_len - dataset.wand.Length());
    }
  }
  return rec;
}

}  // namespace vsn
