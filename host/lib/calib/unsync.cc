#include "host/lib/calib/unsync.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>

#include <ceres/ceres.h>
#include <ceres/covariance.h>
#include <ceres/manifold.h>
#include <ceres/rotation.h>
#include <ceres/sphere_manifold.h>

#include <Eigen/Eigenvalues>

#include "host/lib/camera/camera_models.h"
#include "host/lib/estimators/cost_functions.h"
#include "host/lib/calib/wand_id.h"

namespace vsn {

namespace {

// One labelled full-wand view of a camera: its frame, board time, markers
// (pixels) and their unit bearings.
struct View {
  int64_t frame = 0;
  double t = 0;
  std::array<Eigen::Vector2d, 3> uv;
  std::array<Eigen::Vector3d, 3> bearing;
};

// Per camera: its views in time order, and every frame's (frame, t, first
// row) for nearest-frame pairing.
struct CameraTimes {
  std::vector<View> views;
  std::vector<int64_t> frames;                  // distinct frames with rows, increasing
  std::vector<double> times;                    // their t
  std::vector<std::pair<size_t, size_t>> rows;  // [first, last) rows of ds.blobs
  double t_min = 0, t_max = 0;
};

std::vector<CameraTimes> GatherTimes(const Dataset& ds, const WandObservations& w) {
  const int m = static_cast<int>(ds.cameras.size());
  std::vector<CameraTimes> out(m);
  std::map<std::pair<int64_t, int>, double> time_of;
  ForEachCameraFrame(ds.blobs, [&](int64_t frame, int camera, size_t i, size_t j) {
    CameraTimes& c = out[camera];
    c.frames.push_back(frame);
    c.times.push_back(ds.blobs[i].t);
    c.rows.push_back({i, j});
    time_of[{frame, camera}] = ds.blobs[i].t;
  });
  for (size_t i = 0; i + static_cast<size_t>(w.num_markers) <= w.obs.size();) {
    const MarkerObservation& o = w.obs[i];
    View v;
    v.frame = o.frame;
    v.t = time_of[{o.frame, o.camera}];
    bool ok = true;
    for (int k = 0; k < 3; ++k) {
      const MarkerObservation& ok_obs = w.obs[i + k];
      if (ok_obs.frame != o.frame || ok_obs.camera != o.camera || ok_obs.marker != k) ok = false;
    }
    if (!ok) {
      ++i;
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      v.uv[k] = w.obs[i + k].uv;
      const auto b = ds.cameras[o.camera].CamFromImg(v.uv[k]);
      if (!b)
        ok = false;
      else
        v.bearing[k] = *b;
    }
    if (ok) out[o.camera].views.push_back(v);
    i += 3;
  }
  for (CameraTimes& c : out) {
    std::sort(c.views.begin(), c.views.end(),
              [](const View& a, const View& b) { return a.t < b.t; });
    if (!c.times.empty()) {
      c.t_min = *std::min_element(c.times.begin(), c.times.end());
      c.t_max = *std::max_element(c.times.begin(), c.times.end());
    }
  }
  return out;
}

// Least-squares line t = a + P frame through a camera's rows.
void FitLine(const CameraTimes& c, double* a, double* P) {
  const size_t n = c.frames.size();
  if (n < 2) {
    *a = n ? c.times[0] : 0;
    *P = 0.01;
    return;
  }
  double mf = 0, mt = 0;
  for (size_t i = 0; i < n; ++i) {
    mf += static_cast<double>(c.frames[i] - c.frames[0]);
    mt += c.times[i] - c.times[0];
  }
  mf /= n;
  mt /= n;
  double sff = 0, sft = 0;
  for (size_t i = 0; i < n; ++i) {
    const double df = static_cast<double>(c.frames[i] - c.frames[0]) - mf;
    sff += df * df;
    sft += df * (c.times[i] - c.times[0] - mt);
  }
  *P = sff > 0 ? sft / sff : 0.01;
  *a = c.times[0] + mt - *P * (mf + static_cast<double>(c.frames[0]));
}

// Camera c's view interpolated linearly to its own time tc (consecutive
// frames around it, both seen whole). False when there are none.
bool InterpolateView(const CameraTimes& c, double tc, View* out) {
  const auto& v = c.views;
  auto it =
      std::upper_bound(v.begin(), v.end(), tc, [](double t, const View& x) { return t < x.t; });
  if (it == v.begin() || it == v.end()) return false;
  const View& b = *it;
  const View& a = *(it - 1);
  if (b.frame != a.frame + 1 || !(b.t > a.t)) return false;
  const double w = (tc - a.t) / (b.t - a.t);
  out->frame = a.frame;
  out->t = tc;
  for (int k = 0; k < 3; ++k) {
    out->uv[k] = (1 - w) * a.uv[k] + w * b.uv[k];
    out->bearing[k] = ((1 - w) * a.bearing[k] + w * b.bearing[k]).normalized();
  }
  return true;
}

// Algebraic epipolar error of the views of `base` (sample) against camera
// c's interpolated to base time - delta: the smallest eigenvalue of the
// linear 8-point system over the second smallest; n = frames matched.
double EpipolarCost(const std::vector<const View*>& sample, const CameraTimes& c, double delta,
                    int* n) {
  // Hartley's normalized 8-point on the image-plane coordinates (bearing
  // x/z, y/z), each camera's set centred and scaled to mean distance sqrt 2:
  // the algebraic error is then comparable between candidates.
  std::vector<Eigen::Vector2d> xb, xc;
  View iv;
  *n = 0;
  for (const View* b : sample) {
    if (!InterpolateView(c, b->t - delta, &iv)) continue;
    bool ok = true;
    for (int k = 0; k < 3; ++k) ok = ok && b->bearing[k].z() > 1e-3 && iv.bearing[k].z() > 1e-3;
    if (!ok) continue;
    ++*n;
    for (int k = 0; k < 3; ++k) {
      xb.push_back(b->bearing[k].head<2>() / b->bearing[k].z());
      xc.push_back(iv.bearing[k].head<2>() / iv.bearing[k].z());
    }
  }
  if (*n < 4) return 1e9;
  auto normalize = [](std::vector<Eigen::Vector2d>* x) {
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& p : *x) mean += p;
    mean /= static_cast<double>(x->size());
    double d = 0;
    for (const auto& p : *x) d += (p - mean).norm();
    d /= static_cast<double>(x->size());
    const double s = d > 0 ? std::sqrt(2.0) / d : 1.0;
    for (auto& p : *x) p = s * (p - mean);
  };
  normalize(&xb);
  normalize(&xc);
  Eigen::Matrix<double, 9, 9> AtA = Eigen::Matrix<double, 9, 9>::Zero();
  for (size_t i = 0; i < xb.size(); ++i) {
    const Eigen::Vector3d a(xb[i].x(), xb[i].y(), 1), b(xc[i].x(), xc[i].y(), 1);
    Eigen::Matrix<double, 9, 1> row;
    for (int r = 0; r < 3; ++r)
      for (int q = 0; q < 3; ++q) row[3 * r + q] = a[r] * b[q];
    AtA.selfadjointView<Eigen::Lower>().rankUpdate(row);
  }
  AtA = AtA.selfadjointView<Eigen::Lower>();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 9, 9>> es(AtA, Eigen::EigenvaluesOnly);
  // Per degree of freedom of the fit (8 parameters).
  return std::max(0.0, es.eigenvalues()[0]) / std::max(1.0, static_cast<double>(xb.size()) - 8);
}

}  // namespace

