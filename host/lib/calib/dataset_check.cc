#include "host/lib/calib/dataset_check.h"

#include <algorithm>
#include <cstdarg>
#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>
#include <set>

#include "host/lib/dataset/dataset.h"
#include "host/lib/util/io_util.h"
#include "host/lib/util/path_util.h"
#include "host/lib/util/statistics.h"

namespace vsn {

namespace {

constexpr int kMaxCameraId = 4096;  // camera ids counted in blobs.csv (calibration.yaml's bound)

std::string Printf(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string Printf(const char* fmt, ...) {
  char buf[1024];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  return buf;
}

std::string Cam(int c) {
  return "cam" + std::to_string(c);
}

// Names a vsncal command writes into a dataset folder (inputs, capture's
// logs, the simulator's truth) and outputs a user may keep beside them.
bool KnownEntry(const std::string& name) {
  static const std::set<std::string> known = {"cameras",        "blobs.csv",       "wand.yaml",
                                              "triangle.csv",   "triangle.yaml",   "points.csv",
                                              "capture.lcmlog", "triangle.lcmlog", "truth"};
  if (known.count(name)) return true;
  auto ends = [&](const char* s) {
    const std::string e = s;
    return name.size() >= e.size() && name.compare(name.size() - e.size(), e.size(), e) == 0;
  };
  return (name.rfind("calibration", 0) == 0 && ends(".yaml")) || ends(".html");
}

class Checker {
 public:
  Checker(const std::string& dir, const DatasetCheckOptions& opt, DatasetCheck* out)
      : dir_(dir), opt_(opt), out_(out) {}

  bool Run() {
    Files();
    if (!ReadRows()) return Finish();
    Numbering();
    Duplicates();
    if (!ReadFolder()) return Finish();
    Wand();
    Pairs();
    return Finish();
  }

 private:
  void Line(const std::string& s) { out_->lines.push_back(s); }
  void Problem(const std::string& s) {
    out_->problems.push_back(s);
    Line("PROBLEM: " + s);
  }
  void Warning(const std::string& s) {
    out_->warnings.push_back(s);
    Line("warning: " + s);
  }
  bool Finish() {
    Line(out_->problems.empty() ? Printf("check: ok, %zu warning(s)", out_->warnings.size())
                                : Printf("check: %zu problem(s) stop a calibration, %zu warning(s)",
                                         out_->problems.size(), out_->warnings.size()));
    return out_->problems.empty();
  }

  // ---- the folder's files; camera files and their numbering ----
  void Files() {
    std::string err;
    const bool cameras_read = ReadCameraFolder(dir_ + "/cameras", &cameras_, &err);
    if (!cameras_read) {
      Problem(err);  // names the file that could not be read
      cameras_.clear();
    }
    if (!ReadWandFile(dir_ + "/wand.yaml", &wand_, &err)) Problem(err);
    out_->num_camera_files = static_cast<int>(cameras_.size());
    const int m = out_->num_camera_files;
    for (const std::string& name : ListFolder(dir_ + "/cameras")) {
      int id = -1;
      char tail = 0;
      if (std::sscanf(name.c_str(), "cam%d.yam%c", &id, &tail) == 2 && tail == 'l' &&
          name == Cam(id) + ".yaml") {
        // a numbering gap; not when a file could not be read (the problem
        // above names it, and every camera would be called missing)
        if (id >= m && cameras_read)
          Warning(
              Printf("cameras/%s is not read: the camera files stop at cam%d.yaml (cam%d.yaml "
                     "is missing; the numbers must run 0..M-1 without a gap)",
                     name.c_str(), m - 1, m));
      } else {
        out_->stale_files.push_back("cameras/" + name);
      }
    }
    for (const std::string& name : ListFolder(dir_))
      if (!KnownEntry(name)) out_->stale_files.push_back(name);
    if (!out_->stale_files.empty())
      Warning("stale files (no vsncal command writes them into a dataset folder): " +
              JoinNames(out_->stale_files, 10));
    Line(Printf("cameras: %d camera file(s) (cameras/cam0..cam%d.yaml)", m, m - 1));
    for (int c = 0; c < m; ++c)
      Line(Printf("  %s: %s %dx%d, fx %.1f fy %.1f", Cam(c).c_str(),
                  CameraModelName(cameras_[c].model), cameras_[c].width, cameras_[c].height,
                  cameras_[c].params[0], cameras_[c].params[1]));
  }

  // ---- blobs.csv, with the camera and image checks loosened to count ----
  bool ReadRows() {
    std::string text, err;
    if (!ReadWholeFile(dir_ + "/blobs.csv", &text, &err)) {
      Problem(err);
      return false;
    }
    // The reader's own parser on cameras that accept every id up to the bound
    // and every position: the rows it would refuse are counted below.
    std::vector<Camera> loose(std::max<int>(kMaxCameraId, static_cast<int>(cameras_.size())));
    for (size_t c = 0; c < loose.size(); ++c) {
      if (c < cameras_.size()) loose[c] = cameras_[c];
      loose[c].width = loose[c].height = 1 << 30;
    }
    if (!ParseBlobsCsv(text, dir_ + "/blobs.csv", loose, &rows_, &err)) {
      Problem(err);
      return false;
    }
    const int m = out_->num_camera_files;
    out_->num_rows = static_cast<int64_t>(rows_.size());
    out_->rows_per_camera.assign(m, 0);
    std::map<int, int64_t> without;  // camera id -> rows, ids without a camera file
    std::vector<int64_t> outside(m, 0);
    std::vector<Eigen::Vector2d> lo(m, Eigen::Vector2d::Constant(1e300)),
        hi(m, Eigen::Vector2d::Constant(-1e300));
    std::set<int> ids;
    std::vector<BlobObservation> first_outside(m);
    for (const BlobObservation& b : rows_) {
      ids.insert(b.camera);
      if (b.camera >= m) {
        ++without[b.camera];
        continue;
      }
      ++out_->rows_per_camera[b.camera];
      lo[b.camera] = lo[b.camera].cwiseMin(b.uv);
      hi[b.camera] = hi[b.camera].cwiseMax(b.uv);
      if (!cameras_[b.camera].InImage(b.uv) && outside[b.camera]++ == 0)
        first_outside[b.camera] = b;
    }
    out_->num_cameras_in_blobs = static_cast<int>(ids.size());
    Line(Printf("blobs.csv: %lld rows of %d camera(s)", static_cast<long long>(out_->num_rows),
                out_->num_cameras_in_blobs));
    for (const auto& [id, n] : without) {
      out_->rows_without_camera_file += n;
      Problem(
          Printf("blobs.csv: %lld rows of camera %d, which has no camera file (cameras/cam%d"
                 ".yaml): add it, or remove the camera's rows",
                 static_cast<long long>(n), id, id));
    }
    for (int c = 0; c < m; ++c) {
      const Camera& k = cameras_[c];
      if (out_->rows_per_camera[c] == 0) {
        Warning(
            Printf("cameras/%s.yaml: camera %d has no row in blobs.csv (a camera of "
                   "another rig? it cannot be calibrated)",
                   Cam(c).c_str(), c));
        continue;
      }
      Line(Printf("  %s: %lld blobs, u %.1f..%.1f, v %.1f..%.1f in its %dx%d image", Cam(c).c_str(),
                  static_cast<long long>(out_->rows_per_camera[c]), lo[c].x(), hi[c].x(), lo[c].y(),
                  hi[c].y(), k.width, k.height));
      if (outside[c] > 0) {
        out_->rows_outside_image += outside[c];
        const BlobObservation& b = first_outside[c];
        Problem(
            Printf("%s: %lld blobs outside its %dx%d image (first: frame %lld at (%.1f, "
                   "%.1f)): is cameras/%s.yaml of this camera and resolution?",
                   Cam(c).c_str(), static_cast<long long>(outside[c]), k.width, k.height,
                   static_cast<long long>(b.frame), b.uv.x(), b.uv.y(), Cam(c).c_str()));
      } else if (out_->rows_per_camera[c] >= 100 &&
                 (hi[c].x() < 0.5 * k.width && hi[c].y() < 0.5 * k.height)) {
        Warning(Printf(
            "%s: its blobs stay in the top-left quarter of its %dx%d image (u < "
            "%.0f, v < %.0f): is cameras/%s.yaml for the resolution the camera "
            "ran at?",
            Cam(c).c_str(), k.width, k.height, hi[c].x() + 1, hi[c].y() + 1, Cam(c).c_str()));
      }
    }
    return true;
  }

  // ---- frame numbers ----
  void Numbering() {
    if (rows_.empty()) {
      Problem("blobs.csv: no rows");
      return;
    }
    int64_t frames = 0;
    for (size_t i = 0; i < rows_.size(); ++i)
      frames += i == 0 || rows_[i].frame != rows_[i - 1].frame;
    out_->num_frames = frames;
    const int64_t first = rows_.front().frame, last = rows_.back().frame;
    const int64_t gaps = last - first + 1 - frames;
    Line(Printf("frames: %lld numbered %lld..%lld, %lld number(s) without a blob",
                static_cast<long long>(frames), static_cast<long long>(first),
                static_cast<long long>(last), static_cast<long long>(gaps)));
  }

  void Duplicates() {
    const int m = out_->num_camera_files;
    std::vector<int64_t> per(m, 0);
    // rows_ is sorted by (frame, camera); equal rows of one camera-frame are
    // found by sorting each group by position.
    ForEachCameraFrame(rows_, [&](int64_t, int camera, size_t begin, size_t end) {
      std::vector<std::pair<double, double>> uv;
      for (size_t k = begin; k < end; ++k) uv.emplace_back(rows_[k].uv.x(), rows_[k].uv.y());
      std::sort(uv.begin(), uv.end());
      for (size_t k = 1; k < uv.size(); ++k)
        if (uv[k] == uv[k - 1]) {
          ++out_->duplicate_rows;
          if (camera < m) ++per[camera];
        }
    });
    if (out_->duplicate_rows == 0) {
      Line("duplicate rows: none");
      return;
    }
    std::string which;
    for (int c = 0; c < m; ++c)
      if (per[c] > 0)
        which += Printf("%s%s %lld", which.empty() ? "" : ", ", Cam(c).c_str(),
                        static_cast<long long>(per[c]));
    Warning(
        Printf("blobs.csv: %lld duplicate row(s) (the same frame, camera, u, v twice: %s); a "
               "camera-frame with a duplicate has one blob too many for the wand",
               static_cast<long long>(out_->duplicate_rows), which.c_str()));
  }

  // ---- the dataset as calibrate reads it ----
  bool ReadFolder() {
    std::string err;
    if (!ReadDataset(dir_, &ds_, &err)) {
      if (out_->problems.empty()) Problem(err);
      return false;
    }
    return true;
  }

  void Wand() {
    const int m = static_cast<int>(ds_.cameras.size());
    const int nm = ds_.wand.markers;
    out_->expected_count_frames.assign(m, 0);
    out_->full_wand_frames.assign(m, 0);
    std::vector<double> ratios;
    const auto& b = ds_.blobs;
    ForEachCameraFrame(b, [&](int64_t, int c, size_t begin, size_t end) {
      if (static_cast<int>(end - begin) == nm) {
        ++out_->expected_count_frames[c];
        if (nm == 3) Ratio(ds_.cameras[c], b[begin].uv, b[begin + 1].uv, b[begin + 2].uv, &ratios);
      }
    });
    WandIdStats stats;
    views_ = IdentifyWandForNoise(ds_, opt_.wand_id, &stats);
    for (const MarkerObservation& o : views_.obs)
      if (o.marker == 0) ++out_->full_wand_frames[o.camera];
    Line(
        Printf("wand: %d markers, %s; camera-frames with exactly %d blobs / whole wand "
               "identified:",
               nm,
               nm == 3 ? Printf("L_AB %.4f m, L_BC %.4f m", ds_.wand.L_AB, ds_.wand.L_BC).c_str()
                       : Printf("L_AB %.4f m", ds_.wand.L_AB).c_str(),
               nm));
    for (int c = 0; c < m; ++c)
      Line(Printf("  %s: %lld / %lld", Cam(c).c_str(),
                  static_cast<long long>(out_->expected_count_frames[c]),
                  static_cast<long long>(out_->full_wand_frames[c])));
    for (int c = 0; c < m; ++c)
      if (out_->rows_per_camera[c] > 0 && out_->full_wand_frames[c] == 0)
        Warning(
            Printf("%s: the whole wand is identified in none of its frames (%lld with "
                   "exactly %d blobs): check wand.yaml and the camera file",
                   Cam(c).c_str(), static_cast<long long>(out_->expected_count_frames[c]), nm));
    if (nm != 3) return;
    out_->wand_ratio =
        std::min(ds_.wand.L_AB, ds_.wand.L_BC) / std::max(ds_.wand.L_AB, ds_.wand.L_BC);
    out_->ratio_views = static_cast<int>(ratios.size());
    if (out_->ratio_views < opt_.ratio_min_views) {
      Line(Printf("wand ratio: not judged (%d collinear 3-blob views, need %d)", out_->ratio_views,
                  opt_.ratio_min_views));
      return;
    }
    out_->observed_ratio = Median(ratios);
    const std::string text = Printf(
        "observed AB:BC (short:long) = %.2f in the images (median of %d views), wand.yaml "
        "says %.2f",
        out_->observed_ratio, out_->ratio_views, out_->wand_ratio);
    if (std::abs(std::log(out_->observed_ratio / out_->wand_ratio)) > opt_.ratio_problem)
      Problem(text +
              ": check wand.yaml (its L_AB and L_BC; the overall length sets the scale "
              "and cannot be checked)");
    else
      Line("wand ratio: " + text);
  }

  // The short:long spacing of three collinear blobs, as angles along the
  // great circle of their bearings (a view too short or not collinear is
  // skipped).
  void Ratio(const Camera& cam, const Eigen::Vector2d& p0, const Eigen::Vector2d& p1,
             const Eigen::Vector2d& p2, std::vector<double>* ratios) const {
    const auto b0 = cam.CamFromImg(p0), b1 = cam.CamFromImg(p1), b2 = cam.CamFromImg(p2);
    if (!b0 || !b1 || !b2) return;
    const Eigen::Vector3d b[3] = {*b0, *b1, *b2};
    auto angle = [](const Eigen::Vector3d& x, const Eigen::Vector3d& y) {
      return std::atan2(x.cross(y).norm(), x.dot(y));
    };
    // The ends are the two farthest apart; the middle must lie between them.
    int mid = 0;
    double best = -1;
    for (int k = 0; k < 3; ++k) {
      const double a = angle(b[(k + 1) % 3], b[(k + 2) % 3]);
      if (a > best) {
        best = a;
        mid = k;
      }
    }
    const Eigen::Vector3d &e1 = b[(mid + 1) % 3], &e2 = b[(mid + 2) % 3], &m = b[mid];
    const double focal = cam.MeanFocal();
    if (best * focal < opt_.ratio_min_span_px) return;
    double t = 0;
    const double dev = BearingLineDeviation(e1, e2, m, &t);
    if (dev < 0 || dev * focal > opt_.wand_id.collinearity_tol_px || t <= 0 || t >= 1) return;
    const double d1 = angle(e1, m), d2 = angle(m, e2);
    if (d1 > 0 && d2 > 0) ratios->push_back(std::min(d1, d2) / std::max(d1, d2));
  }

  // ---- pairs: shared whole-wand frames, the graph, what to expect ----
  void Pairs() {
    const int m = static_cast<int>(ds_.cameras.size());
    Eigen::MatrixXi& common = out_->common_frames;
    common = Eigen::MatrixXi::Zero(m, m);
    std::vector<int> in_frame;
    size_t begin = 0;
    const auto& obs = views_.obs;
    while (begin < obs.size()) {
      size_t end = begin;
      in_frame.clear();
      while (end < obs.size() && obs[end].frame == obs[begin].frame) {
        if (in_frame.empty() || in_frame.back() != obs[end].camera)
          in_frame.push_back(obs[end].camera);
        ++end;
      }
      for (size_t i = 0; i < in_frame.size(); ++i)
        for (size_t j = i + 1; j < in_frame.size(); ++j) {
          ++common(in_frame[i], in_frame[j]);
          ++common(in_frame[j], in_frame[i]);
        }
      begin = end;
    }
    const int need = opt_.pair_min_common_frames;
    // Components of the graph of pairs with enough shared frames.
    std::vector<int> parent(m);
    std::iota(parent.begin(), parent.end(), 0);
    auto find = [&](int x) {
      while (parent[x] != x) x = parent[x] = parent[parent[x]];
      return x;
    };
    for (int a = 0; a < m; ++a)
      for (int b = a + 1; b < m; ++b)
        if (common(a, b) >= need) {
          ++out_->num_pairs_enough;
          parent[find(a)] = find(b);
        }
    std::map<int, std::vector<int>> comp;  // of the cameras with rows (the others are warned of)
    for (int c = 0; c < m; ++c)
      if (out_->rows_per_camera[c] > 0) comp[find(c)].push_back(c);
    for (auto& [root, members] : comp) out_->components.push_back(members);
    Line(Printf("pairs: %d of %d share >= %d whole-wand frames (enough for the pairwise stage)",
                out_->num_pairs_enough, m * (m - 1) / 2, need));
    if (m <= 16) {
      for (int a = 0; a < m; ++a) {
        std::string row = Printf("  %s:", Cam(a).c_str());
        for (int b = 0; b < m; ++b) row += a == b ? "     -" : Printf(" %5d", common(a, b));
        Line(row);
      }
    }
    int with_wand = 0;
    for (int c = 0; c < m; ++c) with_wand += out_->full_wand_frames[c] > 0;
    if (with_wand < 2) {
      Problem(Printf("only %d camera(s) see the whole wand: a calibration needs two at least",
                     with_wand));
      return;
    }
    if (out_->num_pairs_enough == 0) {
      int best_a = 0, best_b = 1;
      for (int a = 0; a < m; ++a)
        for (int b = a + 1; b < m; ++b)
          if (common(a, b) > common(best_a, best_b)) {
            best_a = a;
            best_b = b;
          }
      Problem(
          Printf("no pair of cameras shares %d whole-wand frames (best: %s-%s with %d): the "
                 "pairwise stage cannot start; wave where neighbouring cameras both see "
                 "the whole wand",
                 need, Cam(best_a).c_str(), Cam(best_b).c_str(), common(best_a, best_b)));
      return;
    }
    for (int c = 0; c < m; ++c) {
      if (out_->rows_per_camera[c] == 0) continue;
      int best = -1;
      for (int o = 0; o < m; ++o)
        if (o != c && (best < 0 || common(c, o) > common(c, best))) best = o;
      if (best < 0 || common(c, best) >= need) continue;
      if (common(c, best) == 0)
        Warning(
            Printf("%s shares no whole-wand frame with another camera: it can be calibrated "
                   "only from partial views or points.csv; wave where it and a neighbour "
                   "both see the whole wand",
                   Cam(c).c_str()));
      else
        Warning(
            Printf("%s has no partner with >= %d shared whole-wand frames (best: %s with "
                   "%d): registered incrementally at best; wave where both see the wand",
                   Cam(c).c_str(), need, Cam(best).c_str(), common(c, best)));
    }
    if (out_->components.size() > 1) {
      std::string s;
      for (const auto& comp_members : out_->components) {
        s += s.empty() ? "{" : " {";
        for (size_t i = 0; i < comp_members.size(); ++i)
          s += (i ? " " : "") + std::to_string(comp_members[i]);
        s += "}";
      }
      Warning("the graph of pairs with enough shared frames has " +
              std::to_string(out_->components.size()) + " components " + s +
              ": registration may join them through partial views; else wave where cameras of "
              "different components both see the wand");
    } else {
      Line("expected: every camera reachable through pairs with enough shared frames");
    }
  }

  const std::string dir_;
  const DatasetCheckOptions& opt_;
  DatasetCheck* out_;
  std::vector<Camera> cameras_;
  WandSpec wand_;
  std::vector<BlobObservation> rows_;
  Dataset ds_;
  WandObservations views_;
};

}  // namespace

bool CheckDataset(const std::string& dir, const DatasetCheckOptions& options, DatasetCheck* check) {
  *check = DatasetCheck();
  return Checker(dir, options, check).Run();
}

}  // namespace vsn
