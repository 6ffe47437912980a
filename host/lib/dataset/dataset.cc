#include "host/lib/dataset/dataset.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "host/lib/util/io_util.h"
#include "host/lib/util/yaml_util.h"

namespace vsn {

std::vector<double> WandSpec::Offsets() const {
  if (markers == 2) return {0.0, L_AB};
  return {0.0, L_AB, L_AB + L_BC};
}

namespace {

constexpr size_t kMaxCsvLine = 4096;         // characters of one CSV line (a row is ~40)
constexpr double kMinTriangleMetres = 0.01;  // floor triangle: sides and D's distance from E-G

// Splits one CSV line on commas (no quoting: the format has only numbers).
std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else if (c != '\r' && c != ' ' && c != '\t') {
      cur.push_back(c);
    }
  }
  out.push_back(cur);
  return out;
}

bool ParseInt64(const std::string& s, int64_t* v) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  long long x = std::strtoll(s.c_str(), &end, 10);
  if (errno != 0 || *end != '\0') return false;
  *v = x;
  return true;
}

bool ParseDouble(const std::string& s, double* v) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  double x = std::strtod(s.c_str(), &end);
  if (errno == ERANGE || *end != '\0') return false;
  *v = x;
  return true;
}

}  // namespace

bool ReadBlobsCsv(const std::string& path, const std::vector<Camera>& cameras,
                  std::vector<BlobObservation>* blobs, std::string* error, bool* has_time) {
  std::string text;
  if (!ReadWholeFile(path, &text, error)) return false;
  return ParseBlobsCsv(text, path, cameras, blobs, error, has_time);
}

namespace {

// One reader for the two observation CSVs (blobs.csv: frame,camera,u,v;
// points.csv: point,camera,u,v): `key` names the first column; each row
// gives (id, camera, uv), checked against the camera files. With `time`
// (blobs.csv), a fifth header column `t` is read into Row::*time (*has_time
// set, *line_of_row the line of each row, in input order).
template <typename Row>
bool ParseObservationCsv(const std::string& text, const std::string& path, const char* key,
                         const std::vector<Camera>& cameras, std::vector<Row>* rows,
                         int64_t Row::*id, std::string* error, double Row::*time = nullptr,
                         bool* has_time = nullptr, std::vector<int>* line_of_row = nullptr) {
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  bool have_header = false;
  bool with_time = false;
  rows->clear();
  if (line_of_row) line_of_row->clear();
  const std::string header = std::string(key) + ",camera,u,v";
  auto fail = [&](const std::string& why) {
    if (error) *error = path + ":" + std::to_string(line_no) + ": " + why;
    return false;
  };
  while (std::getline(in, line)) {
    ++line_no;
    // Before splitting: a 10 MB line of commas would be 10 million strings.
    if (line.size() > kMaxCsvLine)
      return fail("line longer than " + std::to_string(kMaxCsvLine) + " characters");
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const auto cols = SplitCsv(line);
    if (!have_header) {
      if (cols.size() < 4 || cols[0] != key || cols[1] != "camera" || cols[2] != "u" ||
          cols[3] != "v")
        return fail("header must start with " + header);
      have_header = true;
      with_time = time != nullptr && cols.size() >= 5 && cols[4] == "t";
      continue;
    }
    if (cols.size() < (with_time ? 5u : 4u))
      return fail("expected " + header + (with_time ? ",t" : "") + ", found " +
                  std::to_string(cols.size()) + " columns");
    Row b;
    int64_t cam = 0;
    if (!ParseInt64(cols[0], &(b.*id)) || b.*id < 0)
      return fail(std::string(key) + " must be an integer >= 0");
    if (!ParseInt64(cols[1], &cam)) return fail("camera must be an integer");
    if (cam < 0 || cam >= static_cast<int64_t>(cameras.size()))
      return fail("camera " + cols[1] + " has no camera file (cameras/cam" + cols[1] + ".yaml)");
    b.camera = static_cast<int>(cam);
    if (!ParseDouble(cols[2], &b.uv.x()) || !ParseDouble(cols[3], &b.uv.y()))
      return fail("u and v must be numbers");
    if (!std::isfinite(b.uv.x()) || !std::isfinite(b.uv.y())) return fail("u or v is not finite");
    if (!cameras[b.camera].InImage(b.uv))
      return fail("(" + cols[2] + ", " + cols[3] + ") is outside camera " + cols[1] + "'s " +
                  std::to_string(cameras[b.camera].width) + "x" +
                  std::to_string(cameras[b.camera].height) + " image");
    if (with_time) {
      if (!ParseDouble(cols[4], &(b.*time))) return fail("t must be a number (seconds)");
      if (!std::isfinite(b.*time)) return fail("t is not finite");
    }
    rows->push_back(b);
    if (line_of_row) line_of_row->push_back(line_no);
  }
  if (!have_header) {
    line_no = 1;
    return fail("empty file: header " + header + " expected");
  }
  if (has_time) *has_time = with_time;
  if (!line_of_row) {
    std::stable_sort(rows->begin(), rows->end(), [id](const Row& a, const Row& b) {
      return a.*id != b.*id ? a.*id < b.*id : a.camera < b.camera;
    });
    return true;
  }
  // The same order, the line numbers carried along.
  std::vector<size_t> order(rows->size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t i, size_t j) {
    const Row& a = (*rows)[i];
    const Row& b = (*rows)[j];
    return a.*id != b.*id ? a.*id < b.*id : a.camera < b.camera;
  });
  std::vector<Row> sorted;
  std::vector<int> lines;
  sorted.reserve(rows->size());
  lines.reserve(rows->size());
  for (size_t i : order) {
    sorted.push_back((*rows)[i]);
    lines.push_back((*line_of_row)[i]);
  }
  *rows = std::move(sorted);
  *line_of_row = std::move(lines);
  return true;
}

}  // namespace

