#include "host/lib/io/interop_dltdv.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>

#include "host/lib/util/io_util.h"

namespace vsn {

Eigen::Vector2d DltdvToOpenCV(const Eigen::Vector2d& xy, int height, DltdvOrigin origin) {
  if (origin == DltdvOrigin::kBottomLeft) return {xy.x() - 1.0, height - xy.y()};
  return {xy.x() - 1.0, xy.y() - 1.0};
}

Eigen::Vector2d OpenCVToDltdv(const Eigen::Vector2d& uv, int height, DltdvOrigin origin) {
  if (origin == DltdvOrigin::kBottomLeft) return {uv.x() + 1.0, height - uv.y()};
  return {uv.x() + 1.0, uv.y() + 1.0};
}

namespace {

constexpr size_t kMaxLine = 1 << 20;     // characters of one line (a wide background file)
constexpr size_t kMaxColumns = 1 << 18;  // cells of one row
constexpr int kMaxCameras = 4096;        // as calibration.yaml

std::string Trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r\"'");
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(" \t\r\"'");
  return s.substr(a, b - a + 1);
}

std::vector<std::string> SplitOn(const std::string& line, char sep) {
  std::vector<std::string> out;
  size_t start = 0;
  while (true) {
    const size_t at = line.find(sep, start);
    out.push_back(Trim(line.substr(start, at == std::string::npos ? at : at - start)));
    if (at == std::string::npos) return out;
    start = at + 1;
  }
}

// A cell: a finite number, or NaN for "NaN"/"nan"/empty. False otherwise.
bool ParseCell(const std::string& s, double* v) {
  if (s.empty()) {
    *v = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  std::string lower(s);
  std::transform(lower.begin(), lower.end(), lower.begin(), ::tolower);
  if (lower == "nan") {
    *v = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  errno = 0;
  char* end = nullptr;
  const double x = std::strtod(s.c_str(), &end);
  if (errno == ERANGE || *end != '\0' || !std::isfinite(x)) return false;
  *v = x;
  return true;
}

bool ParseStrictDouble(const std::string& s, double* v) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return errno != ERANGE && *end == '\0' && std::isfinite(*v);
}

// "pt<p>_cam<c>_<X|Y>" -> p, c (1-based), axis; false when it is not one.
bool ParseColumnName(const std::string& name, int* p, int* c, int* axis) {
  int used = 0;
  char xy = 0;
  if (std::sscanf(name.c_str(), "pt%d_cam%d_%c%n", p, c, &xy, &used) != 3 ||
      used != static_cast<int>(name.size()))
    return false;
  if (xy == 'X' || xy == 'x')
    *axis = 0;
  else if (xy == 'Y' || xy == 'y')
    *axis = 1;
  else
    return false;
  return *p >= 1 && *c >= 1;
}

}  // namespace

