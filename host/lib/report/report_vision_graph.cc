// The vision graph section: cameras on a circle, pairwise edges with their RMS, the
// Dijkstra tree; the adjacency and common-frame matrices and the Dijkstra paths.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "host/lib/report/report_page.h"
#include "host/lib/report/svg.h"

namespace vsn {
namespace report_internal {

void VisionGraphSection(Page* p) {
  const auto& cal = p->cal;
  const int M = cal.num_cameras;
  std::string& h = p->html;
  h += "<section id=\"graph\"><h2>Vision graph</h2>\n";
  bool has_parent = false;
  for (const auto& c : cal.cameras) has_parent = has_parent || c.parent >= -1;
  const bool has_rms = cal.pair_rms.rows() == M;
  if (!has_rms && !has_parent) {
    p->Note(
        "calibration.yaml has neither the pairwise RMS matrix (vision_graph_rms) nor the "
        "Dijkstra parents: no graph to draw.");
    h += "</section>\n";
    return;
  }
  h += "<p>Nodes are cameras; an edge joins two cameras whose pairwise calibration succeeded, "
       "labelled with its RMS reprojection error (px). Heavy blue edges are the Dijkstra tree "
       "from the reference camera (gold); red nodes are not calibrated.</p>\n";
  const double W = 560, H = 520, cx = W / 2, cy = H / 2 + 5, R = std::min(W, H) / 2 - 50;
  Svg svg(W, H);
  std::vector<Eigen::Vector2d> pos(M);
  for (int i = 0; i < M; ++i) {
    const double a = -M_PI / 2 + 2 * M_PI * i / M;
    pos[i] = Eigen::Vector2d(cx + R * std::cos(a), cy + R * std::sin(a));
  }
  auto is_tree = [&](int a, int b) {
    return cal.cameras[b].parent == a || cal.cameras[a].parent == b;
  };
  // Edges first, tree edges on top.
  for (int pass = 0; pass < 2; ++pass) {
    for (int a = 0; a < M; ++a) {
      for (int b = a + 1; b < M; ++b) {
        const bool tree = is_tree(a, b);
        const bool edge =
            has_rms ? (cal.pair_rms(a, b) >= 0 && std::isfinite(cal.pair_rms(a, b))) : tree;
        if (!edge || (pass == 0) == tree) continue;
        svg.Line(pos[a].x(), pos[a].y(), pos[b].x(), pos[b].y(),
                 tree ? Svg::Attr("stroke", "#1f4e9c") + Svg::Attr("stroke-width", 4.5)
                      : Svg::Attr("stroke", "#9aa3ad") + Svg::Attr("stroke-width", 1.2));
      }
    }
  }
  // Labels (for big graphs only those of the tree).
  if (has_rms) {
    for (int a = 0; a < M; ++a) {
      for (int b = a + 1; b < M; ++b) {
        const double w = cal.pair_rms(a, b);
        if (!(w >= 0) || !std::isfinite(w)) continue;
        const bool tree = is_tree(a, b);
        if (M > 16 && !tree) continue;
        // Along the edge, staggered so that crossing edges' labels do not coincide.
        const double f = 0.5 + 0.12 * (((a + b) % 3) - 1);
        const Eigen::Vector2d m = pos[a] + f * (pos[b] - pos[a]);
        const std::string label = Fmt(w, w < 10 ? 3 : 1);
        const double tw = 6.2 * label.size() + 6;
        svg.Rect(m.x() - tw / 2, m.y() - 8, tw, 15,
                 Svg::Attr("fill", "white") + Svg::Attr("fill-opacity", 0.85) + Svg::Attr("rx", 3) +
                     Svg::Attr("stroke", tree ? "#1f4e9c" : "#c8cdd2"));
        svg.Text(m.x(), m.y() + 3.5, label,
                 Svg::Attr("font-size", 10.5) + Svg::Attr("fill", tree ? "#1f4e9c" : "#444") +
                     (tree ? Svg::Attr("font-weight", "bold") : ""),
                 "middle");
      }
    }
  }
  for (int i = 0; i < M; ++i) {
    const auto& c = cal.cameras[i];
    const bool ref = i == cal.reference_camera;
    std::string title = CamName(i);
    if (!c.calibrated) title += " — not calibrated: " + c.reason;
    if (ref) title += " (reference)";
    svg.BeginGroup("", title);
    if (ref)
      svg.Circle(pos[i].x(), pos[i].y(), 24,
                 Svg::Attr("fill", "none") + Svg::Attr("stroke", "#b8860b") +
                     Svg::Attr("stroke-width", 2));
    svg.Circle(pos[i].x(), pos[i].y(), 19,
               Svg::Attr("fill", !c.calibrated ? "#fbd5d5"
                                 : ref         ? "#ffd966"
                                               : "#eef3fb") +
                   Svg::Attr("stroke", !c.calibrated ? "#c62828" : "#1f4e9c") +
                   Svg::Attr("stroke-width", 2) +
                   (!c.calibrated ? Svg::Attr("stroke-dasharray", "4 3") : ""));
    svg.Text(pos[i].x(), pos[i].y() + 4.5, CamName(i),
             Svg::Attr("font-size", 11.5) + Svg::Attr("font-weight", "bold") +
                 Svg::Attr("fill", !c.calibrated ? "#c62828" : "#1b2a41"),
             "middle");
    if (!c.calibrated)
      svg.Text(pos[i].x(), pos[i].y() + 34, "not calibrated",
               Svg::Attr("font-size", 10.5) + Svg::Attr("fill", "#c62828"), "middle");
    svg.EndGroup();
  }
  h += "<div class=\"row\"><div class=\"panel\">" + svg.Str() + "</div>\n";

  // The adjacency matrix (the paper's Fig. 15a).
  h += "<div class=\"panel\">";
  if (has_rms) {
    std::vector<double> edges;
    for (int a = 0; a < M; ++a)
      for (int b = a + 1; b < M; ++b)
        if (cal.pair_rms(a, b) >= 0 && std::isfinite(cal.pair_rms(a, b)))
          edges.push_back(cal.pair_rms(a, b));
    const double medw = edges.empty() ? 0 : Percentile(edges, 0.5);
    auto skipped = [&](int a, int b) {
      return cal.pair_skipped.rows() == M && cal.pair_skipped(a, b) != 0;
    };
    int num_skipped = 0;
    h += "<h3>Adjacency matrix (pairwise RMS, px)</h3><div class=\"scroll\"><table "
         "class=\"matrix\"><tr><th></th>";
    for (int b = 0; b < M; ++b) h += "<th>" + CamName(b) + "</th>";
    h += "</tr>\n";
    for (int a = 0; a < M; ++a) {
      h += "<tr><th>" + CamName(a) + "</th>";
      for (int b = 0; b < M; ++b) {
        const double w = cal.pair_rms(a, b);
        if (a == b) {
          h += "<td class=\"diag\">&#8212;</td>";
        } else if ((!(w >= 0) || !std::isfinite(w)) && skipped(a, b)) {
          h += "<td class=\"skip\">skipped</td>";
          ++num_skipped;
        } else if (!(w >= 0) || !std::isfinite(w)) {
          h += "<td class=\"inf\">INF</td>";
        } else {
          // Green at the median edge to orange at 3x it (where calibrate calls a
          // camera's pairwise fits suspect): relative to the noise, not to the
          // best edge.
          const double f = std::clamp(medw > 0 ? (w / medw - 1) / 2 : 0, 0.0, 1.0);
          char style[96];
          std::snprintf(style, sizeof style, "background:hsl(%d,70%%,%d%%)",
                        static_cast<int>(120 - 90 * f), static_cast<int>(88 - 10 * f));
          h += std::string("<td style=\"") + style + "\"" +
               (is_tree(a, b) ? " class=\"tree\"" : "") + ">" + Fmt(w, 3) + "</td>";
        }
      }
      h += "</tr>\n";
    }
    h += "</table></div><p class=\"small\">INF: no edge (too few common frames or an insane "
         "pairwise error). Bold: on the Dijkstra tree.";
    if (num_skipped > 0)
      h += " skipped: not calibrated by design (" + std::to_string(num_skipped / 2) +
           " pairs; the partner limit calibrates each camera's pairs with most common frames, "
           "and more only where the graph would split); not a failure.";
    h += "</p>\n";
  } else {
    p->Note(
        "no pairwise RMS matrix (vision_graph_rms) in calibration.yaml; only the Dijkstra "
        "tree is drawn.");
  }
  if (cal.common_frames.rows() == M) {
    h += "<h3>Common wand frames per pair</h3><div class=\"scroll\"><table "
         "class=\"matrix\"><tr><th></th>";
    for (int b = 0; b < M; ++b) h += "<th>" + CamName(b) + "</th>";
    h += "</tr>\n";
    for (int a = 0; a < M; ++a) {
      h += "<tr><th>" + CamName(a) + "</th>";
      for (int b = 0; b < M; ++b)
        h += a == b ? "<td class=\"diag\">&#8212;</td>"
                    : "<td" + std::string(cal.common_frames(a, b) == 0 ? " class=\"inf\"" : "") +
                          ">" + std::to_string(cal.common_frames(a, b)) + "</td>";
      h += "</tr>\n";
    }
    h += "</table></div>\n";
  }
  if (has_parent) {
    h += "<p class=\"small\">Dijkstra paths: ";
    for (int i = 0; i < M; ++i) {
      if (i == cal.reference_camera) continue;
      std::string path = CamName(i);
      int cur = i, guard = 0;
      while (cal.cameras[cur].parent >= 0 && guard++ < M) {
        cur = cal.cameras[cur].parent;
        path += " &#8592; " + CamName(cur);
      }
      if (cur != cal.reference_camera) path += " (unreachable)";
      h += path + (i + 1 < M ? "; " : "");
    }
    h += "</p>\n";
  }
  h += "</div></div></section>\n";
}

}  // namespace report_internal
}  // namespace vsn
