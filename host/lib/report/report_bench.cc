// The noise-sweep section (developer): the bench JSON as a table and charts,
// beside the figures the paper reports.
#include <algorithm>
#include <cmath>

#include "host/lib/report/report_json.h"
#include "host/lib/report/report_page.h"
#include "host/lib/report/svg.h"

namespace vsn {
namespace report_internal {

void BenchSection(Page* p) {
  std::string& h = p->html;
  h += "<section id=\"sweep\"><h2>Noise sweep</h2>\n";
  // Values the paper states (issue 5 quotes them): Table II at sigma = 1 px
  // and its noise-free simulation.
  const std::string paper =
      "<p class=\"small\">The paper (Deng et al. 2020) reports, on its simulation, a reprojection "
      "error of 1.35 px at &#963; = 1.0 px (Table II) and 0.2158 px with a camera error of 0.31 mm "
      "when noise-free. Its &#949;<sub>r</sub> is per coordinate: the 2-D RMS over &#8730;2.</p>\n";
  if (p->in.bench_path.empty()) {
    h += "<p class=\"note\">no sweep yet: run <code>make bench</code> (it writes "
         "<code>build/bench/calibrate_noise.json</code>).</p>\n" +
         paper + "</section>\n";
    return;
  }
  Json j;
  std::string sigma_key;
  const Json* sweep = ParseJson(p->in.bench_json, &j) ? FindSweep(j, &sigma_key) : nullptr;
  if (!sweep) {
    p->Note(p->in.bench_path + ": no sweep found (an array of objects with a sigma key).");
    h += paper + "</section>\n";
    return;
  }
  // Numeric columns, in the order of the first row.
  std::vector<std::string> cols;
  for (const auto& m : sweep->items[0].members)
    if (m.second.type == Json::kNumber && m.first != sigma_key) cols.push_back(m.first);
  std::vector<double> sig;
  std::vector<std::vector<double>> val(cols.size());
  for (const auto& row : sweep->items) {
    const Json* s = row.Get(sigma_key);
    if (!s || s->type != Json::kNumber) continue;
    sig.push_back(s->number);
    for (size_t c = 0; c < cols.size(); ++c) {
      const Json* x = row.Get(cols[c]);
      val[c].push_back(x && x->type == Json::kNumber ? x->number : NAN);
    }
  }
  h += "<p>From <code>" + Esc(p->in.bench_path) + "</code>.</p>\n";
  // Table.
  h += "<div class=\"scroll\"><table class=\"data\"><tr><th>" + Esc(sigma_key) + "</th>";
  for (const auto& c : cols) h += "<th>" + Esc(c) + "</th>";
  h += "</tr>\n";
  for (size_t r = 0; r < sig.size(); ++r) {
    h += "<tr><td class=\"num\">" + Fmt(sig[r], 3) + "</td>";
    for (size_t c = 0; c < cols.size(); ++c)
      h += "<td class=\"num\">" + Fmt(val[c][r], 4) + "</td>";
    h += "</tr>\n";
  }
  h += "</table></div>\n";
  // Charts: one per column group (px-like and the others), lines against sigma.
  auto chart = [&](const std::vector<size_t>& which, const std::string& ylabel) {
    if (which.empty() || sig.size() < 2) return std::string();
    const double W = 560, H = 280, ml = 56, mr = 150, mt = 16, mb = 40;
    Svg svg(W, H);
    double x0 = *std::min_element(sig.begin(), sig.end()),
           x1 = *std::max_element(sig.begin(), sig.end());
    double y1 = 0;
    for (size_t c : which)
      for (double y : val[c])
        if (std::isfinite(y)) y1 = std::max(y1, y);
    if (ylabel.find("px") != std::string::npos && x0 <= 1.0 && x1 >= 1.0) y1 = std::max(y1, 1.35);
    if (!(x1 > x0)) x1 = x0 + 1;
    const double ystep = NiceCeil(std::max(y1, 1e-9) / 5), ymax = std::ceil(y1 / ystep) * ystep;
    const double pw = W - ml - mr, ph = H - mt - mb;
    auto X = [&](double x) { return ml + (x - x0) / (x1 - x0) * pw; };
    auto Y = [&](double y) { return mt + ph - y / (ymax > 0 ? ymax : 1) * ph; };
    for (double y = 0; y <= ymax + 1e-12; y += ystep) {
      svg.Line(ml, Y(y), ml + pw, Y(y), Svg::Attr("stroke", y == 0 ? "#889" : "#eceff3"));
      svg.Text(ml - 6, Y(y) + 3.5, TickLabel(y, ystep),
               Svg::Attr("font-size", 10) + Svg::Attr("fill", "#556"), "end");
    }
    const double xstep = NiceCeil((x1 - x0) / 8);
    for (double x = std::ceil(x0 / xstep) * xstep; x <= x1 + 1e-9; x += xstep)
      svg.Text(X(x), Y(0) + 16, TickLabel(x, xstep),
               Svg::Attr("font-size", 10) + Svg::Attr("fill", "#556"), "middle");
    svg.Text(ml + pw / 2, H - 6, "pixel noise " + sigma_key, Svg::Attr("font-size", 11.5),
             "middle");
    svg.Text(ml, 11, ylabel, Svg::Attr("font-size", 11) + Svg::Attr("fill", "#334"));
    int k = 0;
    for (size_t c : which) {
      std::vector<Eigen::Vector2d> line;
      for (size_t r = 0; r < sig.size(); ++r)
        if (std::isfinite(val[c][r])) line.push_back({X(sig[r]), Y(val[c][r])});
      svg.Poly(line, false,
               Svg::Attr("fill", "none") + Svg::Attr("stroke", CamColor(k)) +
                   Svg::Attr("stroke-width", 2));
      for (const auto& q : line) svg.Circle(q.x(), q.y(), 3, Svg::Attr("fill", CamColor(k)));
      svg.Line(ml + pw + 12, mt + 10 + 16 * k, ml + pw + 30, mt + 10 + 16 * k,
               Svg::Attr("stroke", CamColor(k)) + Svg::Attr("stroke-width", 2));
      svg.Text(ml + pw + 34, mt + 14 + 16 * k, cols[c], Svg::Attr("font-size", 10));
      ++k;
    }
    if (ylabel.find("px") != std::string::npos && x0 <= 1.0 && x1 >= 1.0) {
      svg.Circle(
          X(1.0), Y(1.35), 5,
          Svg::Attr("fill", "none") + Svg::Attr("stroke", "#000") + Svg::Attr("stroke-width", 2));
      svg.Text(X(1.0) + 8, Y(1.35) - 6, "paper, Table II: 1.35", Svg::Attr("font-size", 10));
    }
    return "<div class=\"panel\">" + svg.Str() + "</div>";
  };
  std::vector<size_t> px, other;
  for (size_t c = 0; c < cols.size(); ++c) {
    const std::string& n = cols[c];
    if (n.find("paper") != std::string::npos && n.find("px") == std::string::npos &&
        n.find("reproj") == std::string::npos)
      other.push_back(c);
    else if (n.find("px") != std::string::npos || n.find("reproj") != std::string::npos)
      px.push_back(c);
    else if (n.find("mm") != std::string::npos || n.find("err") != std::string::npos ||
             n.find("center") != std::string::npos || n.find("centre") != std::string::npos ||
             n.find("length") != std::string::npos)
      other.push_back(c);
  }
  h += "<div class=\"row\">" + chart(px, "reprojection (px)") + chart(other, "reconstruction") +
       "</div>\n" + paper + "</section>\n";
}

}  // namespace report_internal
}  // namespace vsn