bool ParseXypts(const std::string& text, const std::string& path, int cameras_without_header,
                XyptsTable* table, std::string* error) {
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  XyptsTable t;
  size_t columns = 0;
  bool first = true;
  auto fail = [&](const std::string& why) {
    if (error) *error = path + ":" + std::to_string(line_no) + ": " + why;
    return false;
  };
  while (std::getline(in, line)) {
    ++line_no;
    if (line.size() > kMaxLine)
      return fail("line longer than " + std::to_string(kMaxLine) + " characters");
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::vector<std::string> cells = SplitOn(line, ',');
    if (cells.size() > kMaxColumns)
      return fail("more than " + std::to_string(kMaxColumns) + " columns");
    // One trailing comma (some writers end every row with one): the header's,
    // or a row's one cell more than the header's.
    const bool trailing = cells.size() > 1 && cells.back().empty();
    if (trailing && (first || cells.size() == columns + 1)) cells.pop_back();
    if (first) {
      first = false;
      const bool header = cells[0].size() >= 2 && (cells[0][0] == 'p' || cells[0][0] == 'P') &&
                          (cells[0][1] == 't' || cells[0][1] == 'T');
      if (header) {
        // The header: pt1_cam1_X, pt1_cam1_Y, pt1_cam2_X, ... in that order.
        int P = 0, C = 0, p, c, axis;
        for (const auto& name : cells) {
          if (!ParseColumnName(name, &p, &c, &axis))
            return fail("header cell '" + name +
                        "' is not pt<P>_cam<C>_X or _Y (DLTdv/easyWand/Argus xypts header)");
          P = std::max(P, p);
          C = std::max(C, c);
        }
        if (C > kMaxCameras) return fail("more than " + std::to_string(kMaxCameras) + " cameras");
        if (cells.size() != static_cast<size_t>(2) * P * C)
          return fail("header has " + std::to_string(cells.size()) + " columns; pt1..pt" +
                      std::to_string(P) + " x cam1..cam" + std::to_string(C) + " need " +
                      std::to_string(2 * P * C));
        for (size_t k = 0; k < cells.size(); ++k) {
          ParseColumnName(cells[k], &p, &c, &axis);
          const size_t want = ((static_cast<size_t>(p - 1) * C) + (c - 1)) * 2 + axis;
          if (want != k)
            return fail("header column " + std::to_string(k + 1) + " is '" + cells[k] +
                        "'; expected the order pt1_cam1_X, pt1_cam1_Y, pt1_cam2_X, ...");
        }
        t.num_points = P;
        t.num_cameras = C;
        t.has_header = true;
        columns = cells.size();
        continue;
      }
      if (cameras_without_header <= 0)
        return fail("no header (pt1_cam1_X,pt1_cam1_Y,...) and no camera count to go by");
      if (cells.size() % (2 * static_cast<size_t>(cameras_without_header)) != 0)
        return fail("no header, and " + std::to_string(cells.size()) + " columns are not 2 x " +
                    std::to_string(cameras_without_header) + " cameras x a number of points");
      t.num_cameras = cameras_without_header;
      t.num_points = static_cast<int>(cells.size() / (2 * cameras_without_header));
      columns = cells.size();
    }
    if (cells.size() != columns)
      return fail(std::to_string(cells.size()) + " columns, expected " + std::to_string(columns) +
                  " (" + std::to_string(t.num_points) + " points x " +
                  std::to_string(t.num_cameras) + " cameras x 2)");
    std::vector<double> row(columns);
    for (size_t k = 0; k < columns; ++k) {
      if (!ParseCell(cells[k], &row[k]))
        return fail("column " + std::to_string(k + 1) + ": '" + cells[k] +
                    "' is not a number or NaN");
    }
    for (size_t k = 0; k < columns; k += 2) {
      if (std::isnan(row[k]) != std::isnan(row[k + 1]))
        return fail("columns " + std::to_string(k + 1) + "-" + std::to_string(k + 2) +
                    ": one of X and Y is NaN, the other not");
    }
    t.values.push_back(std::move(row));
    t.line.push_back(line_no);
  }
  if (first) {
    line_no = 1;
    return fail("empty file");
  }
  *table = std::move(t);
  return true;
}

