#include "host/lib/util/yaml_util.h"

#include <cmath>

namespace vsn {

bool ReadSmallMatrix(const cv::FileNode& node, int max_rows, int max_cols, cv::Mat* out,
                     std::string* why) {
  auto fail = [&](const char* w) {
    if (why) *why = w;
    return false;
  };
  if (node.empty() || node.isNone()) return fail("missing");
  if (!node.isMap()) return fail("not an !!opencv-matrix");
  const cv::FileNode rows = node["rows"], cols = node["cols"], dt = node["dt"], data = node["data"];
  if (!rows.isInt() || !cols.isInt() || !dt.isString() || !data.isSeq())
    return fail("not an !!opencv-matrix (rows, cols, dt, data)");
  const int r = static_cast<int>(rows), c = static_cast<int>(cols);
  if (r < 1 || c < 1 || r > max_rows || c > max_cols) return fail("has the wrong size");
  const std::string type = static_cast<std::string>(dt);
  if (type != "d" && type != "f" && type != "i") return fail("must hold numbers (dt d, f or i)");
  if (data.size() != static_cast<size_t>(r) * static_cast<size_t>(c))
    return fail("has a data count that does not match rows x cols");
  cv::Mat m(r, c, CV_64F);
  int i = 0;
  for (const auto& v : data) {
    if (!v.isReal() && !v.isInt()) return fail("has a value that is not a number");
    const double x = static_cast<double>(v);
    if (!std::isfinite(x)) return fail("has a value that is not finite");
    m.at<double>(i / c, i % c) = x;
    ++i;
  }
  *out = m;
  return true;
}

bool ReadNumber(const cv::FileNode& node, double* value) {
  if (node.isInt()) {
    *value = static_cast<int>(node);
    return true;
  }
  if (node.isReal()) {
    *value = static_cast<double>(node);
    return true;
  }
  return false;
}

}  // namespace vsn
