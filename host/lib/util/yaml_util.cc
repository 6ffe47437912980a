#include "host/lib/util/yaml_util.h"

#include <sys/stat.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <string_view>
#include <vector>

#include <opencv2/core/eigen.hpp>

#include "host/lib/util/io_util.h"

namespace vsn {

namespace {

// A line of the text as OpenCV's YAML reader can start one: the text is cut
// at '\n' and also at '\r' (where OpenCV drops the rest of its line), so
// every place OpenCV sees as column 0 begins one of these.
struct TextLine {
  std::string_view text;  // without the line break
  int number;             // 1-based, counting '\n' as OpenCV does
};

std::vector<TextLine> SplitLines(std::string_view text) {
  std::vector<TextLine> lines;
  int number = 1;
  size_t start = 0;
  for (size_t i = 0; i <= text.size(); ++i) {
    if (i < text.size() && text[i] != '\n' && text[i] != '\r') continue;
    lines.push_back({text.substr(start, i - start), number});
    if (i < text.size() && text[i] == '\n') ++number;
    start = i + 1;
  }
  return lines;
}

std::string_view StripSpaces(std::string_view s) {
  const size_t k = s.find_first_not_of(' ');
  return k == std::string_view::npos ? std::string_view() : s.substr(k);
}

// Blank or a comment: OpenCV's skipSpaces passes over it.
bool IsBlank(std::string_view s) {
  const std::string_view t = StripSpaces(s);
  return t.empty() || t[0] == '#';
}

bool StartsWith(std::string_view s, const char* prefix) {
  return s.compare(0, std::strlen(prefix), prefix) == 0;
}

constexpr std::string_view kBom = "\xEF\xBB\xBF";

}  // namespace

bool CheckYamlText(const std::string& text, int* line, std::string* why) {
  auto fail = [&](int n, const char* w) {
    if (line) *line = n;
    if (why) *why = w;
    return false;
  };
  std::string_view body(text);
  if (StartsWith(body, kBom.data())) body.remove_prefix(kBom.size());
  const std::vector<TextLine> lines = SplitLines(body);
  for (const TextLine& l : lines)
    if (l.text.find('\0') != std::string_view::npos) return fail(l.number, "a NUL byte");
  // 1. The header, as OpenCV's first pass reads it: blank lines, comments,
  //    directives ('%', e.g. %YAML:1.0) and at most one "---".
  size_t i = 0;
  for (; i < lines.size(); ++i) {
    const std::string_view t = StripSpaces(lines[i].text);
    if (IsBlank(t) || t[0] == '%') continue;
    if (StartsWith(t, "---")) {
      if (!IsBlank(t.substr(3)))
        return fail(lines[i].number, "text after '---' on its line (start the keys on the next)");
      for (++i; i < lines.size() && IsBlank(lines[i].text);) ++i;
    }
    break;
  }
  if (i == lines.size()) return true;  // no document: OpenCV reads nothing
  // 2. The top-level collection: in column 0, block style, untagged, so that
  //    it ends only at the end of the text or at a line starting "...".
  const TextLine& root = lines[i];
  if (root.text[0] == ' ') return fail(root.number, "the top-level keys must start in column 0");
  if (root.text[0] == '{' || root.text[0] == '[' || root.text[0] == '!')
    return fail(root.number, "the top level must be a block-style map (key: value lines)");
  // 3. After an end-of-document marker, nothing but blank lines and comments.
  for (; i < lines.size(); ++i) {
    if (!StartsWith(lines[i].text, "...")) continue;
    if (!IsBlank(lines[i].text.substr(3))) break;
    for (++i; i < lines.size(); ++i)
      if (!IsBlank(lines[i].text)) break;
    if (i == lines.size()) return true;
    break;
  }
  if (i < lines.size())
    return fail(lines[i].number,
                "text after the end-of-document marker '...' (one document a file)");
  return true;
}

std::string StorageError(const std::exception& e, const std::string& name) {
  std::string message = e.what();
  if (const auto* cv_error = dynamic_cast<const cv::Exception*>(&e)) {
    // OpenCV's parse errors carry "FILE(LINE): message" in `func` (FILE is
    // empty for text in memory); other errors their reason in `err`.
    const std::string& f = cv_error->func;
    const size_t open = f.find('('), close = f.find("): ");
    if (cv_error->code == cv::Error::StsParseError && open != std::string::npos &&
        close != std::string::npos && close > open + 1 &&
        f.find_first_not_of("0123456789", open + 1) == close)
      return name + ":" + f.substr(open + 1, close - open - 1) + ": " + f.substr(close + 3);
    message = cv_error->err.empty() ? f : cv_error->err;
  }
  for (char& c : message)
    if (c == '\n' || c == '\r') c = ' ';
  while (!message.empty() && message.back() == ' ') message.pop_back();
  return name + ": " + message;
}

bool OpenStorageText(const std::string& text, const std::string& name, cv::FileStorage* fs,
                     std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = name + ": " + why;
    return false;
  };
  if (text.empty()) return fail("empty file");
  std::string_view head(text);
  if (StartsWith(head, kBom.data())) head.remove_prefix(kBom.size());
  if (StartsWith(head, "%YAML")) {
    int line = 0;
    std::string why;
    if (!CheckYamlText(text, &line, &why)) {
      if (error) *error = name + ":" + std::to_string(line) + ": " + why;
      return false;
    }
  } else if (!StartsWith(head, "{")) {
    return fail("not OpenCV YAML (first line %YAML:1.0) or JSON (first character '{')");
  }
  try {
    if (!fs->open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY))
      return fail("cannot open as OpenCV FileStorage YAML or JSON");
  } catch (const std::exception& e) {
    if (error) *error = StorageError(e, name);
    return false;
  }
  return true;
}

bool ReadStorageFile(const std::string& path, std::string* text, std::string* error) {
  struct stat st = {};
  if (stat(path.c_str(), &st) != 0) {
    if (error)
      *error = path + ": " + (errno == ENOENT ? std::string("no such file") : std::strerror(errno));
    return false;
  }
  if (S_ISREG(st.st_mode) && st.st_size > kMaxStorageFileBytes) {
    if (error)
      *error = path + ": larger than " + std::to_string(kMaxStorageFileBytes >> 20) + " MiB";
    return false;
  }
  return ReadWholeFile(path, text, error);  // refuses what is not a regular file
}

bool OpenStorageFile(const std::string& path, cv::FileStorage* fs, std::string* error) {
  std::string text;
  return ReadStorageFile(path, &text, error) && OpenStorageText(text, path, fs, error);
}

cv::Mat ToCvMat(const Eigen::MatrixXd& m) {
  cv::Mat out;
  cv::eigen2cv(m, out);
  return out;
}

cv::Mat ToCvMatInt(const Eigen::MatrixXi& m) {
  cv::Mat out;
  cv::eigen2cv(m, out);
  return out;
}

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