bool ParseEasyWandProfile(const std::string& text, const std::string& path, DltdvOrigin origin,
                          std::vector<Camera>* cameras, int* last_line, std::string* error) {
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  std::vector<Camera> out;
  std::vector<int> seen_at;  // line of each camera number, 0 = not yet
  auto fail = [&](const std::string& why) {
    if (error) *error = path + ":" + std::to_string(line_no) + ": " + why;
    return false;
  };
  while (std::getline(in, line)) {
    ++line_no;
    if (line.size() > 4096) return fail("line longer than 4096 characters");
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream cells(line);
    std::vector<std::string> v;
    std::string cell;
    while (cells >> cell) v.push_back(cell);
    if (v.empty() || v[0][0] == '#' || v[0][0] == '%') continue;
    if (v.size() != 12)
      return fail(std::to_string(v.size()) +
                  " values; a profile line is: camera focal width height ppx ppy model k1 k2 "
                  "t1 t2 k3 (12)");
    double x[12];
    for (int k = 0; k < 12; ++k)
      if (!ParseStrictDouble(v[k], &x[k]))
        return fail("value " + std::to_string(k + 1) + " '" + v[k] + "' is not a number");
    const double num = x[0];
    if (num != std::floor(num) || num < 1 || num > kMaxCameras)
      return fail("camera number '" + v[0] + "' must be an integer 1.." +
                  std::to_string(kMaxCameras));
    const int cam = static_cast<int>(num);
    if (x[2] != std::floor(x[2]) || x[3] != std::floor(x[3]) || x[2] < 1 || x[3] < 1 ||
        x[2] > 32767 || x[3] > 32767)
      return fail("width and height must be integers 1..32767 pixels");
    if (x[6] != 0 && x[6] != 1)
      return fail("model '" + v[6] +
                  "': only 0 or 1 (a pinhole camera with Bouguet distortion) is understood");
    if (!(x[1] > 0)) return fail("focal length must be > 0 pixels");
    const int width = static_cast<int>(x[2]), height = static_cast<int>(x[3]);
    const Eigen::Vector2d c = DltdvToOpenCV({x[4], x[5]}, height, origin);
    Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
    K(0, 0) = K(1, 1) = x[1];
    K(0, 2) = c.x();
    K(1, 2) = c.y();
    Eigen::VectorXd dist(5);
    // Bouguet kc = [k1 k2 p1 p2 k3] = OpenCV's order. A mirrored y axis
    // (bottom-left origin) flips the sign of p1 (the 2 p1 x y term of x).
    const double p1 = origin == DltdvOrigin::kBottomLeft ? -x[9] : x[9];
    dist << x[7], x[8], p1, x[10], x[11];
    Camera camera;
    std::string why;
    if (!Camera::FromOpenCV(CameraModelId::kPlumbBob, width, height, K, dist, &camera, &why))
      return fail(why);
    if (static_cast<int>(seen_at.size()) < cam) {
      seen_at.resize(cam, 0);
      out.resize(cam);
    }
    if (seen_at[cam - 1])
      return fail("camera " + std::to_string(cam) + " again (first on line " +
                  std::to_string(seen_at[cam - 1]) + ")");
    seen_at[cam - 1] = line_no;
    out[cam - 1] = camera;
  }
  if (out.empty()) {
    if (error) *error = path + ": no camera lines (camera focal width height ppx ppy model ...)";
    return false;
  }
  for (size_t i = 0; i < seen_at.size(); ++i)
    if (!seen_at[i]) {
      if (error)
        *error = path + ":" + std::to_string(line_no) + ": camera " + std::to_string(i + 1) +
                 " is missing (cameras must be numbered 1.." + std::to_string(seen_at.size()) + ")";
      return false;
    }
  *cameras = std::move(out);
  if (last_line) *last_line = line_no;
  return true;
}

namespace {

// The table's cameras against the profile's.
bool CheckCameraCount(const XyptsTable& t, const std::string& path, size_t profile_cameras,
                      const std::string& profile_path, int profile_last_line, std::string* error) {
  if (static_cast<size_t>(t.num_cameras) > profile_cameras) {
    if (error)
      *error = profile_path + ":" + std::to_string(profile_last_line) + ": " +
               std::to_string(profile_cameras) + " camera" + (profile_cameras == 1 ? "" : "s") +
               ", but " + path + " has " + std::to_string(t.num_cameras) +
               " (every camera of the points needs a profile line)";
    return false;
  }
  if (static_cast<size_t>(t.num_cameras) < profile_cameras) {
    if (error)
      *error = path + ":1: " + std::to_string(t.num_cameras) + " cameras, but " + profile_path +
               " has " + std::to_string(profile_cameras);
    return false;
  }
  return true;
}

// Converts one cell pair to an OpenCV pixel and checks it is in the image.
bool ToPixel(const XyptsTable& t, size_t row, int p, int c, const Camera& cam, DltdvOrigin origin,
             const std::string& path, Eigen::Vector2d* uv, std::string* error) {
  const Eigen::Vector2d xy(t.Get(row, p, c, 0), t.Get(row, p, c, 1));
  *uv = DltdvToOpenCV(xy, cam.height, origin);
  if (cam.InImage(*uv)) return true;
  if (error) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "pt%d_cam%d (%.6g, %.6g) is outside camera %d's %dx%d image",
                  p + 1, c + 1, xy.x(), xy.y(), c + 1, cam.width, cam.height);
    *error = path + ":" + std::to_string(t.line[row]) + ": " + buf +
             " (1-based pixels; is --origin right?)";
  }
  return false;
}

}  // namespace

