#include "host/lib/calib/wand_id.h"

#include <algorithm>
#include <cmath>
#include <optional>

namespace vsn {

const char* WandIdReasonName(WandIdReason r) {
  switch (r) {
    case WandIdReason::kOk:
      return "ok";
    case WandIdReason::kTooFewBlobs:
      return "too few blobs";
    case WandIdReason::kTooManyBlobs:
      return "too many blobs for a 2-marker wand";
    case WandIdReason::kNoCollinear:
      return "no collinear triple";
    case WandIdReason::kAmbiguousTriple:
      return "more than one candidate";
    case WandIdReason::kAmbiguousRatio:
      return "ambiguous spacing ratio";
    case WandIdReason::kTooShort:
      return "wand too short in the image";
  }
  return "?";
}

double BearingLineDeviation(const Eigen::Vector3d& a, const Eigen::Vector3d& c,
                            const Eigen::Vector3d& b, double* t_along) {
  const Eigen::Vector3d axc = a.cross(c);
  const double s = axc.norm();
  if (!(s > 1e-12)) return -1.0;
  const Eigen::Vector3d n = axc / s;
  const double spread = std::atan2(s, a.dot(c));
  const double h = n.dot(b);
  const Eigen::Vector3d bp = b - h * n;  // projection onto the great circle's plane
  const double phi = std::atan2(a.cross(bp).dot(n), a.dot(bp));
  if (t_along) *t_along = phi / spread;
  return std::asin(std::min(1.0, std::abs(h)));
}

namespace {

struct Bearings {
  std::vector<Eigen::Vector3d> b;
  std::vector<int> index;  // blob index of each bearing
};

Bearings ToBearings(const Camera& cam, const std::vector<Eigen::Vector2d>& blobs) {
  Bearings out;
  for (int i = 0; i < static_cast<int>(blobs.size()); ++i) {
    const auto ray = cam.CamFromImg(blobs[i]);
    if (!ray) continue;
    out.b.push_back(*ray);
    out.index.push_back(i);
  }
  return out;
}

// Collinearity of (a, b, c) with b between: the spread a..c (radians) and
// b's fraction along it, or nullopt.
struct LineFit {
  double spread;  // radians between the outer bearings
  double t;       // fraction of the middle one along outer1 -> outer2
};
std::optional<LineFit> FitLine(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                               const Eigen::Vector3d& c, double tol_rad, double rel_tol) {
  double t = 0;
  const double dev = BearingLineDeviation(a, c, b, &t);
  if (dev < 0) return std::nullopt;
  const double spread = std::atan2(a.cross(c).norm(), a.dot(c));
  if (dev > tol_rad || dev > rel_tol * spread) return std::nullopt;
  // strictly between, with a margin of a few tolerances from either end
  const double margin = std::min(0.2, 2.0 * tol_rad / spread);
  if (!(t > margin && t < 1.0 - margin)) return std::nullopt;
  return LineFit{spread, t};
}

// Orientation from a spacing ratio: +1 when the first outer marker is the
// first wand marker (A or E), -1 when reversed, 0 when ambiguous. `measured`
// is |first-middle| / |middle-second|, `expected` the true |AB| / |BC|.
int OrientByRatio(double measured, double expected, const WandIdOptions& opt) {
  const double lm = std::log(measured), le = std::log(expected);
  const double fwd = std::abs(lm - le), rev = std::abs(lm + le);
  if (fwd <= opt.ratio_tol && fwd + opt.ratio_margin <= rev) return 1;
  if (rev <= opt.ratio_tol && rev + opt.ratio_margin <= fwd) return -1;
  return 0;
}

}  // namespace

bool PixelsCollinear(const Camera& cam, const Eigen::Vector2d& uv_a, const Eigen::Vector2d& uv_b,
                     const Eigen::Vector2d& uv_c, const WandIdOptions& opt) {
  const auto a = cam.CamFromImg(uv_a), b = cam.CamFromImg(uv_b), c = cam.CamFromImg(uv_c);
  if (!a || !b || !c) return false;
  return FitLine(*a, *b, *c, opt.collinearity_tol_px / cam.MeanFocal(), opt.collinearity_rel_tol)
      .has_value();
}

bool IdentifyWandInView(const Camera& cam, const std::vector<Eigen::Vector2d>& blobs,
                        const WandSpec& wand, const WandIdOptions& opt,
                        std::array<int, 3>* blob_index_of_marker, WandIdReason* why) {
  WandIdReason dummy;
  if (!why) why = &dummy;
  const Bearings br = ToBearings(cam, blobs);
  const int n = static_cast<int>(br.b.size());
  const double f = cam.MeanFocal();
  const double tol = opt.collinearity_tol_px / f;
  const double min_span = opt.min_span_px / f;

  if (wand.markers == 2) {
    if (n < 2) return *why = WandIdReason::kTooFewBlobs, false;
    if (n > 2) return *why = WandIdReason::kTooManyBlobs, false;
    const double spread = std::atan2(br.b[0].cross(br.b[1]).norm(), br.b[0].dot(br.b[1]));
    if (spread < min_span) return *why = WandIdReason::kTooShort, false;
    *blob_index_of_marker = {br.index[0], br.index[1], -1};
    return *why = WandIdReason::kOk, true;
  }

  if (n < 3) return *why = WandIdReason::kTooFewBlobs, false;
  const double expected = wand.L_AB / wand.L_BC;
  int found = 0;
  std::array<int, 3> best = {-1, -1, -1};
  WandIdReason fail = WandIdReason::kNoCollinear;
  for (int i = 0; i < n; ++i) {
    for (int k = i + 1; k < n; ++k) {
      for (int j = 0; j < n; ++j) {
        if (j == i || j == k) continue;
        const auto fit = FitLine(br.b[i], br.b[j], br.b[k], tol, opt.collinearity_rel_tol);
        if (!fit) continue;
        if (fit->spread < min_span) {
          fail = WandIdReason::kTooShort;
          continue;
        }
        const int o = OrientByRatio(fit->t / (1.0 - fit->t), expected, opt);
        if (o == 0) {
          if (fail != WandIdReason::kTooShort) fail = WandIdReason::kAmbiguousRatio;
          continue;
        }
        // a second triple that passes every test: reject rather than guess
        if (++found > 1) return *why = WandIdReason::kAmbiguousTriple, false;
        best = o > 0 ? std::array<int, 3>{br.index[i], br.index[j], br.index[k]}
                     : std::array<int, 3>{br.index[k], br.index[j], br.index[i]};
      }
    }
  }
  if (found == 0) return *why = fail, false;
  *blob_index_of_marker = best;
  return *why = WandIdReason::kOk, true;
}

WandObservations IdentifyWand(const Dataset& ds, const WandIdOptions& opt, WandIdStats* stats) {
  WandObservations out;
  out.num_cameras = static_cast<int>(ds.cameras.size());
  out.num_markers = ds.wand.markers;
  out.labels_ambiguous = ds.wand.markers == 2;
  WandIdStats local;
  WandIdStats& st = stats ? *stats : local;
  std::vector<Eigen::Vector2d> uv;
  ForEachCameraFrame(ds.blobs, [&](int64_t frame, int camera, size_t first, size_t last) {
    if (camera < 0 || camera >= out.num_cameras) return;
    ++st.camera_frames;
    uv.clear();
    for (size_t i = first; i < last; ++i) uv.push_back(ds.blobs[i].uv);
    std::array<int, 3> idx;
    WandIdReason why;
    if (!IdentifyWandInView(ds.cameras[camera], uv, ds.wand, opt, &idx, &why)) {
      ++st.rejected[static_cast<int>(why)];
      return;
    }
    ++st.identified;
    st.spurious_removed += static_cast<int64_t>(uv.size()) - ds.wand.markers;
    for (int m = 0; m < ds.wand.markers; ++m) {
      MarkerObservation o;
      o.frame = frame;
      o.camera = camera;
      o.marker = m;
      o.uv = uv[idx[m]];
      out.obs.push_back(o);
    }
  });
  return out;
}

bool IdentifyTriangleInView(const Camera& cam, const std::vector<Eigen::Vector2d>& blobs,
                            const TriangleSpec& tri, const WandIdOptions& opt,
                            std::array<int, 4>* blob_index_of_marker, WandIdReason* why) {
  WandIdReason dummy;
  if (!why) why = &dummy;
  const Bearings br = ToBearings(cam, blobs);
  const int n = static_cast<int>(br.b.size());
  if (n < 4) return *why = WandIdReason::kTooFewBlobs, false;
  const double f = cam.MeanFocal();
  const double tol = opt.collinearity_tol_px / f;

  // World geometry: spacing ratio |EF|/|FG|, D's foot along E -> G and D's
  // distance from the line, as a fraction of |EG|.
  const Eigen::Vector3d E = tri.markers.row(0), F = tri.markers.row(1), G = tri.markers.row(2),
                        D = tri.markers.row(3);
  const double ratio_w = (F - E).norm() / (G - F).norm();
  const double foot_w = (D - E).dot(G - E) / (G - E).squaredNorm();
  const double off_w = (D - E).cross(G - E).norm() / (G - E).squaredNorm();
  const bool ratio_informative = std::abs(std::log(ratio_w)) > opt.ratio_margin;

  // Every (collinear triple, orientation, off-line blob) that fits the world
  // shape is a candidate; exactly one must remain.
  int found = 0;
  std::array<int, 4> best = {-1, -1, -1, -1};
  WandIdReason fail = WandIdReason::kNoCollinear;
  for (int i = 0; i < n; ++i) {
    for (int k = i + 1; k < n; ++k) {
      for (int j = 0; j < n; ++j) {
        if (j == i || j == k) continue;
        const auto fit = FitLine(br.b[i], br.b[j], br.b[k], tol, opt.collinearity_rel_tol);
        if (!fit) continue;
        if (fit->spread < opt.min_span_px / f) {
          fail = WandIdReason::kTooShort;
          continue;
        }
        if (fail == WandIdReason::kNoCollinear) fail = WandIdReason::kAmbiguousRatio;
        for (int o = 1; o >= -1; o -= 2) {
          const double t = o > 0 ? fit->t : 1.0 - fit->t;  // F's fraction from E
          if (ratio_informative &&
              std::abs(std::log(t / (1.0 - t)) - std::log(ratio_w)) > opt.ratio_tol)
            continue;
          for (int d = 0; d < n; ++d) {
            if (d == i || d == j || d == k) continue;
            double foot = 0;
            const double dev = BearingLineDeviation(br.b[i], br.b[k], br.b[d], &foot);
            if (dev < opt.min_off_line * fit->spread) continue;
            if (o < 0) foot = 1.0 - foot;
            if (std::abs(foot - foot_w) > opt.triangle_foot_tol) continue;
            const double off = dev / fit->spread;
            if (std::abs(std::log(off / off_w)) > std::log(opt.triangle_shape_tol)) continue;
            if (++found > 1) return *why = WandIdReason::kAmbiguousTriple, false;
            best = o > 0 ? std::array<int, 4>{br.index[i], br.index[j], br.index[k], br.index[d]}
                         : std::array<int, 4>{br.index[k], br.index[j], br.index[i], br.index[d]};
          }
        }
      }
    }
  }
  if (found == 0) return *why = fail, false;
  *blob_index_of_marker = best;
  return *why = WandIdReason::kOk, true;
}

std::vector<MarkerObservation> IdentifyTriangle(const Dataset& ds, const WandIdOptions& opt,
                                                WandIdStats* stats) {
  std::vector<MarkerObservation> out;
  WandIdStats local;
  WandIdStats& st = stats ? *stats : local;
  std::vector<Eigen::Vector2d> uv;
  ForEachCameraFrame(ds.triangle_blobs, [&](int64_t frame, int camera, size_t first, size_t last) {
    if (camera < 0 || camera >= static_cast<int>(ds.cameras.size())) return;
    ++st.camera_frames;
    uv.clear();
    for (size_t i = first; i < last; ++i) uv.push_back(ds.triangle_blobs[i].uv);
    std::array<int, 4> idx;
    WandIdReason why;
    if (!IdentifyTriangleInView(ds.cameras[camera], uv, ds.triangle, opt, &idx, &why)) {
      ++st.rejected[static_cast<int>(why)];
      return;
    }
    ++st.identified;
    st.spurious_removed += static_cast<int64_t>(uv.size()) - 4;
    for (int m = 0; m < 4; ++m) {
      MarkerObservation o;
      o.frame = frame;
      o.camera = camera;
      o.marker = m;
      o.uv = uv[idx[m]];
      out.push_back(o);
    }
  });
  return out;
}

double EstimateCentroidSigma(const Dataset& ds, const WandObservations& views) {
  if (views.num_markers != 3) return 0;
  std::vector<double> z;
  const auto& o = views.obs;
  ForEachCameraFrame(o, [&](int64_t, int camera, size_t first, size_t last) {
    if (last - first != 3 || camera < 0 || camera >= static_cast<int>(ds.cameras.size())) return;
    const Camera& cam = ds.cameras[camera];
    const auto a = cam.CamFromImg(o[first].uv), b = cam.CamFromImg(o[first + 1].uv),
               c = cam.CamFromImg(o[first + 2].uv);
    if (!a || !b || !c) return;
    double t = 0;
    const double dev = BearingLineDeviation(*a, *c, *b, &t);
    if (dev < 0) return;
    z.push_back(dev * cam.MeanFocal() / std::sqrt(1.0 + t * t + (1.0 - t) * (1.0 - t)));
  });
  if (z.size() < 50) return 0;
  std::nth_element(z.begin(), z.begin() + z.size() / 2, z.end());
  return 1.4826 * z[z.size() / 2];
}

WandIdOptions WandIdOptionsForNoise(const WandIdOptions& opt, double sigma_px) {
  WandIdOptions out = opt;
  if (!(sigma_px > kWandIdDesignSigmaPx)) return out;
  const double k = sigma_px / kWandIdDesignSigmaPx;
  out.collinearity_tol_px *= k;
  out.collinearity_rel_tol = std::min(0.35, opt.collinearity_rel_tol * k);
  out.ratio_tol *= k;
  return out;
}

WandObservations IdentifyWandForNoise(const Dataset& ds, const WandIdOptions& opt,
                                      WandIdStats* stats, double* sigma_px) {
  WandIdStats first;
  WandObservations views = IdentifyWand(ds, opt, &first);
  // the views the fixed tolerances keep are cut at about 4 sigma: a slight
  // underestimate, refined once on the widened identification
  double sigma = EstimateCentroidSigma(ds, views);
  if (sigma > kWandIdDesignSigmaPx) {
    first = WandIdStats();
    views = IdentifyWand(ds, WandIdOptionsForNoise(opt, sigma), &first);
    const double again = EstimateCentroidSigma(ds, views);
    if (again > sigma) {  // else the same tolerances again: nothing would change
      sigma = again;
      first = WandIdStats();
      views = IdentifyWand(ds, WandIdOptionsForNoise(opt, sigma), &first);
    }
  }
  if (stats) *stats = first;
  if (sigma_px) *sigma_px = sigma;
  return views;
}

}  // namespace vsn