bool CoarseOffsets(const Dataset& ds, const WandObservations& views, int reference,
                   const UnsyncOptions& options, std::vector<ClockMap>* clocks,
                   std::vector<double>* costs, std::string* error) {
  const int m = static_cast<int>(ds.cameras.size());
  const std::vector<CameraTimes> cams = GatherTimes(ds, views);
  double a = 0, P = 0;
  FitLine(cams[reference], &a, &P);
  if (!(P > 0)) {
    if (error) *error = "the reference camera's frame times do not increase";
    return false;
  }
  clocks->assign(m, ClockMap());
  costs->assign(m, -1);
  (*clocks)[reference].ok = true;
  (*costs)[reference] = 0;
  // Relates camera c to a placed camera b: t_b = t_c + delta.
  auto search = [&](int b, int c, double* delta, double* cost, int* matched) {
    const CameraTimes& B = cams[b];
    const CameraTimes& C = cams[c];
    if (B.views.size() < 2 || C.views.size() < 2) return false;
    std::vector<const View*> sample;
    const size_t ns = std::min<size_t>(B.views.size(), options.coarse_max_frames);
    for (size_t i = 0; i < ns; ++i) sample.push_back(&B.views[i * B.views.size() / ns]);
    const double dur_b = B.t_max - B.t_min, dur_c = C.t_max - C.t_min;
    const double need = options.min_overlap * std::min(dur_b, dur_c);
    double best = 1e300, best_d = 0;
    int best_n = 0;
    auto try_delta = [&](double d) {
      const double overlap = std::min(B.t_max, C.t_max + d) - std::max(B.t_min, C.t_min + d);
      if (overlap < need) return;
      int n = 0;
      const double e = EpipolarCost(sample, C, d, &n);
      if (n < options.min_common_frames) return;
      if (e < best) {
        best = e;
        best_d = d;
        best_n = n;
      }
    };
    const double lo = B.t_min - C.t_max, hi = B.t_max - C.t_min;
    for (double d = lo; d <= hi; d += P) try_delta(d);
    if (best_n == 0) return false;
    const double centre = best_d;
    for (int i = -20; i <= 20; ++i) try_delta(centre + i * P / 20);
    *delta = best_d;
    *cost = best;
    *matched = best_n;
    return true;
  };
  bool progress = true;
  while (progress) {
    progress = false;
    for (int c = 0; c < m; ++c) {
      if ((*clocks)[c].ok) continue;
      // The reference first, else the placed camera with most matches.
      double best_cost = 0, best_delta = 0;
      int best_n = 0, best_b = -1;
      for (int b = 0; b < m; ++b) {
        if (b == c || !(*clocks)[b].ok) continue;
        if (best_b == reference) break;
        double d = 0, e = 0;
        int n = 0;
        if (!search(b, c, &d, &e, &n)) continue;
        if (b == reference || n > best_n) {
          best_b = b;
          best_n = n;
          best_delta = d;
          best_cost = e;
        }
        if (b == reference) break;
      }
      if (best_b < 0) continue;
      const ClockMap& cb = (*clocks)[best_b];
      // t_ref = (1 + r_b)(t_c + delta) + o_b, with r_b = 0 at this stage.
      (*clocks)[c].offset_s = cb.offset_s + best_delta;
      (*clocks)[c].rate = 0;
      (*clocks)[c].ok = true;
      (*costs)[c] = best_cost;
      progress = true;
    }
  }
  return true;
}