bool ImportDltdv(const std::string& xypts_path, const std::string& profile_path,
                 const std::string& background_path, const DltdvImportOptions& options,
                 Dataset* dataset, DltdvImportSummary* summary, std::string* error) {
  if (!(options.wand_length > 1e-3 && options.wand_length <= 20.0)) {
    if (error) *error = "the wand length must be between 1 mm and 20 m (metres)";
    return false;
  }
  std::string text;
  Dataset d;
  int profile_last_line = 0;
  if (!ReadWholeFile(profile_path, &text, error)) return false;
  if (!ParseEasyWandProfile(text, profile_path, options.origin, &d.cameras, &profile_last_line,
                            error))
    return false;

  // The wand: pt1 and pt2 are its two ends.
  XyptsTable wand;
  if (!ReadWholeFile(xypts_path, &text, error)) return false;
  if (!ParseXypts(text, xypts_path, static_cast<int>(d.cameras.size()), &wand, error)) return false;
  if (wand.num_points != 2) {
    if (error)
      *error = xypts_path + ":1: " + std::to_string(wand.num_points) +
               " points; a wand file has 2 (pt1 and pt2, the wand's ends)";
    return false;
  }
  if (!CheckCameraCount(wand, xypts_path, d.cameras.size(), profile_path, profile_last_line, error))
    return false;
  DltdvImportSummary s;
  s.frames = static_cast<int>(wand.values.size());
  for (size_t r = 0; r < wand.values.size(); ++r) {
    for (int c = 0; c < wand.num_cameras; ++c) {
      int seen = 0;
      for (int p = 0; p < 2; ++p) {
        if (std::isnan(wand.Get(r, p, c, 0))) continue;
        BlobObservation b;
        b.frame = static_cast<int64_t>(r);
        b.camera = c;
        if (!ToPixel(wand, r, p, c, d.cameras[c], options.origin, xypts_path, &b.uv, error))
          return false;
        d.blobs.push_back(b);
        ++seen;
      }
      if (seen == 2) ++s.full_views;
    }
  }
  if (d.blobs.empty()) {
    if (error)
      *error = xypts_path + ":" + std::to_string(wand.line.empty() ? 1 : wand.line.back()) +
               ": no wand point in any of the " + std::to_string(wand.values.size()) +
               " rows (every cell is NaN)";
    return false;
  }
  if (s.full_views == 0) {
    if (error) *error = xypts_path + ": no camera sees both wand ends (pt1 and pt2) in any row";
    return false;
  }
  s.wand_blobs = static_cast<int>(d.blobs.size());

  if (!background_path.empty()) {
    XyptsTable bg;
    if (!ReadWholeFile(background_path, &text, error)) return false;
    if (!ParseXypts(text, background_path, static_cast<int>(d.cameras.size()), &bg, error))
      return false;
    if (!CheckCameraCount(bg, background_path, d.cameras.size(), profile_path, profile_last_line,
                          error))
      return false;
    int64_t id = 0;
    for (size_t r = 0; r < bg.values.size(); ++r) {
      for (int p = 0; p < bg.num_points; ++p) {
        std::vector<UnpairedObservation> obs;
        for (int c = 0; c < bg.num_cameras; ++c) {
          if (std::isnan(bg.Get(r, p, c, 0))) continue;
          UnpairedObservation o;
          o.point = id;
          o.camera = c;
          if (!ToPixel(bg, r, p, c, d.cameras[c], options.origin, background_path, &o.uv, error))
            return false;
          obs.push_back(o);
        }
        if (obs.size() >= 2) {
          d.points.insert(d.points.end(), obs.begin(), obs.end());
          ++id;
        } else if (obs.size() == 1) {
          ++s.single_view_points;
        }
      }
    }
    if (d.points.empty()) {
      if (error) *error = background_path + ": no background point seen by two or more cameras";
      return false;
    }
    s.points = static_cast<int>(id);
    s.point_observations = static_cast<int>(d.points.size());
  }
  d.wand.markers = 2;
  d.wand.L_AB = options.wand_length;
  d.wand.L_BC = 0;
  SortByCameraFrame(&d.blobs);
  *dataset = std::move(d);
  if (summary) *summary = s;
  return true;
}

}  // namespace vsn
