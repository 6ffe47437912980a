// The report's readers: calibration.yaml, read tolerantly (ReadCalibrationForReport),
// and the simulator truth (ReadTruthForReport). See report.h.
#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <initializer_list>

#include <Eigen/Dense>
#include <opencv2/core.hpp>

#include "host/lib/util/io_util.h"
#include "host/lib/util/path_util.h"
#include "host/lib/report/report.h"
#include "host/lib/report/report_util.h"
#include "host/lib/util/yaml_util.h"

namespace vsn {

using report_internal::CamName;
using report_internal::Fmt;

namespace {

// Numbers of a scalar, a sequence (nested sequences flattened row by row) or
// an !!opencv-matrix. rows/cols describe the shape (a flat sequence is n x 1).
bool NodeNumbers(const cv::FileNode& n, std::vector<double>* out, int* rows = nullptr,
                 int* cols = nullptr) {
  out->clear();
  int r = 0, c = 0;
  try {
    if (n.empty() || n.isNone()) return false;
    if (n.isInt() || n.isReal()) {
      out->push_back(static_cast<double>(n));
      r = c = 1;
    } else if (n.isMap()) {
      // The bounded reader: rows x cols must match the values the file holds.
      cv::Mat m;
      if (!ReadSmallMatrix(n, INT_MAX, INT_MAX, &m, nullptr)) return false;
      r = m.rows;
      c = m.cols;
      for (int i = 0; i < m.rows; ++i)
        for (int j = 0; j < m.cols; ++j) out->push_back(m.at<double>(i, j));
    } else if (n.isSeq()) {
      for (const auto& e : n) {
        if (e.isInt() || e.isReal()) {
          out->push_back(static_cast<double>(e));
          ++r;
          c = 1;
        } else if (e.isSeq()) {
          int k = 0;
          for (const auto& x : e) {
            if (!(x.isInt() || x.isReal())) return false;
            out->push_back(static_cast<double>(x));
            ++k;
          }
          if (r > 0 && k != c) return false;
          c = k;
          ++r;
        } else {
          return false;
        }
      }
    } else {
      return false;
    }
  } catch (const cv::Exception&) {
    return false;
  }
  if (rows) *rows = r;
  if (cols) *cols = c;
  for (double x : *out)
    if (!std::isfinite(x)) return false;
  return !out->empty();
}

bool NodeDouble(const cv::FileNode& n, double* x) {
  if (n.empty() || !(n.isInt() || n.isReal())) return false;
  *x = static_cast<double>(n);
  return std::isfinite(*x);
}

bool NodeInt(const cv::FileNode& n, int* x) {
  if (n.empty() || !(n.isInt() || n.isReal())) return false;
  const double d = static_cast<double>(n);
  if (!std::isfinite(d) || std::fabs(d) > 2e9) return false;
  *x = static_cast<int>(std::lround(d));
  return true;
}

bool NodeIntrinsics(const cv::FileNode& n, Camera* cam, std::string* why) {
  int w = 0, h = 0;
  if (!NodeInt(n["image_width"], &w) || !NodeInt(n["image_height"], &h)) {
    *why = "no image_width/image_height";
    return false;
  }
  const cv::FileNode dm = n["distortion_model"];
  if (dm.empty() || !dm.isString()) {
    *why = "no distortion_model";
    return false;
  }
  const auto model = CameraModelFromName(static_cast<std::string>(dm));
  if (!model) {
    *why = "unknown distortion_model '" + static_cast<std::string>(dm) + "'";
    return false;
  }
  std::vector<double> k, d;
  if (!NodeNumbers(n["camera_matrix"], &k) || k.size() != 9) {
    *why = "camera_matrix is not 3x3";
    return false;
  }
  if (!NodeNumbers(n["distortion_coefficients"], &d)) d.clear();
  Eigen::Matrix3d K;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) K(r, c) = k[r * 3 + c];
  Eigen::VectorXd dist = Eigen::Map<Eigen::VectorXd>(d.data(), static_cast<int>(d.size()));
  return Camera::FromOpenCV(*model, w, h, K, dist, cam, why);
}

bool NodePose(const cv::FileNode& n, Rigid3d* cam_from_world) {
  std::vector<double> r, t;
  if (!NodeNumbers(n["R"], &r) || r.size() != 9) return false;
  if (!NodeNumbers(n["t"], &t) || t.size() != 3) return false;
  Eigen::Matrix3d R;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R(i, j) = r[i * 3 + j];
  // A rotation, within rounding.
  if ((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-3 || R.determinant() < 0)
    return false;
  *cam_from_world = Rigid3d(R, Eigen::Vector3d(t[0], t[1], t[2]));
  return true;
}

bool NodeSquareMatrix(const cv::FileNode& n, int m, Eigen::MatrixXd* out) {
  std::vector<double> v;
  if (!NodeNumbers(n, &v) || static_cast<int>(v.size()) != m * m) return false;
  out->resize(m, m);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j) (*out)(i, j) = v[i * m + j];
  return true;
}

cv::FileNode FirstOf(const cv::FileStorage& fs, std::initializer_list<const char*> names,
                     std::string* which = nullptr) {
  for (const char* name : names) {
    cv::FileNode n = fs[name];
    if (!n.empty() && !n.isNone()) {
      if (which) *which = name;
      return n;
    }
  }
  return cv::FileNode();
}

// The calibration's extra figures, for the summary table.
void ReadExtraSummary(const cv::FileStorage& fs, ReportCalibration* c) {
  auto& x = c->extra_summary;
  double v = 0;
  int n = 0;
  if (NodeDouble(fs["reprojection_rms_coord"], &v))
    x.push_back({"reprojection RMS per coordinate", Fmt(v, 4) + " px (the paper's epsilon_r)"});
  if (NodeDouble(fs["sigma_px"], &v))
    x.push_back({"estimated pixel noise sigma", Fmt(v, 4) + " px per coordinate"});
  std::string counts;
  if (NodeInt(fs["num_wand_frames"], &n)) counts += std::to_string(n) + " wand frames";
  if (NodeInt(fs["num_observations"], &n))
    counts += (counts.empty() ? "" : ", ") + std::to_string(n) + " marker observations";
  if (NodeInt(fs["num_partial_observations"], &n))
    counts += (counts.empty() ? "" : ", ") + std::to_string(n) + " of them from partial wands";
  if (!counts.empty()) x.push_back({"final bundle adjustment", counts});
  if (NodeInt(fs["wand_length_frames"], &n))
    x.push_back({"frames in epsilon_d", std::to_string(n)});
  std::vector<double> te;
  if (NodeNumbers(fs["triangle_errors"], &te)) {
    std::vector<std::string> names;
    const cv::FileNode tn = fs["triangle_names"];
    if (tn.isSeq())
      for (const auto& e : tn)
        if (e.isString()) names.push_back(static_cast<std::string>(e));
    std::string s;
    for (size_t i = 0; i < te.size(); ++i)
      s += (s.empty() ? "" : ", ") + (i < names.size() ? names[i] : "#" + std::to_string(i)) + " " +
           Fmt(te[i] * 1000, 2) + " mm";
    x.push_back({"triangle marker errors (epsilon_e)", s});
  }
  if (NodeDouble(fs["triangle_rms_px"], &v))
    x.push_back({"triangle reprojection RMS", Fmt(v, 4) + " px"});
  const cv::FileNode comp = fs["components"];
  if (comp.isSeq() && comp.size() > 1) {
    std::string s;
    for (const auto& e : comp)
      if (e.isString()) s += (s.empty() ? "" : " and ") + static_cast<std::string>(e);
    x.push_back({"vision graph components", s});
  }
}

}  // namespace