Dataset PairToReference(const Dataset& ds, const WandObservations& views, int reference,
                        const std::vector<ClockMap>& clocks, bool interpolate) {
  const std::vector<CameraTimes> cams = GatherTimes(ds, views);
  Dataset d;
  d.cameras = ds.cameras;
  d.wand = ds.wand;
  d.has_triangle = ds.has_triangle;
  d.triangle = ds.triangle;
  d.triangle_blobs = ds.triangle_blobs;
  d.points = ds.points;
  double a = 0, P = 0;
  FitLine(cams[reference], &a, &P);
  const CameraTimes& R = cams[reference];
  for (const auto& [first, last] : R.rows)
    for (size_t i = first; i < last; ++i) {
      BlobObservation b = ds.blobs[i];
      b.t = 0;
      d.blobs.push_back(b);
    }
  if (!R.frames.empty() && P > 0) {
    const int64_t k0 = R.frames.front(), k1 = R.frames.back();
    for (int c = 0; c < static_cast<int>(cams.size()); ++c) {
      if (c == reference || !clocks[c].ok) continue;
      const CameraTimes& C = cams[c];
      for (int64_t k = k0; k <= k1; ++k) {
        const double t_ref = a + P * static_cast<double>(k);
        const double tc = (t_ref - clocks[c].offset_s) / (1.0 + clocks[c].rate);
        if (interpolate) {
          View v;
          if (!InterpolateView(C, tc, &v)) continue;
          for (int mk = 0; mk < 3; ++mk) {
            BlobObservation b;
            b.frame = k;
            b.camera = c;
            b.uv = v.uv[mk];
            if (ds.cameras[c].InImage(b.uv)) d.blobs.push_back(b);
          }
        } else {
          auto it = std::lower_bound(C.times.begin(), C.times.end(), tc);
          size_t best = C.times.size();
          double gap = 1e300;
          for (auto j : {it - C.times.begin() - 1, it - C.times.begin()}) {
            if (j < 0 || j >= static_cast<long>(C.times.size())) continue;
            if (std::abs(C.times[j] - tc) < gap) {
              gap = std::abs(C.times[j] - tc);
              best = static_cast<size_t>(j);
            }
          }
          if (best == C.times.size() || gap > 0.5 * P) continue;
          for (size_t i = C.rows[best].first; i < C.rows[best].second; ++i) {
            BlobObservation b = ds.blobs[i];
            b.frame = k;
            b.t = 0;
            d.blobs.push_back(b);
          }
        }
      }
    }
  }
  SortByCameraFrame(&d.blobs);
  return d;
}

namespace {

// Uniform cubic B-spline weights of the control points j-1, j, j+1, j+2 at
// u in [0, 1) of segment j.
template <typename T>
void BSplineWeights(const T& u, T w[4]) {
  const T u2 = u * u, u3 = u2 * u, v = T(1) - u;
  w[0] = v * v * v / T(6);
  w[1] = (T(3) * u3 - T(6) * u2 + T(4)) / T(6);
  w[2] = (T(-3) * u3 + T(3) * u2 + T(3) * u + T(1)) / T(6);
  w[3] = u3 / T(6);
}

// Marker `s` (distance from A, m) of the wand on the spline: the blended
// point plus s times the blended direction, normalised (the wand keeps its
// length between control points).
template <typename T>
void SplineMarker(const T* const c[4], const T w[4], double s, T marker[3]) {
  T d[3];
  for (int i = 0; i < 3; ++i) {
    marker[i] = T(0);
    d[i] = T(0);
    for (int k = 0; k < 4; ++k) {
      marker[i] += w[k] * c[k][i];
      d[i] += w[k] * c[k][3 + i];
    }
  }
  const T norm = ceres::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  for (int i = 0; i < 3; ++i) marker[i] += T(s) * d[i] / norm;
}

// Observation of marker `offset` by a camera at its frame time t_c:
// corrected time t_c + o' + r (t_c - t_bar) (clock block [o', r]; the
// reference camera's clock and pose are held at zero and the identity), in
// segment j of the knot grid: u = (t_c - tau_j + o' + r (t_c - t_bar)) / h.
template <typename Model>
struct SplineMarkerReprojection {
  std::array<double, Model::kNumParams> intrinsics;
  Eigen::Vector2d uv;
  double offset = 0;   // marker distance from A (m)
  double dt_seg = 0;   // t_c - tau_j (s)
  double dt_bar = 0;   // t_c - t_bar (s)
  double spacing = 0;  // h (s)

