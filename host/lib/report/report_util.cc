#include "host/lib/report/report_util.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "host/lib/report/svg.h"

namespace vsn {
namespace report_internal {

std::string Fmt(double x, int decimals) {
  if (!std::isfinite(x)) return std::isnan(x) ? "n/a" : (x > 0 ? "INF" : "-INF");
  if (std::fabs(x) < 0.5 * std::pow(10.0, -decimals)) x = 0;  // no "-0.000"
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, x);
  return buf;
}

std::string Esc(const std::string& s) {
  return XmlEscape(s);
}

std::string CamName(int i) {
  return "cam" + std::to_string(i);
}

const char* CamColor(int i) {
  static const char* kColors[] = {"#4e79a7", "#f28e2b", "#59a14f", "#e15759", "#76b7b2",
                                  "#edc948", "#b07aa1", "#ff9da7", "#9c755f", "#bab0ac"};
  return kColors[((i % 10) + 10) % 10];
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double pos = p * (v.size() - 1);
  const size_t i = static_cast<size_t>(std::floor(pos));
  if (i + 1 >= v.size()) return v.back();
  return v[i] + (pos - i) * (v[i + 1] - v[i]);
}

double Rms(const std::vector<double>& v) {
  if (v.empty()) return 0;
  double s = 0;
  for (double x : v) s += x * x;
  return std::sqrt(s / v.size());
}

double NiceCeil(double x) {
  if (!(x > 0)) return 1;
  const double mag = std::pow(10.0, std::floor(std::log10(x)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * mag >= x * (1 - 1e-12)) return m * mag;
  return 10 * mag;
}
double NiceFloor(double x) {
  if (!(x > 0)) return 1;
  const double mag = std::pow(10.0, std::floor(std::log10(x)));
  for (double m : {5.0, 2.0, 1.0})
    if (m * mag <= x * (1 + 1e-12)) return m * mag;
  return mag;
}

std::string TickLabel(double v, double step) {
  int dec = 0;
  if (step < 1) dec = static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  return Fmt(std::fabs(v) < step * 1e-6 ? 0.0 : v, std::min(dec, 6));
}

}  // namespace report_internal
}  // namespace vsn
