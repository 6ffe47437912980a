// Small helpers the report's parts share: number formatting, HTML escaping,
// camera names and colours, percentiles and axis ticks. Internal to the
// report (host/lib/report*.cc); not part of its interface (report.h).
#pragma once

#include <string>
#include <vector>

namespace vsn {
namespace report_internal {

// x with `decimals` decimals; "n/a" for NaN, "INF"/"-INF"; never "-0.000".
std::string Fmt(double x, int decimals);
// XML/HTML text escaping (XmlEscape, svg.h).
std::string Esc(const std::string& s);
// "cam<i>".
std::string CamName(int i);
// Camera i's colour: a qualitative palette (colour-blind friendly, Tableau 10).
const char* CamColor(int i);
// Linear-interpolated percentile p in [0, 1] (0 for an empty v).
double Percentile(std::vector<double> v, double p);
// Root mean square (0 for an empty v).
double Rms(const std::vector<double>& v);
// 1, 2 or 5 times a power of ten, >= x.
double NiceCeil(double x);
// 1, 2 or 5 times a power of ten, <= x.
double NiceFloor(double x);
// An axis tick's label, with as many decimals as the step needs.
std::string TickLabel(double v, double step);

}  // namespace report_internal
}  // namespace vsn