bool ParseBlobsCsv(const std::string& text, const std::string& path,
                   const std::vector<Camera>& cameras, std::vector<BlobObservation>* blobs,
                   std::string* error, bool* has_time) {
  bool with_time = false;
  std::vector<int> line_of_row;
  if (!ParseObservationCsv(text, path, "frame", cameras, blobs, &BlobObservation::frame, error,
                           &BlobObservation::t, &with_time, &line_of_row))
    return false;
  if (has_time) *has_time = with_time;
  if (!with_time) return true;
  // The times of one camera: one per frame, increasing with the frame number
  // (rows are in (frame, camera) order; the previous frame of each camera).
  struct Last {
    int64_t frame = -1;
    double t = 0;
    int line = 0;
  };
  std::vector<Last> last(cameras.size());
  for (size_t i = 0; i < blobs->size(); ++i) {
    const BlobObservation& b = (*blobs)[i];
    Last& l = last[b.camera];
    auto fail = [&](const std::string& why) {
      if (error) *error = path + ":" + std::to_string(line_of_row[i]) + ": " + why;
      return false;
    };
    if (l.frame == b.frame && l.t != b.t)
      return fail("t differs from line " + std::to_string(l.line) + "'s for the same frame " +
                  std::to_string(b.frame) + " of camera " + std::to_string(b.camera));
    if (l.frame >= 0 && l.frame != b.frame && !(b.t > l.t))
      return fail("t of camera " + std::to_string(b.camera) + "'s frame " +
                  std::to_string(b.frame) + " is not after its frame " + std::to_string(l.frame) +
                  "'s (line " + std::to_string(l.line) + ")");
    l.frame = b.frame;
    l.t = b.t;
    l.line = line_of_row[i];
  }
  return true;
}

bool ReadPointsCsv(const std::string& path, const std::vector<Camera>& cameras,
                   std::vector<UnpairedObservation>* points, std::string* error) {
  std::string text;
  if (!ReadWholeFile(path, &text, error)) return false;
  return ParsePointsCsv(text, path, cameras, points, error);
}

bool ParsePointsCsv(const std::string& text, const std::string& path,
                    const std::vector<Camera>& cameras, std::vector<UnpairedObservation>* points,
                    std::string* error) {
  if (!ParseObservationCsv(text, path, "point", cameras, points, &UnpairedObservation::point,
                           error))
    return false;
  for (size_t i = 1; i < points->size(); ++i) {
    const UnpairedObservation& a = (*points)[i - 1];
    const UnpairedObservation& b = (*points)[i];
    if (a.point == b.point && a.camera == b.camera) {
      if (error)
        *error = path + ": point " + std::to_string(b.point) + " is seen twice by camera " +
                 std::to_string(b.camera);
      return false;
    }
  }
  return true;
}

bool WritePointsCsv(const std::string& path, const std::vector<UnpairedObservation>& points,
                    std::string* error) {
  std::string out = "point,camera,u,v\n";
  out.reserve(points.size() * 32 + 32);
  char buf[128];
  for (const auto& p : points) {
    std::snprintf(buf, sizeof buf, "%lld,%d,%.7f,%.7f\n", static_cast<long long>(p.point), p.camera,
                  p.uv.x(), p.uv.y());
    out += buf;
  }
  return AtomicWriteFile(path, out, error);
}

void SortByCameraFrame(std::vector<BlobObservation>* blobs) {
  std::stable_sort(blobs->begin(), blobs->end(), CameraFrameLess);
}