  template <typename T>
  bool operator()(const T* q, const T* t, const T* clock, const T* c0, const T* c1, const T* c2,
                  const T* c3, T* residuals) const {
    const T u = (T(dt_seg) + clock[0] + clock[1] * T(dt_bar)) / T(spacing);
    T w[4];
    BSplineWeights(u, w);
    const T* c[4] = {c0, c1, c2, c3};
    T marker[3];
    SplineMarker(c, w, offset, marker);
    T p_cam[3];
    ceres::UnitQuaternionRotatePoint(q, marker, p_cam);
    for (int i = 0; i < 3; ++i) p_cam[i] += t[i];
    T in[Model::kNumParams];
    for (int i = 0; i < Model::kNumParams; ++i) in[i] = T(intrinsics[i]);
    T px[2];
    if (!Model::ImgFromCam(in, p_cam, px)) return false;
    residuals[0] = px[0] - T(uv.x());
    residuals[1] = px[1] - T(uv.y());
    return true;
  }
};

// Motion prior: the second difference of a wand marker (point + s dir) over
// three consecutive control points (the spline's acceleration times h^2),
// divided by its std (m) and times the pixel sigma. It only holds the
// spline where few cameras see the wand; the trajectory is fixed by the
// observations, several per control point.
struct SecondDifferencePrior {
  double s = 0;       // marker distance from A (m)
  double weight = 0;  // sigma_px / std (px per m)

  template <typename T>
  bool operator()(const T* n0, const T* n1, const T* n2, T* residuals) const {
    for (int i = 0; i < 3; ++i) {
      const T x0 = n0[i] + T(s) * n0[3 + i], x1 = n1[i] + T(s) * n1[3 + i],
              x2 = n2[i] + T(s) * n2[3 + i];
      residuals[i] = T(weight) * (x0 - T(2) * x1 + x2);
    }
    return true;
  }
};

struct Obs {
  int camera = 0;
  int64_t frame = 0;  // the camera's own frame
  double t = 0;       // its board time
  int marker = 0;
  Eigen::Vector2d uv;
  bool inlier = true;
  int64_t segment = 0;  // knot grid segment j (control points j-1..j+2)
  bool placed = false;  // its control points exist
};

}  // namespace

