// A tiny SVG writer for the HTML report: every attribute and text is XML
// escaped, numbers are printed compactly and never as nan/inf (a non-finite
// coordinate drops the element), so the output is always well-formed XML.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace vsn {

// Escapes &, <, >, " and ' for XML text and attribute values; drops control
// characters other than tab and newline (not allowed in XML 1.0) and
// replaces invalid UTF-8 bytes with '?'.
std::string XmlEscape(const std::string& text);

// "12.5", "-0.003", "1e+06": %.4g-style, but "0" for -0 and never nan/inf.
std::string SvgNum(double x);

class Svg {
 public:
  // width x height user units; the drawing scales to its container's width
  // (CSS max-width) keeping the aspect ratio.
  Svg(double width, double height);

  // Attributes go in as a preformatted string of name="value" pairs made
  // with Attr() (so values are escaped once, in one place).
  static std::string Attr(const std::string& name, const std::string& value);
  static std::string Attr(const std::string& name, double value);

  void Line(double x1, double y1, double x2, double y2, const std::string& attrs);
  void Rect(double x, double y, double w, double h, const std::string& attrs);
  void Circle(double cx, double cy, double r, const std::string& attrs);
  // Polyline (closed = polygon).
  void Poly(const std::vector<Eigen::Vector2d>& points, bool closed, const std::string& attrs);
  // anchor: "start", "middle" or "end".
  void Text(double x, double y, const std::string& text, const std::string& attrs,
            const std::string& anchor = "start");
  // A tooltip for the next elements: <g><title>..</title> ... </g>.
  void BeginGroup(const std::string& attrs, const std::string& title = "");
  void EndGroup();
  // Arrow from (x1, y1) to (x2, y2) with a small head.
  void Arrow(double x1, double y1, double x2, double y2, const std::string& color,
             double width = 1.5);

  // The <svg> element (no XML declaration, for inline use in HTML).
  std::string Str() const;
  double width() const { return width_; }
  double height() const { return height_; }

 private:
  double width_, height_;
  std::string body_;
  int open_groups_ = 0;
};

}  // namespace vsn