// ---- calibration.yaml -----------------------------------------------------------

bool ReadCalibrationForReport(const std::string& path, ReportCalibration* calib,
                              std::string* error) {
  auto fail = [&](const std::string& what) {
    if (error) *error = path + ": " + what;
    return false;
  };
  cv::FileStorage fs;
  if (!OpenStorageFile(path, &fs, error)) return false;
  ReportCalibration c;
  try {
    if (!NodeInt(fs["num_cameras"], &c.num_cameras))
      return fail("missing num_cameras (is this a calibration.yaml?)");
    if (c.num_cameras < 1 || c.num_cameras > 4096)
      return fail("num_cameras " + std::to_string(c.num_cameras) + " is not in 1..4096");
    const int M = c.num_cameras;
    if (!NodeInt(fs["reference_camera"], &c.reference_camera) || c.reference_camera < 0 ||
        c.reference_camera >= M) {
      c.notes.push_back("reference_camera missing or out of range; assuming cam0");
      c.reference_camera = 0;
    }
    const cv::FileNode wf = fs["world_frame"];
    if (!wf.empty() && wf.isString())
      c.world_frame = static_cast<std::string>(wf);
    else
      c.notes.push_back("world_frame missing");
    if (!NodeDouble(fs["reprojection_rms"], &c.reprojection_rms)) {
      c.reprojection_rms = -1;
      c.notes.push_back("reprojection_rms missing");
    }
    if (!NodeDouble(fs["wand_length_rms"], &c.wand_length_rms)) {
      c.wand_length_rms = -1;
      c.notes.push_back("wand_length_rms missing");
    }

    // Dijkstra parents may be listed at the top level instead of per camera.
    std::vector<double> top_parent;
    NodeNumbers(fs["dijkstra_parent"], &top_parent);
    if (!top_parent.empty() && static_cast<int>(top_parent.size()) != M) top_parent.clear();

    c.cameras.resize(M);
    for (int i = 0; i < M; ++i) {
      ReportCamera& rc = c.cameras[i];
      const cv::FileNode n = fs[CamName(i)];
      if (n.empty() || !n.isMap()) {
        rc.reason = "no " + CamName(i) + " entry in the file";
        c.notes.push_back(CamName(i) + " missing");
        continue;
      }
      std::string why;
      rc.has_intrinsics = NodeIntrinsics(n, &rc.camera, &why);
      if (!rc.has_intrinsics) c.notes.push_back(CamName(i) + ": intrinsics unusable (" + why + ")");
      rc.has_pose = NodePose(n, &rc.cam_from_world);
      int flag = 1;
      const bool has_flag = NodeInt(n["calibrated"], &flag);
      const cv::FileNode reason = n["reason"];
      if (!reason.empty() && reason.isString()) rc.reason = static_cast<std::string>(reason);
      rc.calibrated = rc.has_pose && (!has_flag || flag != 0);
      if (!rc.calibrated && rc.reason.empty())
        rc.reason = has_flag && flag == 0 ? "marked calibrated: 0" : "no valid R, t";
      if (!NodeDouble(n["reprojection_rms"], &rc.reprojection_rms)) rc.reprojection_rms = -1;
      if (!NodeInt(n["observations"], &rc.observations)) rc.observations = -1;
      std::vector<double> s;
      if (NodeNumbers(n["position_std"], &s) && s.size() == 3) {
        rc.has_position_std = true;
        rc.position_std = Eigen::Vector3d(s[0], s[1], s[2]);
      }
      const cv::FileNode v = n["verdict"], ns = n["next_step"];
      if (v.isString()) rc.verdict = static_cast<std::string>(v);
      if (rc.verdict != "" && rc.verdict != "pass" && rc.verdict != "warn" &&
          rc.verdict != "fail") {
        c.notes.push_back(CamName(i) + ".verdict '" + rc.verdict + "' is not pass, warn or fail");
        rc.verdict.clear();
      }
      if (ns.isString()) rc.next_step = static_cast<std::string>(ns);
      if (!rc.calibrated) {
        rc.verdict = "fail";
        if (rc.next_step.empty()) rc.next_step = rc.reason;
      }
      int parent = -2;
      if (NodeInt(n["parent"], &parent) || NodeInt(n["dijkstra_parent"], &parent))
        rc.parent = parent >= -1 && parent < M ? parent : -2;
      else if (!top_parent.empty())
        rc.parent = static_cast<int>(top_parent[i]);
    }

    const cv::FileNode v = fs["verdict"];
    if (v.isString()) c.verdict = static_cast<std::string>(v);
    c.verdict_in_file = c.verdict == "good" || c.verdict == "usable" || c.verdict == "poor";
    if (!c.verdict_in_file) {
      c.notes.push_back(c.verdict.empty()
                            ? "no verdict in the file (written before verdicts): "
                              "derived here from the cameras' RMS"
                            : "verdict '" + c.verdict + "' is not good, usable or poor");
      c.verdict.clear();
    }
    std::string which;
    cv::FileNode g = FirstOf(fs, {"vision_graph_rms", "pairwise_rms", "vision_graph"}, &which);
    if (!g.empty() && g.isMap() && !g["pairwise_rms"].empty())
      g = g["pairwise_rms"];
    else if (!g.empty() && g.isMap() && !g["rms"].empty())
      g = g["rms"];
    if (g.empty()) {
      c.notes.push_back("no vision graph (key vision_graph_rms) in the file");
    } else if (!NodeSquareMatrix(g, M, &c.pair_rms)) {
      c.notes.push_back(which + " is not a " + std::to_string(M) + "x" + std::to_string(M) +
                        " matrix");
      c.pair_rms.resize(0, 0);
    }
    cv::FileNode cf = FirstOf(fs, {"common_frames", "vision_graph_common_frames"});
    if (cf.empty()) {
      cv::FileNode vg = fs["vision_graph"];
      if (!vg.empty() && vg.isMap()) cf = vg["common_frames"];
    }
    Eigen::MatrixXd cfd;
    if (!cf.empty() && NodeSquareMatrix(cf, M, &cfd)) c.common_frames = cfd.cast<int>();
    const cv::FileNode vg = fs["vision_graph"];
    if (!vg.empty() && vg.isMap() && !vg["skipped_pairs"].empty()) {
      std::vector<double> v;
      int rows = 0, cols = 0;
      if (NodeNumbers(vg["skipped_pairs"], &v, &rows, &cols) && (cols == 2 || v.empty())) {
        c.pair_skipped = Eigen::MatrixXi::Zero(M, M);
        for (size_t k = 0; k + 1 < v.size(); k += 2) {
          const int a = static_cast<int>(v[k]), b = static_cast<int>(v[k + 1]);
          if (a >= 0 && a < M && b >= 0 && b < M) c.pair_skipped(a, b) = c.pair_skipped(b, a) = 1;
        }
      } else {
        c.notes.push_back("vision_graph.skipped_pairs is not an Nx2 matrix of camera pairs");
      }
    }

    const cv::FileNode out = FirstOf(fs, {"outliers", "rejected_outliers"}, &which);
    int num_outliers = -1;
    if (out.empty() && NodeInt(fs["num_outliers"], &num_outliers) && num_outliers == 0) {
      c.has_outliers = true;  // the writer omits an empty list
    } else if (out.empty()) {
      c.notes.push_back("no rejected-outlier list (key outliers) in the file");
    } else {
      c.has_outliers = true;
      std::vector<double> v;
      int rows = 0, cols = 0;
      if (out.isSeq() && out.size() > 0 && (*out.begin()).isMap()) {
        for (const auto& e : out) {
          int cam = 0;
          double fr = 0;
          if (NodeDouble(e["frame"], &fr) && NodeInt(e["camera"], &cam))
            c.outliers.push_back({static_cast<int64_t>(fr), cam});
        }
      } else if (NodeNumbers(out, &v, &rows, &cols) && cols >= 2) {
        for (int r = 0; r < rows; ++r)
          c.outliers.push_back(
              {static_cast<int64_t>(v[r * cols]), static_cast<int>(std::lround(v[r * cols + 1]))});
      } else if (!(out.isSeq() && out.size() == 0) && !NodeNumbers(out, &v)) {
        // An empty matrix or sequence is a valid "none".
        if (!(out.isMap() && out["rows"].isInt() && static_cast<int>(out["rows"]) == 0)) {
          c.notes.push_back(which + " is neither an Nx2 matrix nor a list of {frame, camera}");
          c.has_outliers = false;
        }
      }
    }
    ReadExtraSummary(fs, &c);
    // vsncal track's generation keys (calibration_io.h, CalibrationGeneration).
    double t = 0;
    if (NodeInt(fs["generation"], &c.generation) && c.generation >= 0) {
      if (NodeDouble(fs["t_realtime_us"], &t)) c.t_realtime_us = static_cast<int64_t>(t);
      std::vector<double> changed;
      if (NodeNumbers(fs["changed_cameras"], &changed))
        for (double x : changed)
          if (x >= 0 && x < M) c.changed_cameras.push_back(static_cast<int>(x));
    } else {
      c.generation = -1;
    }
  } catch (const cv::Exception& e) {
    if (error) *error = StorageError(e, path);
    return false;
  }
  *calib = std::move(c);
  return true;
}