bool CalibrateUnsynchronized(const Dataset& ds, const CalibrateOptions& options,
                             const UnsyncOptions& unsync, CalibrationResult* result,
                             UnsyncReport* report, std::string* error) {
  const int m = static_cast<int>(ds.cameras.size());
  const int ref = options.reference_camera;
  if (!ds.has_time) {
    if (error)
      *error =
          "--unsynchronized needs the frame times: blobs.csv has no t column "
          "(header frame,camera,u,v,t)";
    return false;
  }
  if (ds.wand.markers != 3) {
    if (error) *error = "--unsynchronized needs a 3-marker wand";
    return false;
  }
  if (ref < 0 || ref >= m) {
    if (error) *error = "reference camera out of range";
    return false;
  }
  if (!(unsync.knot_frames >= 1)) {
    if (error) *error = "the spline's knot spacing must be at least one frame";
    return false;
  }
  UnsyncReport rep;
  WandIdStats stats;
  const WandObservations views = IdentifyWandForNoise(ds, options.wand_id, &stats);
  const std::vector<CameraTimes> cams = GatherTimes(ds, views);
  double a = 0, P = 0;
  FitLine(cams[ref], &a, &P);
  rep.period_s = P;
  if (!CoarseOffsets(ds, views, ref, unsync, &rep.coarse, &rep.coarse_cost, error)) return false;
  if (options.verbose)
    for (int c = 0; c < m; ++c)
      std::fprintf(stderr, "unsync: cam%d coarse offset %+.6f s (%s, cost %.3g)\n", c,
                   rep.coarse[c].offset_s, rep.coarse[c].ok ? "ok" : "none", rep.coarse_cost[c]);

  // Initial calibration on the pairs with the reference grid.
  const Dataset paired = PairToReference(ds, views, ref, rep.coarse, !unsync.nearest_only);
  CalibrationResult init;
  if (!Calibrate(paired, options, &init, error)) return false;
  for (int c = 0; c < m; ++c) {
    if (!rep.coarse[c].ok && init.cameras[c].calibrated) {
      init.cameras[c].calibrated = false;
      init.cameras[c].reason = "no time offset found (too few frames shared with placed cameras)";
    }
    init.cameras[c].has_time = rep.coarse[c].ok;
    init.cameras[c].time_offset_s = rep.coarse[c].offset_s;
  }
  if (unsync.nearest_only || !init.usable) {
    *result = std::move(init);
    if (report) *report = rep;
    return true;
  }
  const BundleState& st = init.state;

  // Cameras, clocks [o', r] about each camera's mean time.
  std::vector<PoseBlock> poses(m);
  std::vector<std::array<double, 2>> clock(m, std::array<double, 2>{0, 0});
  std::vector<double> t_bar(m, 0);
  std::vector<char> active(m, 0);
  for (int c = 0; c < m; ++c) {
    active[c] = init.cameras[c].calibrated && rep.coarse[c].ok && st.camera_active[c];
    if (!active[c]) continue;
    poses[c] = c == ref ? PoseBlock() : PoseBlock(st.cam_from_ref[c]);
    if (c == ref) continue;
    const CameraTimes& C = cams[c];
    t_bar[c] = 0.5 * (C.t_min + C.t_max);
    clock[c] = {rep.coarse[c].offset_s + rep.coarse[c].rate * t_bar[c], rep.coarse[c].rate};
  }
  auto corrected = [&](int c, double t) { return t + clock[c][0] + clock[c][1] * (t - t_bar[c]); };
  std::vector<Obs> obs;
  double tau_min = 1e300, tau_max = -1e300;
  for (int c = 0; c < m; ++c) {
    if (!active[c]) continue;
    for (const View& v : cams[c].views) {
      tau_min = std::min(tau_min, corrected(c, v.t));
      tau_max = std::max(tau_max, corrected(c, v.t));
      for (int k = 0; k < 3; ++k) {
        Obs o;
        o.camera = c;
        o.frame = v.frame;
        o.t = v.t;
        o.marker = k;
        o.uv = v.uv[k];
        obs.push_back(o);
      }
    }
  }
  if (obs.empty()) {
    if (error) *error = "no whole-wand views in the calibrated cameras";
    return false;
  }

  // The wand's path: a uniform cubic B-spline over knots h = knot_frames
  // reference periods apart, not tied to any camera's frames (control
  // points per frame let their alternating pattern fit the noise where the
  // spline does not show it, and pull every offset towards half a frame),
  // margins of two knots for the offsets to move. Control point j at
  // tau0 + j h starts at the initial calibration's wand state there.
  const double h = unsync.knot_frames * P;
  const double tau0 = tau_min - 3 * h;
  const int num_knots = static_cast<int>(std::ceil((tau_max - tau0) / h)) + 4;
  std::map<int64_t, const WandFrame*> state_at;  // reference frame -> wand state
  for (const WandFrame& f : st.frames)
    if (!f.is_point && f.active) state_at[f.frame] = &f;
  if (state_at.empty()) {
    if (error) *error = "the initial calibration has no wand frames";
    return false;
  }
  std::vector<std::array<double, 6>> ctrl(num_knots);
  for (int j = 0; j < num_knots; ++j) {
    const double kf = (tau0 + j * h - a) / P;  // reference frame number (fractional)
    auto hi = state_at.lower_bound(static_cast<int64_t>(std::ceil(kf)));
    const WandFrame* f0 = nullptr;
    const WandFrame* f1 = nullptr;
    if (hi == state_at.end()) {
      f0 = f1 = std::prev(hi)->second;
    } else if (hi == state_at.begin()) {
      f0 = f1 = hi->second;
    } else {
      f1 = hi->second;
      f0 = std::prev(hi)->second;
    }
    const double span = static_cast<double>(f1->frame - f0->frame);
    const double w =
        span > 0 ? std::clamp((kf - static_cast<double>(f0->frame)) / span, 0.0, 1.0) : 0.0;
    const Eigen::Vector3d p = (1 - w) * f0->point + w * f1->point;
    const Eigen::Vector3d d = ((1 - w) * f0->dir + w * f1->dir).normalized();
    ctrl[j] = {p.x(), p.y(), p.z(), d.x(), d.y(), d.z()};
  }
  const std::vector<double> offsets = ds.wand.Offsets();
  // Segments from the current clocks; true when any changed.
  auto assign = [&]() {
    bool changed = false;
    for (Obs& o : obs) {
      const int64_t seg = static_cast<int64_t>(std::floor((corrected(o.camera, o.t) - tau0) / h));
      const bool placed = seg >= 1 && seg + 2 < num_knots;
      changed = changed || seg != o.segment || placed != o.placed;
      o.segment = seg;
      o.placed = placed;
    }
    return changed;
  };
  auto residual = [&](const Obs& o, Eigen::Vector2d* r) {
    const double u = (corrected(o.camera, o.t) - tau0) / h - static_cast<double>(o.segment);
    double w[4];
    BSplineWeights(u, w);
    const double* c[4];
    for (int k = 0; k < 4; ++k) c[k] = ctrl[o.segment - 1 + k].data();
    double x[3];
    SplineMarker(c, w, offsets[o.marker], x);
    const Eigen::Vector3d p = poses[o.camera].ToRigid() * Eigen::Vector3d(x[0], x[1], x[2]);
    Eigen::Vector2d uv;
    if (!ds.cameras[o.camera].ImgFromCam(p, &uv)) return false;
    *r = uv - o.uv;
    return true;
  };
  int num_residuals = 0, num_params = 0;
  bool rates_free = unsync.estimate_rates;
  std::unique_ptr<ceres::Problem> problem;
  double prior_weight = 0;  // set below from the pixel sigma
  auto build = [&](double huber) {
    ceres::Problem::Options po;
    problem = std::make_unique<ceres::Problem>(po);
    std::vector<int> ctrl_obs(num_knots, 0);
    std::vector<char> cam_used(m, 0);
    num_residuals = 0;
    for (const Obs& o : obs) {
      Eigen::Vector2d r0;
      if (!o.inlier || !o.placed || !residual(o, &r0)) continue;
      const Camera& cam = ds.cameras[o.camera];
      ceres::LossFunction* loss = huber > 0 ? new ceres::HuberLoss(huber) : nullptr;
      const double tau_seg = tau0 + h * static_cast<double>(o.segment);
      // The corrected time is t_c + o' + r (t_c - t_bar): dt_seg carries t_c
      // - tau_j, the clock block the rest (zero and held for the reference).
      ceres::CostFunction* cost = VisitCameraModel(cam.model, [&](auto model) {
        using Model = decltype(model);
        auto* f = new SplineMarkerReprojection<Model>();
        std::copy(cam.params.begin(), cam.params.end(), f->intrinsics.begin());
        f->uv = o.uv;
        f->offset = offsets[o.marker];
        f->dt_seg = o.t - tau_seg;
        f->dt_bar = o.t - t_bar[o.camera];
        f->spacing = h;
        return static_cast<ceres::CostFunction*>(
            new ceres::AutoDiffCostFunction<SplineMarkerReprojection<Model>, 2, 4, 3, 2, 6, 6, 6,
                                            6>(f));
      });
      double* c[4];
      for (int k = 0; k < 4; ++k) {
        c[k] = ctrl[o.segment - 1 + k].data();
        ++ctrl_obs[o.segment - 1 + k];
      }
      problem->AddResidualBlock(cost, loss, poses[o.camera].q, poses[o.camera].t,
                                clock[o.camera].data(), c[0], c[1], c[2], c[3]);
      cam_used[o.camera] = 1;
      num_residuals += 2;
    }
    // The motion prior on every three consecutive control points in the problem.
    for (int j = 1; j + 1 < num_knots && unsync.accel_std_mps2 > 0; ++j) {
      if (!ctrl_obs[j - 1] || !ctrl_obs[j] || !ctrl_obs[j + 1]) continue;
      for (double sm : {0.0, offsets.back()}) {
        auto* f = new SecondDifferencePrior();
        f->s = sm;
        f->weight = prior_weight;
        problem->AddResidualBlock(
            new ceres::AutoDiffCostFunction<SecondDifferencePrior, 3, 6, 6, 6>(f), nullptr,
            ctrl[j - 1].data(), ctrl[j].data(), ctrl[j + 1].data());
      }
    }
    num_params = 0;
    for (int j = 0; j < num_knots; ++j) {
      if (!ctrl_obs[j]) continue;
      problem->SetManifold(
          ctrl[j].data(),
          new ceres::ProductManifold<ceres::EuclideanManifold<3>, ceres::SphereManifold<3>>());
      num_params += 5;
    }
    for (int c = 0; c < m; ++c) {
      if (!cam_used[c]) continue;
      if (c == ref) {
        problem->SetParameterBlockConstant(poses[c].q);
        problem->SetParameterBlockConstant(poses[c].t);
        problem->SetParameterBlockConstant(clock[c].data());
        continue;
      }
      problem->SetManifold(poses[c].q, new ceres::QuaternionManifold());
      num_params += 6 + 2;
      if (!rates_free) {
        problem->SetManifold(clock[c].data(), new ceres::SubsetManifold(2, {1}));
        num_params -= 1;
      }
    }
  };
  auto solve = [&]() {
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    so.max_num_iterations = unsync.max_iterations;
    so.num_threads = options.num_threads;
    so.function_tolerance = options.final_tolerance;
    so.gradient_tolerance = options.final_tolerance;
    so.parameter_tolerance = options.final_tolerance;
    so.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(so, problem.get(), &summary);
    if (options.verbose) std::fprintf(stderr, "unsync BA: %s\n", summary.BriefReport().c_str());
    if (!summary.IsSolutionUsable() && error) *error = summary.message;
    return summary.IsSolutionUsable();
  };
  auto robust_sigma = [&]() {
    std::vector<double> e;
    for (const Obs& o : obs) {
      Eigen::Vector2d r;
      if (!o.inlier || !o.placed || !residual(o, &r)) continue;
      e.push_back(std::abs(r.x()));
      e.push_back(std::abs(r.y()));
    }
    if (e.empty()) return 1.0;
    std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end());
    return 1.4826 * e[e.size() / 2];
  };
  assign();
  const double sigma0 = robust_sigma();
  prior_weight = sigma0 / (unsync.accel_std_mps2 * P * P);
  const double huber = std::max(options.robust_scale_px, 2.0 * sigma0);
  build(huber);
  if (!solve()) {
    if (error) *error = "continuous-time bundle adjustment failed: " + *error;
    return false;
  }
  for (int pass = 0; pass < unsync.max_passes; ++pass) {
    const bool seg_changed = assign();
    const double sigma = robust_sigma();
    const double gate = std::max(unsync.outlier_sigmas * sigma, options.outlier_floor_px);
    bool out_changed = false;
    for (Obs& o : obs) {
      if (!o.placed) continue;
      Eigen::Vector2d r;
      const bool in = residual(o, &r) && r.norm() <= gate;
      out_changed = out_changed || in != o.inlier;
      o.inlier = in;
    }
    if (pass > 0 && !seg_changed && !out_changed) break;
    build(0);
    if (!solve()) {
      if (error) *error = "continuous-time bundle adjustment failed: " + *error;
      return false;
    }
  }

  // Residual statistics.
  std::vector<double> ss(m, 0);
  std::vector<int> cnt(m, 0);
  double ssr = 0;
  int n_used = 0, n_out = 0;
  std::vector<std::pair<int64_t, int>> outliers;
  for (const Obs& o : obs) {
    if (!o.placed) continue;
    Eigen::Vector2d r;
    if (!o.inlier || !residual(o, &r)) {
      ++n_out;
      if (outliers.empty() || outliers.back() != std::make_pair(o.frame, o.camera))
        outliers.push_back({o.frame, o.camera});
      continue;
    }
    ss[o.camera] += r.squaredNorm();
    ++cnt[o.camera];
    ssr += r.squaredNorm();
    ++n_used;
  }
  const double dof = std::max(1, num_residuals - num_params);
  const double sigma2 = ssr / dof;
  const double cov_scale = unsync.covariance_sigma_px > 0
                               ? unsync.covariance_sigma_px * unsync.covariance_sigma_px
                               : sigma2;
  rep.num_nodes = num_knots;
  rep.num_observations = n_used;
  rep.num_outliers = n_out;
  rep.sigma_px = std::sqrt(sigma2);

  // Covariance of clocks and poses.
  std::vector<Eigen::Matrix2d> clock_cov(m, -Eigen::Matrix2d::Identity());
  std::vector<Eigen::Matrix3d> centre_cov(m, -Eigen::Matrix3d::Identity());
  if (unsync.compute_covariance) {
    if (rates_free && unsync.covariance_rates_held) {
      rates_free = false;  // the rates solved, then known: the problem without them
      build(0);
    }
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::SPARSE_QR;
    co.num_threads = options.num_threads;
    ceres::Covariance cov(co);
    std::vector<std::pair<const double*, const double*>> blocks;
    for (int c = 0; c < m; ++c) {
      if (c == ref || !active[c] || !problem->HasParameterBlock(poses[c].q)) continue;
      blocks.push_back({clock[c].data(), clock[c].data()});
      blocks.push_back({poses[c].q, poses[c].q});
      blocks.push_back({poses[c].q, poses[c].t});
      blocks.push_back({poses[c].t, poses[c].t});
    }
    if (!blocks.empty() && cov.Compute(blocks, problem.get())) {
      for (int c = 0; c < m; ++c) {
        if (c == ref || !active[c] || !problem->HasParameterBlock(poses[c].q)) continue;
        Eigen::Matrix<double, 2, 2, Eigen::RowMajor> cc;
        cov.GetCovarianceBlock(clock[c].data(), clock[c].data(), cc.data());
        clock_cov[c] = cov_scale * cc;
        Eigen::Matrix<double, 3, 3, Eigen::RowMajor> qq, qt, tt;
        cov.GetCovarianceBlockInTangentSpace(poses[c].q, poses[c].q, qq.data());
        cov.GetCovarianceBlockInTangentSpace(poses[c].q, poses[c].t, qt.data());
        cov.GetCovarianceBlockInTangentSpace(poses[c].t, poses[c].t, tt.data());
        Eigen::Matrix<double, 6, 6> S;
        S << qq, qt, qt.transpose(), tt;
        const Rigid3d pose = poses[c].ToRigid();
        const Eigen::Matrix3d Rt = pose.R().transpose();
        const Eigen::Vector3d t = pose.translation;
        Eigen::Matrix3d tx;
        tx << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
        Eigen::Matrix<double, 3, 6> J;
        J << -Rt * tx, -Rt;
        centre_cov[c] = cov_scale * J * S * J.transpose();
      }
    }
  }

  // The result: the initial calibration's, poses, clocks and residual
  // figures from the continuous-time solution.
  *result = std::move(init);
  CalibrationResult& R = *result;
  const Eigen::Matrix3d Rw = R.ref_from_world.R().transpose();
  rep.centre_cov_ref.assign(m, -Eigen::Matrix3d::Identity());
  rep.offset_std_s.assign(m, -1);
  double all = 0;
  int n_all = 0;
  for (int c = 0; c < m; ++c) {
    CameraCalibration& cc = R.cameras[c];
    if (!active[c]) continue;
    if (cnt[c] < options.min_camera_observations) {
      cc.calibrated = false;
      cc.reason = "too few observations in the continuous-time bundle adjustment";
      continue;
    }
    const Rigid3d cam_from_ref = c == ref ? Rigid3d() : poses[c].ToRigid();
    cc.cam_from_world = cam_from_ref * R.ref_from_world;
    R.state.cam_from_ref[c] = cam_from_ref;  // (its frames and observations: the initial ones)
    cc.rms_px = std::sqrt(ss[c] / cnt[c]);
    cc.observations = cnt[c];
    cc.partial_observations = 0;
    all += ss[c];
    n_all += cnt[c];
    cc.has_time = true;
    cc.has_rate = unsync.estimate_rates;
    if (c == ref) {
      cc.time_offset_s = 0;
      cc.time_rate = 0;
      cc.time_offset_std_s = 0;
      cc.time_rate_std = 0;
      rep.centre_cov_ref[c] = Eigen::Matrix3d::Zero();
      rep.offset_std_s[c] = 0;
      continue;
    }
    const double r = clock[c][1];
    cc.time_rate = r;
    cc.time_offset_s = clock[c][0] - r * t_bar[c];
    const Eigen::Matrix2d& C = clock_cov[c];
    if (C(0, 0) >= 0) {
      const double tb = t_bar[c];
      cc.time_offset_std_s =
          std::sqrt(std::max(0.0, C(0, 0) - 2 * tb * C(0, 1) + tb * tb * C(1, 1)));
      cc.time_rate_std = unsync.estimate_rates ? std::sqrt(std::max(0.0, C(1, 1))) : 0;
    }
    rep.offset_std_s[c] = C(0, 0) >= 0 ? cc.time_offset_std_s : -1;
    rep.centre_cov_ref[c] = centre_cov[c];
    if (centre_cov[c](0, 0) >= 0) {
      const Eigen::Matrix3d W = Rw * centre_cov[c] * Rw.transpose();
      cc.position_std = W.diagonal().cwiseMax(0).cwiseSqrt();
    }
  }
  if (n_all > 0) {
    R.reprojection_rms = std::sqrt(all / n_all);
    R.reprojection_rms_coord = R.reprojection_rms / std::sqrt(2.0);
  }
  R.sigma_px = rep.sigma_px;
  R.num_residuals = num_residuals;
  R.num_parameters = num_params;
  R.num_observations = n_used;
  R.num_partial_observations = 0;
  R.num_wand_frames = rep.num_nodes;
  R.outliers = outliers;
  R.all_calibrated = true;
  int n_cal = 0;
  for (const auto& cc : R.cameras) {
    R.all_calibrated = R.all_calibrated && cc.calibrated;
    n_cal += cc.calibrated ? 1 : 0;
  }
  R.usable = R.cameras[ref].calibrated && n_cal >= 2;
  if (!R.usable && R.why.empty()) R.why = "fewer than two cameras calibrated";
  if (report) *report = rep;
  return true;
}

