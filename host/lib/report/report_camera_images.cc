// The camera images section: per camera, the wand observations, the coverage
// grid, the residual arrows and (developer) the k-means++ selection.
#include <algorithm>
#include <cmath>

#include "host/lib/live/capture.h"
#include "host/lib/estimators/point_selection.h"
#include "host/lib/report/report_page.h"
#include "host/lib/report/svg.h"

namespace vsn {
namespace report_internal {

void CameraImages(Page* p) {
  const auto& cal = p->cal;
  const int M = cal.num_cameras;
  std::string& h = p->html;
  h += "<section id=\"images\"><h2>Camera images</h2>\n";
  if (!p->in.has_dataset) {
    p->Note(
        "no dataset folder given: wand observations, coverage and residuals need "
        "`vsncal report calibration.yaml DATASET_DIR`.");
    h += "</section>\n";
    return;
  }
  // Every blob is counted; the coverage and the dots are the wand's markers
  // only (the whole wand identified in a camera's blobs of a frame, as capture
  // identifies it), on capture's grid, so that capture and report agree.
  const CaptureOptions capture;
  const Dataset& ds = p->in.dataset;
  std::vector<int64_t> num_blobs(M, 0), wand_views(M, 0);
  std::vector<std::vector<Eigen::Vector2d>> obs(M);
  {
    std::vector<Eigen::Vector2d> uv;
    ForEachCameraFrame(ds.blobs, [&](int64_t, int cam, size_t first, size_t last) {
      if (cam < 0 || cam >= M || cam >= static_cast<int>(ds.cameras.size())) return;
      uv.clear();
      for (size_t k = first; k < last; ++k) uv.push_back(ds.blobs[k].uv);
      num_blobs[cam] += static_cast<int64_t>(uv.size());
      const std::vector<int> idx = WandMarkersInView(ds.cameras[cam], uv, ds.wand, capture.wand_id);
      if (!idx.empty()) ++wand_views[cam];
      for (int i : idx)
        if (i >= 0 && i < static_cast<int>(uv.size())) obs[cam].push_back(uv[i]);
    });
  }
  std::vector<std::vector<const ReportResidual*>> res(M);
  if (p->has_rec)
    for (const auto& r : p->rec.residuals) res[r.camera].push_back(&r);
  // One magnification for all cameras, so that they compare.
  std::vector<double> mags;
  for (const auto& r : p->rec.residuals) mags.push_back(r.residual.norm());
  const double p95 = Percentile(mags, 0.95);
  h += "<p>Each camera's image with its wand markers (blue, up to " +
       std::to_string(p->opt.max_points_per_camera) +
       " drawn; frames where the camera's blobs hold the whole wand, spurious blobs left out), "
       "the coverage grid of <code>vsncal capture</code> (" +
       std::to_string(capture.grid_cols) + "&#215;" + std::to_string(capture.grid_rows) +
       " cells; green: cells with wand markers, shade by count; red: empty), ";
  double mag = 1;
  if (p->has_rec && p95 > 0) {
    mag = NiceFloor(0.03 * 640 / p95);
    h += "and the residual vectors (observed &#8722; reprojected) magnified <b>&#215;" +
         Fmt(mag, mag < 1 ? 2 : 0) + "</b> (red).";
  } else {
    h += "and no residual vectors (none computed).";
  }
  // The paper's k-means++ selection (Algorithm 1) for each camera's pair with
  // its Dijkstra parent (the reference camera: its first child; without a
  // tree: the camera sharing most points), on the re-triangulated
  // correspondences (u1, v1, u2, v2).
  std::vector<std::vector<Eigen::Vector2d>> chosen(M);
  std::vector<std::string> chosen_note(M);
  if (p->has_rec && p->opt.developer) {
    std::vector<std::vector<std::pair<int, Eigen::Vector2d>>> views(p->rec.points.size());
    for (const auto& r : p->rec.residuals) views[r.point].push_back({r.camera, r.uv});
    for (int i = 0; i < M; ++i) {
      int partner = cal.cameras[i].parent >= 0 ? cal.cameras[i].parent : -1;
      for (int j = 0; j < M && partner < 0; ++j)
        if (cal.cameras[j].parent == i) partner = j;
      if (partner < 0) {
        std::vector<int> common(M, 0);
        for (const auto& v : views) {
          bool has_i = false;
          for (const auto& e : v) has_i = has_i || e.first == i;
          if (has_i)
            for (const auto& e : v)
              if (e.first != i) ++common[e.first];
        }
        const int best =
            static_cast<int>(std::max_element(common.begin(), common.end()) - common.begin());
        if (common[best] > 0) partner = best;
      }
      if (partner < 0) continue;
      std::vector<Eigen::Vector4d> x;
      std::vector<Eigen::Vector2d> uv_i;
      for (const auto& v : views) {
        const Eigen::Vector2d *a = nullptr, *b = nullptr;
        for (const auto& e : v) {
          if (e.first == i) a = &e.second;
          if (e.first == partner) b = &e.second;
        }
        if (a && b) {
          x.push_back(Eigen::Vector4d(a->x(), a->y(), b->x(), b->y()));
          uv_i.push_back(*a);
        }
      }
      if (x.size() < 2) continue;
      PointSelectionOptions so;
      so.k = p->opt.kmeans_points;
      for (int k : SelectPointsKMeansPP(x, so)) chosen[i].push_back(uv_i[k]);
      chosen_note[i] = "k-means++: " + std::to_string(chosen[i].size()) + " of " +
                       std::to_string(x.size()) + " correspondences with " + CamName(partner);
    }
    h += " Orange rings: the points the paper's k-means++ selection (Algorithm 1, k = " +
         std::to_string(p->opt.kmeans_points) +
         ", seed 1) picks from the correspondences with the camera's Dijkstra parent.";
  }
  h += "</p>\n";
  h += "<div class=\"cards\">\n";
  for (int i = 0; i < M; ++i) {
    const ReportCamera& c = cal.cameras[i];
    int w = 0, hh = 0;
    if (c.has_intrinsics) {
      w = c.camera.width;
      hh = c.camera.height;
    } else if (i < static_cast<int>(p->in.dataset.cameras.size())) {
      w = p->in.dataset.cameras[i].width;
      hh = p->in.dataset.cameras[i].height;
    }
    h += std::string("<div class=\"card") + (c.calibrated ? "" : " uncal") + "\"><h3>" +
         CamName(i) + (c.calibrated ? "" : " &#8212; NOT CALIBRATED") + "</h3>";
    if (w <= 0 || hh <= 0) {
      h += "<p class=\"note\">image size unknown</p></div>\n";
      continue;
    }
    const double W = 320, s = W / w, H = hh * s;
    Svg svg(W, H);
    svg.Rect(0, 0, W, H, Svg::Attr("fill", "#f7f8fa"));
    const int gx = capture.grid_cols, gy = capture.grid_rows;
    std::vector<int> cnt(gx * gy, 0);
    Camera frame;
    frame.width = w;
    frame.height = hh;
    for (const auto& uv : obs[i]) ++cnt[CoverageCell(frame, uv, gx, gy)];
    const int maxc = *std::max_element(cnt.begin(), cnt.end());
    int covered = 0;
    for (int y = 0; y < gy; ++y) {
      for (int x = 0; x < gx; ++x) {
        const int n = cnt[y * gx + x];
        covered += n > 0;
        const double op = n == 0 ? 0.55 : 0.12 + 0.5 * std::log1p(n) / std::log1p(maxc);
        svg.Rect(x * W / gx, y * H / gy, W / gx, H / gy,
                 Svg::Attr("fill", n == 0 ? "#f6c9c4" : "#5cb85c") + Svg::Attr("fill-opacity", op) +
                     Svg::Attr("stroke", "#ffffff") + Svg::Attr("stroke-width", 0.6));
      }
    }
    const size_t step =
        std::max<size_t>(1, obs[i].size() / std::max(1, p->opt.max_points_per_camera));
    for (size_t k = 0; k < obs[i].size(); k += step)
      svg.Circle((obs[i][k].x() + 0.5) * s, (obs[i][k].y() + 0.5) * s, 1.1,
                 Svg::Attr("fill", "#1f3b73") + Svg::Attr("fill-opacity", 0.45));
    for (const auto& uv : chosen[i])
      svg.Circle((uv.x() + 0.5) * s, (uv.y() + 0.5) * s, 2.2,
                 Svg::Attr("fill", "none") + Svg::Attr("stroke", "#ff7f0e") +
                     Svg::Attr("stroke-width", 0.8) + Svg::Attr("stroke-opacity", 0.85));
    const size_t rstep =
        std::max<size_t>(1, res[i].size() / std::max(1, p->opt.max_residual_vectors));
    for (size_t k = 0; k < res[i].size(); k += rstep) {
      const ReportResidual& r = *res[i][k];
      const Eigen::Vector2d a = (r.uv + Eigen::Vector2d::Constant(0.5)) * s;
      const Eigen::Vector2d b = a + mag * s * r.residual;
      svg.Line(a.x(), a.y(), b.x(), b.y(),
               Svg::Attr("stroke", "#d62728") + Svg::Attr("stroke-width", 0.9) +
                   Svg::Attr("stroke-opacity", 0.8));
    }
    svg.Rect(0.5, 0.5, W - 1, H - 1,
             Svg::Attr("fill", "none") + Svg::Attr("stroke", c.calibrated ? "#667" : "#c62828") +
                 Svg::Attr("stroke-width", c.calibrated ? 1 : 3));
    h += svg.Str();
    std::vector<double> m;
    for (const auto* r : res[i]) m.push_back(r->residual.norm());
    h += "<p class=\"small\">" + std::to_string(w) + "&#215;" + std::to_string(hh) + " px; " +
         std::to_string(num_blobs[i]) + " blobs, " + std::to_string(obs[i].size()) +
         " of them wand markers in " + std::to_string(wand_views[i]) + " frames; coverage " +
         std::to_string(static_cast<int>(std::lround(100.0 * covered / (gx * gy)))) + "% of " +
         std::to_string(gx * gy) + " cells";
    if (!m.empty())
      h += "; residual RMS " + Fmt(Rms(m), 3) + " px (" + std::to_string(m.size()) + ")";
    if (!chosen_note[i].empty()) h += "; " + chosen_note[i];
    if (!c.calibrated) h += "<br><span class=\"bad\">" + Esc(c.reason) + "</span>";
    h += "</p></div>\n";
  }
  h += "</div></section>\n";
}

}  // namespace report_internal
}  // namespace vsn