// ---- the generations of vsncal track ------------------------------------------------

void ReadCalibrationHistory(const std::string& dir, std::vector<ReportGeneration>* history,
                            std::vector<std::string>* notes, size_t max_files) {
  history->clear();
  std::vector<std::pair<int, std::string>> files;
  for (const std::string& name : ListFolder(dir)) {
    // calibration-NNNN.yaml, as NextCalibrationNumber (calib_output.h) counts them.
    if (name.compare(0, 12, "calibration-") != 0) continue;
    char* end = nullptr;
    const long k = std::strtol(name.c_str() + 12, &end, 10);
    if (end == name.c_str() + 12 || std::string(end) != ".yaml" || k < 0 || k > 100000000) continue;
    files.push_back({static_cast<int>(k), name});
  }
  std::sort(files.begin(), files.end());
  if (files.size() > max_files) {
    notes->push_back(dir + ": " + std::to_string(files.size()) +
                     " calibration-NNNN.yaml; the history shows the newest " +
                     std::to_string(max_files));
    files.erase(files.begin(), files.end() - static_cast<long>(max_files));
  }
  for (const auto& f : files) {
    ReportGeneration g;
    g.path = dir + "/" + f.second;
    g.number = f.first;
    std::string why;
    if (!ReadCalibrationForReport(g.path, &g.calibration, &why)) {
      notes->push_back("history: " + why);
      continue;
    }
    history->push_back(std::move(g));
  }
}

