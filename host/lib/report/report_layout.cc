// The camera layout section: the calibrated cameras, their frusta, the
// triangulated markers and the truth, from above and from the side.
#include <algorithm>
#include <cmath>

#include "host/lib/report/report_page.h"
#include "host/lib/report/svg.h"

namespace vsn {
namespace report_internal {

namespace {

// Andrew's monotone chain.
std::vector<Eigen::Vector2d> ConvexHull(std::vector<Eigen::Vector2d> p) {
  std::sort(p.begin(), p.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  if (p.size() < 3) return p;
  auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  std::vector<Eigen::Vector2d> h(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  return h;
}

struct View {
  std::string name;
  int ax, ay;             // world axes drawn right and up
  double sx = 1, sy = 1;  // signs
  std::string xlabel, ylabel;
  Eigen::Vector2d Of(const Eigen::Vector3d& p) const { return {sx * p[ax], sy * p[ay]}; }
};

}  // namespace

void LayoutSection(Page* p) {
  const auto& cal = p->cal;
  const int M = cal.num_cameras;
  std::string& h = p->html;
  h += "<section id=\"layout\"><h2>Camera layout</h2>\n";
  std::vector<int> drawable;
  for (int i = 0; i < M; ++i)
    if (cal.cameras[i].calibrated) drawable.push_back(i);
  if (drawable.empty()) {
    p->Note("no calibrated camera to draw.");
    h += "</section>\n";
    return;
  }
  const bool tri = cal.world_frame == "triangle";
  std::vector<View> views;
  if (tri) {
    views.push_back({"from above", 0, 1, 1, 1, "x (m)", "y (m)"});
    views.push_back({"from the side", 0, 2, 1, 1, "x (m)", "z (m), up"});
  } else {
    views.push_back(
        {"from above (reference camera: x right, z forward)", 0, 2, 1, 1, "x (m)", "z (m)"});
    views.push_back(
        {"from the side (reference camera: z forward, -y up)", 2, 1, 1, -1, "z (m)", "-y (m)"});
  }
  // Scene extent from the camera centres (and the wand points).
  std::vector<Eigen::Vector3d> centers;
  for (int i : drawable) centers.push_back(cal.cameras[i].cam_from_world.Center());
  Eigen::Vector3d lo = centers[0], hi = centers[0];
  for (const auto& c : centers) {
    lo = lo.cwiseMin(c);
    hi = hi.cwiseMax(c);
  }
  double extent = (hi - lo).norm();
  if (!(extent > 0)) extent = 2.0;
  const double depth = 0.22 * extent;
  // Frustum rays: samples along the image border.
  std::vector<std::vector<Eigen::Vector3d>> far(M);
  for (int i : drawable) {
    const ReportCamera& c = cal.cameras[i];
    if (!c.has_intrinsics) continue;
    const Eigen::Matrix3d Rt = c.cam_from_world.R().transpose();
    const Eigen::Vector3d C = c.cam_from_world.Center();
    const double w = c.camera.width - 1, hh = c.camera.height - 1;
    for (int k = 0; k < 16; ++k) {
      const double t = (k % 4) / 4.0;
      Eigen::Vector2d uv;
      switch (k / 4) {
        case 0:
          uv = {t * w, 0};
          break;
        case 1:
          uv = {w, t * hh};
          break;
        case 2:
          uv = {w - t * w, hh};
          break;
        default:
          uv = {0, hh - t * hh};
          break;
      }
      const auto b = c.camera.CamFromImg(uv);
      if (b) far[i].push_back(C + depth * (Rt * *b));
    }
  }
  h += "<p>Each camera's viewing frustum (image border rays to " + Fmt(depth, 2) +
       " m) and optical axis";
  if (p->truth_usable) h += "; black rings: true centres (simulator)";
  if (!p->in.truth.occluders.empty()) h += "; grey: occluders";
  if (p->has_rec) h += "; dots: triangulated wand markers";
  h += ". World axes: x red, y green, z blue";
  h += tri ? " (the frame set by the floor triangle)." : " (the reference camera's frame).";
  h += "</p>\n<div class=\"row\">";
  // Wand points subsampled for the drawing.
  std::vector<Eigen::Vector3d> cloud;
  if (p->has_rec) {
    const size_t n = p->rec.points.size(), step = std::max<size_t>(1, n / 2500);
    for (size_t k = 0; k < n; k += step) cloud.push_back(p->rec.points[k]);
  }
  for (const View& v : views) {
    // Bounds of what is drawn.
    std::vector<Eigen::Vector2d> pts;
    for (const auto& c : centers) pts.push_back(v.Of(c));
    for (int i : drawable)
      for (const auto& f : far[i]) pts.push_back(v.Of(f));
    for (const auto& c : p->truth_centers) pts.push_back(v.Of(c));
    pts.push_back(v.Of(Eigen::Vector3d::Zero()));
    std::vector<std::vector<Eigen::Vector2d>> boxes;
    for (const auto& b : p->in.truth.occluders) {
      std::vector<Eigen::Vector2d> corners;
      for (int k = 0; k < 8; ++k) {
        const Eigen::Vector3d q((k & 1) ? b.max.x() : b.min.x(), (k & 2) ? b.max.y() : b.min.y(),
                                (k & 4) ? b.max.z() : b.min.z());
        corners.push_back(v.Of(p->calib_from_truth * q));
      }
      boxes.push_back(ConvexHull(corners));
      pts.insert(pts.end(), corners.begin(), corners.end());
    }
    Eigen::Vector2d blo = pts[0], bhi = pts[0];
    for (const auto& q : pts) {
      blo = blo.cwiseMin(q);
      bhi = bhi.cwiseMax(q);
    }
    Eigen::Vector2d span = (bhi - blo).cwiseMax(Eigen::Vector2d::Constant(0.5));
    blo -= 0.06 * span;
    bhi += 0.06 * span;
    span = bhi - blo;
    const double W = 560, margin = 46;
    const double scale = (W - 2 * margin) / span.x();
    const double H = std::clamp(span.y() * scale + 2 * margin, 220.0, 640.0);
    const double sc = std::min(scale, (H - 2 * margin) / span.y());
    const double ox = margin + 0.5 * ((W - 2 * margin) - sc * span.x());
    const double oy = margin + 0.5 * ((H - 2 * margin) - sc * span.y());
    auto X = [&](const Eigen::Vector2d& q) {
      return Eigen::Vector2d(ox + (q.x() - blo.x()) * sc, H - oy - (q.y() - blo.y()) * sc);
    };
    Svg svg(W, H);
    svg.Rect(0.5, 0.5, W - 1, H - 1, Svg::Attr("fill", "#fcfcfd") + Svg::Attr("stroke", "#dde"));
    // Grid at nice steps.
    const double step = NiceCeil(std::max(span.x(), span.y()) / 8);
    for (double gx = std::ceil(blo.x() / step) * step; gx <= bhi.x(); gx += step) {
      const Eigen::Vector2d a = X({gx, blo.y()}), b = X({gx, bhi.y()});
      svg.Line(a.x(), a.y(), b.x(), b.y(), Svg::Attr("stroke", "#eceff3"));
      svg.Text(a.x(), H - 8, TickLabel(gx, step),
               Svg::Attr("font-size", 10) + Svg::Attr("fill", "#778"), "middle");
    }
    for (double gy = std::ceil(blo.y() / step) * step; gy <= bhi.y(); gy += step) {
      const Eigen::Vector2d a = X({blo.x(), gy}), b = X({bhi.x(), gy});
      svg.Line(a.x(), a.y(), b.x(), b.y(), Svg::Attr("stroke", "#eceff3"));
      svg.Text(8, a.y() + 3.5, TickLabel(gy, step),
               Svg::Attr("font-size", 10) + Svg::Attr("fill", "#778"));
    }
    svg.Text(W - 10, H - 22, v.xlabel, Svg::Attr("font-size", 11) + Svg::Attr("fill", "#556"),
             "end");
    svg.Text(10, 16, v.ylabel, Svg::Attr("font-size", 11) + Svg::Attr("fill", "#556"));
    svg.Text(W / 2, 18, v.name,
             Svg::Attr("font-size", 13) + Svg::Attr("font-weight", "bold") +
                 Svg::Attr("fill", "#1b2a41"),
             "middle");
    for (const auto& b : boxes) {
      std::vector<Eigen::Vector2d> q;
      for (const auto& c : b) q.push_back(X(c));
      svg.Poly(q, true,
               Svg::Attr("fill", "#8d949c") + Svg::Attr("fill-opacity", 0.55) +
                   Svg::Attr("stroke", "#5f666d"));
    }
    for (const auto& c : cloud) {
      const Eigen::Vector2d q = X(v.Of(c));
      svg.Circle(q.x(), q.y(), 0.9, Svg::Attr("fill", "#6b7785") + Svg::Attr("fill-opacity", 0.25));
    }
    // World axes.
    {
      const Eigen::Vector2d o = X(v.Of(Eigen::Vector3d::Zero()));
      const double L = 0.12 * extent;
      const char* colors[3] = {"#d62728", "#2ca02c", "#1f77b4"};
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector2d e = X(v.Of(L * Eigen::Vector3d::Unit(k)));
        if ((e - o).norm() > 3) svg.Arrow(o.x(), o.y(), e.x(), e.y(), colors[k], 2);
      }
      svg.Circle(o.x(), o.y(), 3, Svg::Attr("fill", "#222"));
    }
    if (tri && p->in.has_dataset && p->in.dataset.has_triangle) {
      const auto& t = p->in.dataset.triangle;
      for (int k = 0; k < 4; ++k) {
        const Eigen::Vector2d q = X(v.Of(t.Centre(k)));
        svg.Circle(q.x(), q.y(), 3.5, Svg::Attr("fill", "#ff7f0e") + Svg::Attr("stroke", "#222"));
        if (k < static_cast<int>(t.names.size()))
          svg.Text(q.x() + 5, q.y() - 4, t.names[k],
                   Svg::Attr("font-size", 10) + Svg::Attr("fill", "#a04d00"));
      }
    }
    std::vector<Eigen::Vector4d> placed;  // label boxes: x, baseline y, width, height
    for (int i : drawable) {
      const ReportCamera& c = cal.cameras[i];
      const Eigen::Vector3d C = c.cam_from_world.Center();
      const Eigen::Vector2d q = X(v.Of(C));
      svg.BeginGroup("", CamName(i) + " at (" + Fmt(C.x(), 3) + ", " + Fmt(C.y(), 3) + ", " +
                             Fmt(C.z(), 3) + ") m");
      if (!far[i].empty()) {
        std::vector<Eigen::Vector2d> hp = {v.Of(C)};
        for (const auto& f : far[i]) hp.push_back(v.Of(f));
        std::vector<Eigen::Vector2d> hull;
        for (const auto& z : ConvexHull(hp)) hull.push_back(X(z));
        svg.Poly(hull, true,
                 Svg::Attr("fill", CamColor(i)) + Svg::Attr("fill-opacity", 0.13) +
                     Svg::Attr("stroke", CamColor(i)) + Svg::Attr("stroke-width", 1));
      }
      const Eigen::Vector3d axis = c.cam_from_world.R().transpose().col(2);
      const Eigen::Vector2d e = X(v.Of(C + depth * axis));
      svg.Line(q.x(), q.y(), e.x(), e.y(),
               Svg::Attr("stroke", CamColor(i)) + Svg::Attr("stroke-width", 1.5) +
                   Svg::Attr("stroke-dasharray", "5 3"));
      svg.Circle(q.x(), q.y(), 5.5, Svg::Attr("fill", CamColor(i)) + Svg::Attr("stroke", "#111"));
      // Label beside the centre, moved where it does not cover another label.
      const std::string label = CamName(i);
      const double lw = 7.0 * label.size(), lh = 12;
      const double offs[][2] = {{8, -7},  {8, 16}, {-8 - lw, -7},  {-8 - lw, 16},
                                {8, -20}, {8, 29}, {-8 - lw, -20}, {-8 - lw, 29}};
      Eigen::Vector2d at(q.x() + 8, q.y() - 7);
      for (const auto& o : offs) {
        const Eigen::Vector2d cand(q.x() + o[0], q.y() + o[1]);
        bool clear = true;
        for (const auto& r : placed)
          clear = clear && (cand.x() + lw < r[0] || cand.x() > r[0] + r[2] ||
                            cand.y() < r[1] - r[3] || cand.y() - lh > r[1]);
        if (clear) {
          at = cand;
          break;
        }
      }
      placed.push_back(Eigen::Vector4d(at.x(), at.y(), lw, lh));
      svg.Text(at.x(), at.y(), label,
               Svg::Attr("font-size", 11.5) + Svg::Attr("font-weight", "bold") +
                   Svg::Attr("fill", "#1b2a41"));
      svg.EndGroup();
    }
    for (size_t i = 0; i < p->truth_centers.size(); ++i) {
      const Eigen::Vector2d q = X(v.Of(p->truth_centers[i]));
      svg.Circle(
          q.x(), q.y(), 8,
          Svg::Attr("fill", "none") + Svg::Attr("stroke", "#111") + Svg::Attr("stroke-width", 1));
    }
    h += "<div class=\"panel\">" + svg.Str() + "</div>\n";
  }
  h += "</div>\n";
  std::vector<std::string> missing;
  for (int i = 0; i < M; ++i)
    if (!cal.cameras[i].calibrated) missing.push_back(CamName(i));
  if (!missing.empty()) {
    std::string s;
    for (const auto& m : missing) s += (s.empty() ? "" : ", ") + m;
    h += "<p class=\"bad\">Not drawn (not calibrated): " + Esc(s) + ".</p>\n";
  }
  if (p->in.truth.occluders.empty() && p->in.has_dataset)
    p->Note("no occluders known (truth/scene.yaml absent or without occluders).");
  h += "</section>\n";
}

}  // namespace report_internal
}  // namespace vsn
