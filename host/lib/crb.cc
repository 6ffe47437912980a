#include "host/lib/crb.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include <opencv2/core.hpp>

#include "host/lib/bundle.h"
#include "host/lib/io_util.h"
#include "host/lib/yaml_util.h"

namespace vsn {

namespace {

bool SplitCsvLine(const std::string& line, std::vector<double>* values) {
  values->clear();
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) {
    char* end = nullptr;
    const double v = std::strtod(cell.c_str(), &end);
    if (end == cell.c_str() || !std::isfinite(v)) return false;
    values->push_back(v);
  }
  return true;
}

// Calls fn(line_no, values) for every data line of a CSV with a header.
template <typename Fn>
bool ForEachCsvRow(const std::string& path, size_t min_cols, std::string* error, Fn fn) {
  std::string text;
  if (!ReadWholeFile(path, &text, error)) return false;
  std::stringstream ss(text);
  std::string line;
  int line_no = 0;
  std::vector<double> v;
  while (std::getline(ss, line)) {
    ++line_no;
    if (line.size() > 4096) {  // before splitting it into values
      if (error)
        *error = path + ":" + std::to_string(line_no) + ": line longer than 4096 characters";
      return false;
    }
    if (line_no == 1 || line.empty()) continue;
    if (!SplitCsvLine(line, &v) || v.size() < min_cols) {
      if (error) *error = path + ":" + std::to_string(line_no) + ": malformed row";
      return false;
    }
    fn(v);
  }
  return true;
}

}  // namespace

