// The histogram section: reprojection residuals and wand-length errors.
#include <algorithm>
#include <cmath>
#include <numeric>

#include "host/lib/report/report_page.h"
#include "host/lib/report/svg.h"

namespace vsn {
namespace report_internal {

namespace {

std::string HistogramSvg(const std::vector<double>& v, double lo, double hi, int bins,
                         const std::string& xlabel, const std::string& color,
                         const std::vector<std::pair<double, std::string>>& marks) {
  const double W = 560, H = 250, ml = 52, mr = 16, mt = 16, mb = 44;
  Svg svg(W, H);
  std::vector<int> cnt(bins, 0);
  int under = 0, over = 0;
  for (double x : v) {
    if (x < lo) {
      ++under;
      continue;
    }
    if (x > hi) {
      ++over;
      continue;
    }
    ++cnt[std::clamp(static_cast<int>((x - lo) / (hi - lo) * bins), 0, bins - 1)];
  }
  const int maxc = std::max(1, *std::max_element(cnt.begin(), cnt.end()));
  const double ystep = NiceCeil(maxc / 5.0), ymax = std::ceil(maxc / ystep) * ystep;
  const double pw = W - ml - mr, ph = H - mt - mb;
  auto X = [&](double x) { return ml + (x - lo) / (hi - lo) * pw; };
  auto Y = [&](double c) { return mt + ph - c / ymax * ph; };
  for (double c = 0; c <= ymax + 1e-9; c += ystep) {
    svg.Line(ml, Y(c), W - mr, Y(c), Svg::Attr("stroke", c == 0 ? "#889" : "#eceff3"));
    svg.Text(ml - 6, Y(c) + 3.5, TickLabel(c, ystep),
             Svg::Attr("font-size", 10) + Svg::Attr("fill", "#556"), "end");
  }
  for (int b = 0; b < bins; ++b) {
    if (!cnt[b]) continue;
    const double x0 = X(lo + (hi - lo) * b / bins), x1 = X(lo + (hi - lo) * (b + 1) / bins);
    svg.Rect(x0 + 0.5, Y(cnt[b]), std::max(0.5, x1 - x0 - 1), Y(0) - Y(cnt[b]),
             Svg::Attr("fill", color));
  }
  const double xstep = NiceCeil((hi - lo) / 8);
  for (double x = std::ceil(lo / xstep) * xstep; x <= hi + 1e-9 * xstep; x += xstep) {
    svg.Line(X(x), Y(0), X(x), Y(0) + 4, Svg::Attr("stroke", "#889"));
    svg.Text(X(x), Y(0) + 16, TickLabel(x, xstep),
             Svg::Attr("font-size", 10) + Svg::Attr("fill", "#556"), "middle");
  }
  svg.Text(ml + pw / 2, H - 6, xlabel, Svg::Attr("font-size", 11.5) + Svg::Attr("fill", "#334"),
           "middle");
  svg.Text(14, mt + ph / 2, "count",
           Svg::Attr("font-size", 11) + Svg::Attr("fill", "#334") +
               Svg::Attr("transform", "rotate(-90 14 " + SvgNum(mt + ph / 2) + ")"),
           "middle");
  int k = 0;
  for (const auto& m : marks) {
    if (m.first < lo || m.first > hi) continue;
    svg.Line(X(m.first), mt, X(m.first), Y(0),
             Svg::Attr("stroke", "#c62828") + Svg::Attr("stroke-width", 1.5) +
                 Svg::Attr("stroke-dasharray", "5 3"));
    svg.Text(X(m.first) + 4, mt + 12 + 13 * k++, m.second,
             Svg::Attr("font-size", 10.5) + Svg::Attr("fill", "#c62828"));
  }
  if (under || over)
    svg.Text(W - mr, mt + 10,
             (under ? std::to_string(under) + " below" : "") + (under && over ? ", " : "") +
                 (over ? std::to_string(over) + " beyond the axis" : ""),
             Svg::Attr("font-size", 10) + Svg::Attr("fill", "#777"), "end");
  return svg.Str();
}

}  // namespace

void HistogramSection(Page* p) {
  std::string& h = p->html;
  h += "<section id=\"histograms\"><h2>Residuals and wand lengths</h2>\n";
  if (!p->has_rec) {
    p->Note(p->in.has_dataset ? "no residuals: no calibrated camera pair sees the wand."
                              : "no dataset folder given: no residual or wand-length histograms.");
    h += "</section>\n";
    return;
  }
  h += "<div class=\"row\">";
  std::vector<double> mags;
  for (const auto& r : p->rec.residuals) mags.push_back(r.residual.norm());
  if (!mags.empty()) {
    const double rms = Rms(mags), hi = NiceCeil(std::max(1e-6, Percentile(mags, 0.995)) * 1.05);
    h += "<div class=\"panel\"><h3>Reprojection residuals &#8214;p &#8722; p&#770;&#8214;</h3>" +
         HistogramSvg(mags, 0, hi, 40, "residual (px)", "#4e79a7",
                      {{rms, "RMS " + Fmt(rms, 3) + " px"}}) +
         "<p class=\"small\">" + std::to_string(mags.size()) + " marker observations; median " +
         Fmt(Percentile(mags, 0.5), 3) + " px, 95% " + Fmt(Percentile(mags, 0.95), 3) +
         " px, max " + Fmt(*std::max_element(mags.begin(), mags.end()), 3) + " px.</p></div>\n";
  }
  const auto& e = p->rec.wand_length_error;
  if (!e.empty()) {
    std::vector<double> mm;
    for (double x : e) mm.push_back(1000 * x);
    std::vector<double> a;
    for (double x : mm) a.push_back(std::fabs(x));
    const double lim = NiceCeil(std::max(1e-6, Percentile(a, 0.995)) * 1.05);
    const double rms = Rms(mm);
    double mean = std::accumulate(mm.begin(), mm.end(), 0.0) / mm.size();
    h += "<div class=\"panel\"><h3>Wand length error (reconstructed &#8722; true)</h3>" +
         HistogramSvg(mm, -lim, lim, 40, "length error (mm)", "#59a14f",
                      {{0, "0"}, {mean, "mean " + Fmt(mean, 3) + " mm"}}) +
         "<p class=\"small\">" + std::to_string(mm.size()) +
         " frames with the whole wand triangulated (true length " +
         Fmt(p->in.dataset.wand.Length() * 1000, 1) + " mm); RMS " + Fmt(rms, 3) + " mm" +
         (p->cal.wand_length_rms >= 0 ? " (calibration.yaml: &#949;<sub>d</sub> = " +
                                            Fmt(p->cal.wand_length_rms * 1000, 3) + " mm)"
                                      : "") +
         ". " + std::to_string(p->rec.wand_frames_tried - static_cast<int>(mm.size())) +
         " frame(s) left out: no subset of their points has the wand's shape within " +
         Fmt(p->opt.wand_gate * p->in.dataset.wand.Length() * 1000, 0) +
         " mm (blobs associated wrongly without labels).</p></div>\n";
  } else {
    h += "<div class=\"panel\">";
    p->Note("no frame with the whole wand triangulated: no wand-length histogram.");
    h += "</div>";
  }
  h += "</div></section>\n";
}

}  // namespace report_internal
}  // namespace vsn
