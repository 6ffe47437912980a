#include "host/lib/report/svg.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <initializer_list>

namespace vsn {

std::string XmlEscape(const std::string& text) {
  std::string out;
  out.reserve(text.size() + 8);
  const size_t n = text.size();
  for (size_t i = 0; i < n; ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    switch (c) {
      case '&':
        out += "&amp;";
        continue;
      case '<':
        out += "&lt;";
        continue;
      case '>':
        out += "&gt;";
        continue;
      case '"':
        out += "&quot;";
        continue;
      case '\'':
        out += "&#39;";
        continue;
      default:
        break;
    }
    if (c < 0x20) {
      if (c == '\t' || c == '\n') out += static_cast<char>(c);
      continue;  // other control characters are not XML
    }
    if (c < 0x80) {
      out += static_cast<char>(c);
      continue;
    }
    // A UTF-8 sequence: copy it whole when valid, else '?'.
    int len = 0;
    if ((c & 0xE0) == 0xC0 && c >= 0xC2)
      len = 2;
    else if ((c & 0xF0) == 0xE0)
      len = 3;
    else if ((c & 0xF8) == 0xF0 && c <= 0xF4)
      len = 4;
    bool ok = len > 0 && i + len <= n;
    for (int k = 1; ok && k < len; ++k)
      ok = (static_cast<unsigned char>(text[i + k]) & 0xC0) == 0x80;
    if (ok) {
      out.append(text, i, len);
      i += len - 1;
    } else {
      out += '?';
    }
  }
  return out;
}

std::string SvgNum(double x) {
  if (!std::isfinite(x)) return "0";
  if (std::fabs(x) < 5e-5) return "0";
  char buf[32];
  // Drawing coordinates: two decimals are plenty and keep the file small.
  if (std::fabs(x) < 1e6) {
    std::snprintf(buf, sizeof buf, "%.2f", x);
    // Trim trailing zeros ("12.50" -> "12.5", "3.00" -> "3").
    std::string s(buf);
    while (!s.empty() && s.back() == '0') s.pop_back();
    if (!s.empty() && s.back() == '.') s.pop_back();
    if (s == "-0") s = "0";
    return s;
  }
  std::snprintf(buf, sizeof buf, "%.4g", x);
  return buf;
}

Svg::Svg(double width, double height) : width_(width), height_(height) {}

std::string Svg::Attr(const std::string& name, const std::string& value) {
  return " " + name + "=\"" + XmlEscape(value) + "\"";
}

std::string Svg::Attr(const std::string& name, double value) {
  return " " + name + "=\"" + SvgNum(value) + "\"";
}

namespace {
bool Finite(std::initializer_list<double> xs) {
  for (double x : xs)
    if (!std::isfinite(x)) return false;
  return true;
}
}  // namespace

void Svg::Line(double x1, double y1, double x2, double y2, const std::string& attrs) {
  if (!Finite({x1, y1, x2, y2})) return;
  body_ += "<line x1=\"" + SvgNum(x1) + "\" y1=\"" + SvgNum(y1) + "\" x2=\"" + SvgNum(x2) +
           "\" y2=\"" + SvgNum(y2) + "\"" + attrs + "/>\n";
}

void Svg::Rect(double x, double y, double w, double h, const std::string& attrs) {
  if (!Finite({x, y, w, h})) return;
  if (w < 0) {
    x += w;
    w = -w;
  }
  if (h < 0) {
    y += h;
    h = -h;
  }
  body_ += "<rect x=\"" + SvgNum(x) + "\" y=\"" + SvgNum(y) + "\" width=\"" + SvgNum(w) +
           "\" height=\"" + SvgNum(h) + "\"" + attrs + "/>\n";
}

void Svg::Circle(double cx, double cy, double r, const std::string& attrs) {
  if (!Finite({cx, cy, r}) || r < 0) return;
  body_ += "<circle cx=\"" + SvgNum(cx) + "\" cy=\"" + SvgNum(cy) + "\" r=\"" + SvgNum(r) + "\"" +
           attrs + "/>\n";
}

void Svg::Poly(const std::vector<Eigen::Vector2d>& points, bool closed, const std::string& attrs) {
  if (points.size() < 2) return;
  std::string pts;
  for (const auto& p : points) {
    if (!p.allFinite()) return;
    if (!pts.empty()) pts += ' ';
    pts += SvgNum(p.x()) + "," + SvgNum(p.y());
  }
  body_ +=
      std::string(closed ? "<polygon" : "<polyline") + " points=\"" + pts + "\"" + attrs + "/>\n";
}

void Svg::Text(double x, double y, const std::string& text, const std::string& attrs,
               const std::string& anchor) {
  if (!Finite({x, y})) return;
  body_ += "<text x=\"" + SvgNum(x) + "\" y=\"" + SvgNum(y) + "\"";
  if (anchor != "start") body_ += Attr("text-anchor", anchor);
  body_ += attrs + ">" + XmlEscape(text) + "</text>\n";
}

void Svg::BeginGroup(const std::string& attrs, const std::string& title) {
  body_ += "<g" + attrs + ">";
  if (!title.empty()) body_ += "<title>" + XmlEscape(title) + "</title>";
  body_ += "\n";
  ++open_groups_;
}

void Svg::EndGroup() {
  if (open_groups_ == 0) return;
  body_ += "</g>\n";
  --open_groups_;
}

void Svg::Arrow(double x1, double y1, double x2, double y2, const std::string& color,
                double width) {
  if (!Finite({x1, y1, x2, y2})) return;
  Line(x1, y1, x2, y2, Attr("stroke", color) + Attr("stroke-width", width));
  const double dx = x2 - x1, dy = y2 - y1, len = std::hypot(dx, dy);
  if (len < 1e-9) return;
  const double ux = dx / len, uy = dy / len, h = std::min(8.0, 0.4 * len) + 2 * width;
  std::vector<Eigen::Vector2d> head = {{x2, y2},
                                       {x2 - h * ux + 0.45 * h * uy, y2 - h * uy - 0.45 * h * ux},
                                       {x2 - h * ux - 0.45 * h * uy, y2 - h * uy + 0.45 * h * ux}};
  Poly(head, true, Attr("fill", color));
}

std::string Svg::Str() const {
  std::string s = "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 " + SvgNum(width_) +
                  " " + SvgNum(height_) + "\" width=\"" + SvgNum(width_) + "\" height=\"" +
                  SvgNum(height_) + "\" class=\"fig\">\n" + body_;
  for (int i = 0; i < open_groups_; ++i) s += "</g>\n";
  s += "</svg>\n";
  return s;
}

}  // namespace vsn