// ---- truth ------------------------------------------------------------------------

void ReadTruthForReport(const std::string& truth_dir, int num_cameras, ReportTruth* truth,
                        std::vector<std::string>* notes) {
  *truth = ReportTruth();
  // An optional truth file: absent, nothing; unreadable, a note with what is lost.
  auto open = [&](const std::string& path, const char* lost, cv::FileStorage* fs) {
    std::string why;
    if (!FileExists(path)) return false;
    if (OpenStorageFile(path, fs, &why)) return true;
    notes->push_back(why + "; " + lost);
    return false;
  };
  const std::string cams = truth_dir + "/cameras.yaml";
  cv::FileStorage fs;
  if (open(cams, "no error against truth", &fs)) {
    try {
      std::vector<Rigid3d> poses;
      for (int i = 0; i < num_cameras; ++i) {
        Rigid3d p;
        const cv::FileNode n = fs[CamName(i)];
        if (n.empty() || !NodePose(n, &p)) break;
        poses.push_back(p);
      }
      if (static_cast<int>(poses.size()) == num_cameras) {
        truth->has_cameras = true;
        truth->cam_from_world = poses;
      } else {
        notes->push_back(cams + ": fewer true poses than cameras; no error against truth");
      }
    } catch (const std::exception& e) {
      notes->push_back(StorageError(e, cams) + "; no error against truth");
    }
  }
  const std::string scene = truth_dir + "/scene.yaml";
  if (open(scene, "occluders not drawn", &fs)) {
    try {
      const cv::FileNode occ = fs["occluders"];
      if (!occ.empty() && occ.isSeq()) {
        for (const auto& b : occ) {
          std::vector<double> lo, hi;
          if (NodeNumbers(b["min"], &lo) && NodeNumbers(b["max"], &hi) && lo.size() == 3 &&
              hi.size() == 3)
            truth->occluders.push_back(
                {Eigen::Vector3d(lo[0], lo[1], lo[2]), Eigen::Vector3d(hi[0], hi[1], hi[2])});
        }
      }
    } catch (const std::exception& e) {
      notes->push_back(StorageError(e, scene) + "; occluders not drawn");
    }
  }
}

}  // namespace vsn