bool NoiseFreeTwin(const Dataset& ds, const std::vector<MarkerObservation>& labelled_true,
                   Dataset* twin, std::string* error) {
  std::map<std::pair<int64_t, int>, double> time_of;
  for (const BlobObservation& b : ds.blobs) time_of[{b.frame, b.camera}] = b.t;
  Dataset d = ds;
  d.blobs.clear();
  d.points.clear();
  for (const MarkerObservation& o : labelled_true) {
    const auto it = time_of.find({o.frame, o.camera});
    if (it == time_of.end()) {
      if (error)
        *error = "truth/blobs_labelled.csv has camera " + std::to_string(o.camera) + "'s frame " +
                 std::to_string(o.frame) + ", blobs.csv does not";
      return false;
    }
    BlobObservation b;
    b.frame = o.frame;
    b.camera = o.camera;
    b.uv = o.uv;
    b.t = it->second;
    d.blobs.push_back(b);
  }
  SortByCameraFrame(&d.blobs);
  *twin = std::move(d);
  return true;
}

bool UnsyncCrb(const Dataset& twin, const std::vector<Rigid3d>& true_cam_from_world,
               const CalibrateOptions& options, UnsyncOptions unsync, double sigma_px,
               UnsyncReport* report, double* gap_m, std::string* error) {
  const int m = static_cast<int>(twin.cameras.size());
  if (static_cast<int>(true_cam_from_world.size()) != m) {
    if (error) *error = "the truth has another number of cameras than the dataset";
    return false;
  }
  unsync.covariance_sigma_px = sigma_px;
  unsync.covariance_rates_held = !unsync.estimate_rates;
  unsync.estimate_rates = true;
  unsync.compute_covariance = true;
  unsync.nearest_only = false;
  CalibrationResult r;
  if (!CalibrateUnsynchronized(twin, options, unsync, &r, report, error)) return false;
  const int ref = options.reference_camera;
  const Rigid3d true_ref_from_world = true_cam_from_world[ref];
  *gap_m = 0;
  for (int c = 0; c < m; ++c) {
    if (!r.cameras[c].calibrated) {
      if (error)
        *error = "camera " + std::to_string(c) +
                 " is not calibrated from the noise-free data: " + r.cameras[c].reason;
      return false;
    }
    // Centres in the reference camera's frame: the estimate's and the truth's.
    const Rigid3d tru = true_cam_from_world[c] * true_ref_from_world.Inverse();
    *gap_m = std::max(*gap_m, (r.state.cam_from_ref[c].Center() - tru.Center()).norm());
  }
  return true;
}

}  // namespace vsn