bool ReadTruthFolder(const std::string& dir, bool with_wand, TruthFolder* truth,
                     std::string* error) {
  TruthFolder t;
  const std::string cam_path = dir + "/cameras.yaml";
  if (!FileExists(cam_path)) {
    if (error) *error = cam_path + ": no such file";
    return false;
  }
  try {
    std::string text;
    if (!ReadWholeFile(cam_path, &text, error)) return false;
    cv::FileStorage fs(
        text, cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    const cv::FileNode nc = fs["num_cameras"];
    const int m = nc.isInt() ? static_cast<int>(nc) : 0;
    if (m <= 0 || m > 4096) {
      if (error) *error = cam_path + ": num_cameras missing or outside 1..4096";
      return false;
    }
    for (int c = 0; c < m; ++c) {
      const cv::FileNode n = fs["cam" + std::to_string(c)];
      // Through the bounded reader: R and t stored as ints or floats are
      // converted (never read as doubles), a huge rows/cols is refused.
      cv::Mat R, tt;
      std::string why;
      if (!n.isMap() || !ReadSmallMatrix(n["R"], 3, 3, &R, &why) || R.rows != 3 || R.cols != 3 ||
          !ReadSmallMatrix(n["t"], 3, 3, &tt, &why) || tt.total() != 3) {
        if (error)
          *error = cam_path + ": cam" + std::to_string(c) + ": R (3x3) and t (3x1) needed" +
                   (why.empty() ? "" : " (" + why + ")");
        return false;
      }
      Eigen::Matrix3d Re;
      Eigen::Vector3d te;
      for (int i = 0; i < 3; ++i) {
        te[i] = tt.at<double>(i);
        for (int j = 0; j < 3; ++j) Re(i, j) = R.at<double>(i, j);
      }
      t.cam_from_world.emplace_back(Re, te);
    }
  } catch (const std::exception& e) {
    if (error) *error = cam_path + ": malformed YAML: " + e.what();
    return false;
  }
  if (with_wand) {
    if (!ForEachCsvRow(dir + "/wand.csv", 7, error, [&](const std::vector<double>& v) {
          t.wand_frames.push_back(static_cast<int64_t>(v[0]));
          std::vector<Eigen::Vector3d> mk;
          for (size_t k = 1; k + 2 < v.size(); k += 3) mk.emplace_back(v[k], v[k + 1], v[k + 2]);
          t.wand_markers.push_back(mk);
        }))
      return false;
    if (!ForEachCsvRow(dir + "/blobs_labelled.csv", 5, error, [&](const std::vector<double>& v) {
          if (v[2] < 0 || v[2] > 2) return;
          t.labelled.push_back({static_cast<int64_t>(v[0]), static_cast<int>(v[1]),
                                static_cast<int>(v[2]), Eigen::Vector2d(v[3], v[4])});
        }))
      return false;
  }
  *truth = std::move(t);
  return true;
}

std::vector<MarkerObservation> EstimatorObservations(const std::vector<MarkerObservation>& labelled,
                                                     int num_markers) {
  // Count each (frame, camera)'s markers.
  std::map<std::pair<int64_t, int>, int> count;
  for (const auto& o : labelled) ++count[{o.frame, o.camera}];
  std::map<int64_t, int> full_cams;
  for (const auto& [key, n] : count)
    if (n == num_markers) ++full_cams[key.first];
  std::vector<MarkerObservation> out;
  for (const auto& o : labelled) {
    auto it = full_cams.find(o.frame);
    if (it != full_cams.end() && it->second >= 2) out.push_back(o);
  }
  return out;
}

bool ComputeCrb(const std::vector<Camera>& cameras, const std::vector<Rigid3d>& cam_from_world,
                int reference, const WandSpec& wand, const std::vector<int64_t>& frames,
                const std::vector<std::vector<Eigen::Vector3d>>& markers,
                const std::vector<MarkerObservation>& obs, double sigma, CrbResult* result,
                std::string* error) {
  const int m = static_cast<int>(cameras.size());
  if (reference < 0 || reference >= m || static_cast<int>(cam_from_world.size()) != m) {
    if (error) *error = "crb: cameras and truth poses disagree";
    return false;
  }
  BundleState st;
  st.cameras = cameras;
  st.reference = reference;
  st.offsets = wand.Offsets();
  const Rigid3d world_from_ref = cam_from_world[reference].Inverse();
  const Rigid3d ref_from_world = cam_from_world[reference];
  for (int c = 0; c < m; ++c) st.cam_from_ref.push_back(cam_from_world[c] * world_from_ref);
  st.camera_active.assign(m, 1);
  std::map<int64_t, int> index_of;
  for (size_t i = 0; i < frames.size(); ++i) {
    const auto& mk = markers[i];
    if (mk.size() < 2) continue;
    WandFrame f;
    f.frame = frames[i];
    const Eigen::Vector3d a = ref_from_world * mk.front(), b = ref_from_world * mk.back();
    f.point = a;
    f.dir = (b - a).normalized();
    index_of[frames[i]] = static_cast<int>(st.frames.size());
    st.frames.push_back(f);
  }
  std::vector<std::map<int, int>> cams_per_frame(st.frames.size());
  for (const MarkerObservation& o : obs) {
    auto it = index_of.find(o.frame);
    if (it == index_of.end() || o.camera < 0 || o.camera >= m) continue;
    BundleObservation b;
    b.frame_index = it->second;
    b.camera = o.camera;
    b.marker = o.marker;
    const auto p = Predict(st, b);
    if (!p) continue;
    b.uv = *p;
    st.obs.push_back(b);
    ++cams_per_frame[it->second][o.camera];
  }
  int nf = 0;
  for (size_t f = 0; f < st.frames.size(); ++f) {
    st.frames[f].active = cams_per_frame[f].size() >= 2;
    nf += st.frames[f].active ? 1 : 0;
  }
  CameraCovariance cov;
  if (!ComputeCameraCovariance(st, false, sigma * sigma, &cov, error)) return false;
  result->center_cov_ref = cov.center_cov;
  result->center_rms.clear();
  for (const auto& C : cov.center_cov) result->center_rms.push_back(std::sqrt(C.trace()));
  result->num_residuals = cov.num_residuals;
  result->num_parameters = cov.num_parameters;
  result->num_frames = nf;
  return true;
}

}  // namespace vsn