bool WriteBlobsCsv(const std::string& path, const std::vector<BlobObservation>& blobs,
                   std::string* error, bool with_time) {
  std::string out = with_time ? "frame,camera,u,v,t\n" : "frame,camera,u,v\n";
  out.reserve(blobs.size() * (with_time ? 48 : 32) + 32);
  char buf[160];
  for (const auto& b : blobs) {
    if (with_time)
      std::snprintf(buf, sizeof buf, "%lld,%d,%.7f,%.7f,%.9f\n", static_cast<long long>(b.frame),
                    b.camera, b.uv.x(), b.uv.y(), b.t);
    else
      std::snprintf(buf, sizeof buf, "%lld,%d,%.7f,%.7f\n", static_cast<long long>(b.frame),
                    b.camera, b.uv.x(), b.uv.y());
    out += buf;
  }
  return AtomicWriteFile(path, out, error);
}

bool ReadWandFile(const std::string& path, WandSpec* wand, std::string* error) {
  if (!FileExists(path)) {
    if (error) *error = path + ": no such file";
    return false;
  }
  std::string text;
  if (!ReadStorageFile(path, &text, error)) return false;
  return ParseWandYaml(text, path, wand, error);
}

bool ParseWandYaml(const std::string& text, const std::string& path, WandSpec* wand,
                   std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = path + ": " + why;
    return false;
  };
  if (text.empty()) return fail("empty file");
  try {
    cv::FileStorage fs;
    if (!OpenStorageText(text, path, &fs, error)) return false;
    WandSpec w;
    if (!fs["markers"].empty() && !fs["markers"].isInt()) return fail("markers must be 2 or 3");
    w.markers = fs["markers"].empty() ? 3 : static_cast<int>(fs["markers"]);
    if (w.markers != 2 && w.markers != 3) return fail("markers must be 2 or 3");
    if (!ReadNumber(fs["L_AB"], &w.L_AB)) return fail("missing L_AB (metres)");
    if (w.markers == 3 && !ReadNumber(fs["L_BC"], &w.L_BC)) return fail("missing L_BC (metres)");
    auto bad = [](double L) { return !std::isfinite(L) || L <= 1e-3 || L > 20.0; };
    if (bad(w.L_AB) || (w.markers == 3 && bad(w.L_BC)))
      return fail("impossible wand lengths (each must be between 1 mm and 20 m)");
    *wand = w;
    return true;
  } catch (const std::exception& e) {
    if (error) *error = StorageError(e, path);
    return false;
  }
}

bool WriteWandFile(const std::string& path, const WandSpec& wand, std::string* error) {
  cv::FileStorage fs(
      ".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  if (wand.markers == 2) fs << "markers" << 2;
  fs << "L_AB" << wand.L_AB;
  if (wand.markers == 3) fs << "L_BC" << wand.L_BC;
  return AtomicWriteFile(path, fs.releaseAndGetString(), error);
}

bool ReadTriangleFile(const std::string& path, TriangleSpec* triangle, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = path + ": " + why;
    return false;
  };
  cv::FileStorage fs;
  if (!OpenStorageFile(path, &fs, error)) return false;
  try {
    cv::Mat m;
    std::string why;
    if (!ReadSmallMatrix(fs["markers"], 4, 3, &m, &why) || m.rows != 4 || m.cols != 3)
      return fail("markers must be a 4x3 !!opencv-matrix of metres");
    TriangleSpec t;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 3; ++c) {
        t.markers(r, c) = m.at<double>(r, c);
        if (!std::isfinite(t.markers(r, c))) return fail("markers are not finite");
      }
    const cv::FileNode names = fs["names"];
    if (!names.empty()) {
      if (!names.isSeq() || names.size() != 4) return fail("names must be a sequence of 4");
      t.names.clear();
      for (const auto& n : names) {
        if (!n.isString()) return fail("names must be strings");
        t.names.push_back(static_cast<std::string>(n));
      }
    }
    // Marker centres above the floor: `radius` (a ball lying on it) or `height`.
    const cv::FileNode radius = fs["radius"], height = fs["height"];
    if (!radius.empty() && !height.empty()) return fail("give radius or height, not both");
    const cv::FileNode& h = radius.empty() ? height : radius;
    if (!h.empty()) {
      if (!h.isReal() && !h.isInt())
        return fail(std::string(radius.empty() ? "height" : "radius") + " must be a number (m)");
      t.height = static_cast<double>(h);
      if (!std::isfinite(t.height) || t.height < 0 || t.height > 1)
        return fail(std::string(radius.empty() ? "height" : "radius") +
                    " must be 0..1 m (the marker centres above the floor)");
    }
    // E, F, G on a line, D off it: a world frame needs both (all markers at
    // 0, or D on the E-G line, would silently leave the reference camera's).
    const Eigen::Vector3d e = t.markers.row(0), g = t.markers.row(2), d = t.markers.row(3);
    const auto& nm = t.names;
    if ((g - e).norm() < kMinTriangleMetres)
      return fail("degenerate triangle: " + nm[0] + " and " + nm[2] + " coincide");
    const double off_line = (d - e).cross((g - e).normalized()).norm();
    if (off_line < kMinTriangleMetres)
      return fail("degenerate triangle: " + nm[3] + " is on the " + nm[0] + "-" + nm[1] + "-" +
                  nm[2] + " line (" + std::to_string(off_line * 1000) + " mm off it)");
    *triangle = t;
    return true;
  } catch (const std::exception& e) {
    if (error) *error = StorageError(e, path);
    return false;
  }
}

bool WriteTriangleFile(const std::string& path, const TriangleSpec& triangle, std::string* error) {
  cv::FileStorage fs(
      ".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  cv::Mat m(4, 3, CV_64F);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 3; ++c) m.at<double>(r, c) = triangle.markers(r, c);
  fs << "markers" << m;
  if (triangle.height != 0) fs << "height" << triangle.height;
  fs << "names"
     << "[";
  for (const auto& n : triangle.names) fs << n;
  fs << "]";
  return AtomicWriteFile(path, fs.releaseAndGetString(), error);
}

bool ReadCameraFolder(const std::string& dir, std::vector<Camera>* cameras, std::string* error) {
  cameras->clear();
  for (int i = 0;; ++i) {
    const std::string path = dir + "/cam" + std::to_string(i) + ".yaml";
    if (!FileExists(path)) break;
    Camera c;
    if (!ReadCameraFile(path, &c, error)) return false;
    cameras->push_back(c);
  }
  if (cameras->empty()) {
    if (error) *error = dir + ": no camera files (cam0.yaml, cam1.yaml, ...)";
    return false;
  }
  return true;
}

bool ReadDataset(const std::string& dir, Dataset* dataset, std::string* error) {
  Dataset d;
  if (!ReadCameraFolder(dir + "/cameras", &d.cameras, error)) return false;
  if (!ReadWandFile(dir + "/wand.yaml", &d.wand, error)) return false;
  if (!ReadBlobsCsv(dir + "/blobs.csv", d.cameras, &d.blobs, error, &d.has_time)) return false;
  const bool tri_csv = FileExists(dir + "/triangle.csv");
  const bool tri_yaml = FileExists(dir + "/triangle.yaml");
  if (tri_csv != tri_yaml) {
    if (error)
      *error = dir + ": triangle.csv and triangle.yaml go together (found only " +
               (tri_csv ? "triangle.csv" : "triangle.yaml") + ")";
    return false;
  }
  if (tri_csv) {
    if (!ReadTriangleFile(dir + "/triangle.yaml", &d.triangle, error)) return false;
    if (!ReadBlobsCsv(dir + "/triangle.csv", d.cameras, &d.triangle_blobs, error)) return false;
    d.has_triangle = true;
  }
  if (FileExists(dir + "/points.csv") &&
      !ReadPointsCsv(dir + "/points.csv", d.cameras, &d.points, error))
    return false;
  *dataset = std::move(d);
  return true;
}

std::vector<std::string> DatasetInputPaths(const std::string& dir) {
  std::vector<std::string> out;
  for (const char* f :
       {"cameras", "blobs.csv", "wand.yaml", "triangle.csv", "triangle.yaml", "points.csv"})
    out.push_back(dir + "/" + f);
  return out;
}

bool WriteDataset(const std::string& dir, const Dataset& dataset, std::string* error) {
  if (!MakeDirs(dir + "/cameras", error)) return false;
  // Every file to its temporary first, the renames last: a full disk leaves
  // an existing dataset as it was (joins the caller's scope, if any).
  DeferredRenames whole;
  for (size_t i = 0; i < dataset.cameras.size(); ++i) {
    if (!WriteCameraFile(dir + "/cameras/cam" + std::to_string(i) + ".yaml", dataset.cameras[i],
                         error))
      return false;
  }
  if (!WriteWandFile(dir + "/wand.yaml", dataset.wand, error)) return false;
  if (!WriteBlobsCsv(dir + "/blobs.csv", dataset.blobs, error, dataset.has_time)) return false;
  if (dataset.has_triangle) {
    if (!WriteTriangleFile(dir + "/triangle.yaml", dataset.triangle, error)) return false;
    if (!WriteBlobsCsv(dir + "/triangle.csv", dataset.triangle_blobs, error)) return false;
  }
  if (!dataset.points.empty() && !WritePointsCsv(dir + "/points.csv", dataset.points, error))
    return false;
  return whole.Publish(error);
}

}  // namespace vsn
