#include "host/lib/report.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <dirent.h>
#include <map>
#include <memory>
#include <numeric>
#include <set>

#include <Eigen/Dense>
#include <opencv2/core.hpp>

#include "host/lib/calibration_io.h"
#include "host/lib/capture.h"
#include "host/lib/io_util.h"
#include "host/lib/point_selection.h"
#include "host/lib/svg.h"
#include "host/lib/yaml_util.h"

namespace vsn {

namespace {

// ---- small helpers -----------------------------------------------------------

std::string Fmt(double x, int decimals) {
  if (!std::isfinite(x)) return std::isnan(x) ? "n/a" : (x > 0 ? "INF" : "-INF");
  if (std::fabs(x) < 0.5 * std::pow(10.0, -decimals)) x = 0;  // no "-0.000"
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, x);
  return buf;
}

std::string Esc(const std::string& s) {
  return XmlEscape(s);
}

std::string CamName(int i) {
  return "cam" + std::to_string(i);
}

// Qualitative palette (colour-blind friendly, Tableau 10).
const char* CamColor(int i) {
  static const char* kColors[] = {"#4e79a7", "#f28e2b", "#59a14f", "#e15759", "#76b7b2",
                                  "#edc948", "#b07aa1", "#ff9da7", "#9c755f", "#bab0ac"};
  return kColors[((i % 10) + 10) % 10];
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double pos = p * (v.size() - 1);
  const size_t i = static_cast<size_t>(std::floor(pos));
  if (i + 1 >= v.size()) return v.back();
  return v[i] + (pos - i) * (v[i + 1] - v[i]);
}

double Rms(const std::vector<double>& v) {
  if (v.empty()) return 0;
  double s = 0;
  for (double x : v) s += x * x;
  return std::sqrt(s / v.size());
}

// 1, 2 or 5 times a power of ten, >= x.
double NiceCeil(double x) {
  if (!(x > 0)) return 1;
  const double mag = std::pow(10.0, std::floor(std::log10(x)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * mag >= x * (1 - 1e-12)) return m * mag;
  return 10 * mag;
}
// 1, 2 or 5 times a power of ten, <= x.
double NiceFloor(double x) {
  if (!(x > 0)) return 1;
  const double mag = std::pow(10.0, std::floor(std::log10(x)));
  for (double m : {5.0, 2.0, 1.0})
    if (m * mag <= x * (1 + 1e-12)) return m * mag;
  return mag;
}

std::string TickLabel(double v, double step) {
  int dec = 0;
  if (step < 1) dec = static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  return Fmt(std::fabs(v) < step * 1e-6 ? 0.0 : v, std::min(dec, 6));
}

// Andrew's monotone chain.
std::vector<Eigen::Vector2d> ConvexHull(std::vector<Eigen::Vector2d> p) {
  std::sort(p.begin(), p.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  if (p.size() < 3) return p;
  auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  std::vector<Eigen::Vector2d> h(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  return h;
}

// ---- FileStorage reading -------------------------------------------------------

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
  std::string text;
  if (!FileExists(path)) return fail("no such file");
  if (!ReadWholeFile(path, &text, error)) return false;
  if (text.empty()) return fail("empty file");
  ReportCalibration c;
  try {
    cv::FileStorage fs(
        text, cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    if (!fs.isOpened()) return fail("cannot open as OpenCV FileStorage YAML");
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
  } catch (const cv::Exception& e) {
    return fail(std::string("malformed YAML: ") + e.what());
  }
  *calib = std::move(c);
  return true;
}

// ---- truth ------------------------------------------------------------------------

void ReadTruthForReport(const std::string& truth_dir, int num_cameras, ReportTruth* truth,
                        std::vector<std::string>* notes) {
  *truth = ReportTruth();
  const std::string cams = truth_dir + "/cameras.yaml";
  if (FileExists(cams)) {
    try {
      cv::FileStorage fs(cams, cv::FileStorage::READ);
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
    } catch (const cv::Exception&) {
      notes->push_back(cams + ": unreadable; no error against truth");
    }
  }
  const std::string scene = truth_dir + "/scene.yaml";
  if (FileExists(scene)) {
    try {
      cv::FileStorage fs(scene, cv::FileStorage::READ);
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
    } catch (const cv::Exception&) {
      notes->push_back(scene + ": unreadable; occluders not drawn");
    }
  }
}

// ---- reconstruction for residuals ----------------------------------------------------

namespace {

struct CamGeom {
  bool ok = false;
  const Camera* cam = nullptr;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d Rt = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero(), C = Eigen::Vector3d::Zero();

  bool Project(const Eigen::Vector3d& X, Eigen::Vector2d* uv) const {
    const Eigen::Vector3d pc = R * X + t;
    if (!(pc.z() > 1e-9)) return false;
    return cam->ImgFromCam(pc, uv) && uv->allFinite();
  }
  // The same with d(uv)/d(X) (the model's Jacobian times R).
  bool Project(const Eigen::Vector3d& X, Eigen::Vector2d* uv,
               Eigen::Matrix<double, 2, 3>* d_uv_d_X) const {
    const Eigen::Vector3d pc = R * X + t;
    if (!(pc.z() > 1e-9)) return false;
    Eigen::Matrix<double, 2, 3> J;
    if (!cam->ImgFromCam(pc, uv, &J) || !uv->allFinite() || !J.allFinite()) return false;
    *d_uv_d_X = J * R;
    return true;
  }
  // Pixels per radian near the axis (a bound's scale for cheap pre-checks).
  double focal = 0;
};

std::vector<CamGeom> CameraGeometry(const ReportCalibration& calib) {
  std::vector<CamGeom> g(calib.num_cameras);
  for (int i = 0; i < calib.num_cameras; ++i) {
    const ReportCamera& c = calib.cameras[i];
    if (!c.calibrated || !c.has_intrinsics) continue;
    g[i].ok = true;
    g[i].cam = &c.camera;
    g[i].R = c.cam_from_world.R();
    g[i].Rt = g[i].R.transpose();
    g[i].t = c.cam_from_world.translation;
    g[i].C = c.cam_from_world.Center();
    g[i].focal = c.camera.MeanFocal();
  }
  return g;
}

struct RayBlob {
  int cam;
  Eigen::Vector2d uv;
  Eigen::Vector3d dir;  // unit, world
};

// Gauss-Newton on the reprojection error of X over the member blobs
// (the camera models' Jacobians; 3 unknowns).
Eigen::Vector3d RefinePoint(const std::vector<CamGeom>& geo, const std::vector<RayBlob>& blobs,
                            const std::vector<int>& members, Eigen::Vector3d X) {
  for (int it = 0; it < 6; ++it) {
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    bool ok = true;
    for (int m : members) {
      Eigen::Vector2d p0;
      Eigen::Matrix<double, 2, 3> J;
      if (!geo[blobs[m].cam].Project(X, &p0, &J)) {
        ok = false;
        break;
      }
      const Eigen::Vector2d r = blobs[m].uv - p0;
      H += J.transpose() * J;
      g += J.transpose() * r;
    }
    if (!ok) break;
    const Eigen::Vector3d dx = (H + 1e-9 * Eigen::Matrix3d::Identity()).ldlt().solve(g);
    if (!dx.allFinite()) break;
    X += dx;
    if (dx.norm() < 1e-9 * std::max(1.0, X.norm())) break;
  }
  return X;
}

// How far the points a, b[, c] are from the wand's shape (metres): for 3
// markers the middle one's distances against L_AB and L_BC (either order) and
// the bend (AB + BC - AC); for 2 markers the length against L_AB. *length:
// the end-to-end distance.
double WandGeometryCost(const std::vector<Eigen::Vector3d>& pts, int a, int b, int c,
                        const WandSpec& wand, double* length) {
  if (c < 0) {
    *length = (pts[a] - pts[b]).norm();
    return std::fabs(*length - wand.L_AB);
  }
  const int idx[3] = {a, b, c};
  double best = 1e300;
  for (int mid = 0; mid < 3; ++mid) {
    const Eigen::Vector3d& m = pts[idx[mid]];
    const Eigen::Vector3d& e1 = pts[idx[(mid + 1) % 3]];
    const Eigen::Vector3d& e2 = pts[idx[(mid + 2) % 3]];
    const double d1 = (m - e1).norm(), d2 = (m - e2).norm(), ends = (e1 - e2).norm();
    const double bend = d1 + d2 - ends;
    const double fit = std::min(std::fabs(d1 - wand.L_AB) + std::fabs(d2 - wand.L_BC),
                                std::fabs(d2 - wand.L_AB) + std::fabs(d1 - wand.L_BC));
    if (fit + bend < best) {
      best = fit + bend;
      *length = ends;
    }
  }
  return best;
}

}  // namespace

ReportReconstruction ReconstructForReport(const ReportCalibration& calib, const Dataset& dataset,
                                          const ReportOptions& options) {
  // A pair of rays missing each other by more than this many tolerances
  // (as angle x focal length) is not projected.
  constexpr double kPreCheckMargin = 4.0;
  // An extended candidate whose mean error is below this many tolerances
  // settles its blobs: seeds of two of them are not extended again.
  constexpr double kSettledErr = 0.2;
  ReportReconstruction rec;
  const std::vector<CamGeom> geo = CameraGeometry(calib);
  double tol = options.match_tolerance_px;
  if (calib.reprojection_rms > 0) tol = std::max(tol, 6 * calib.reprojection_rms);
  const int M = calib.num_cameras;
  const auto& all = dataset.blobs;
  size_t begin = 0;
  while (begin < all.size()) {
    size_t end = begin;
    while (end < all.size() && all[end].frame == all[begin].frame) ++end;
    const int64_t frame = all[begin].frame;
    // Rays of this frame's blobs in calibrated cameras.
    std::vector<RayBlob> blobs;
    std::vector<std::vector<int>> by_cam(M);
    for (size_t k = begin; k < end; ++k) {
      const BlobObservation& b = all[k];
      if (b.camera < 0 || b.camera >= M || !geo[b.camera].ok) continue;
      const auto bearing = geo[b.camera].cam->CamFromImg(b.uv);
      if (!bearing) continue;
      by_cam[b.camera].push_back(static_cast<int>(blobs.size()));
      blobs.push_back({b.camera, b.uv, (geo[b.camera].Rt * *bearing).normalized()});
    }
    begin = end;
    // Two-view seeds: pairs of rays whose closest approach may reproject
    // within the tolerance, by a cheap bound (the miss between the rays as an
    // angle times the focal length, with a wide margin for distortion); the
    // projections are checked only for the seeds that get extended.
    struct Candidate {
      std::vector<int> members;
      Eigen::Vector3d X;
      double err;
      double cos_angle;  // of the seed pair's rays (nearer 0 = better conditioned)
    };
    std::vector<Candidate> seeds;
    for (size_t i = 0; i < blobs.size(); ++i) {
      for (size_t j = i + 1; j < blobs.size(); ++j) {
        const RayBlob &a = blobs[i], &b = blobs[j];
        if (a.cam == b.cam) continue;
        const Eigen::Vector3d w0 = geo[a.cam].C - geo[b.cam].C;
        const double bb = a.dir.dot(b.dir), d = a.dir.dot(w0), e = b.dir.dot(w0);
        const double den = 1 - bb * bb;
        if (den < 1e-10) continue;
        const double s = (bb * e - d) / den, t = (e - bb * d) / den;
        if (s <= 0 || t <= 0) continue;
        const Eigen::Vector3d Pa = geo[a.cam].C + s * a.dir, Pb = geo[b.cam].C + t * b.dir;
        const double half_miss = 0.5 * (Pa - Pb).norm();
        if (geo[a.cam].focal * half_miss / s > kPreCheckMargin * tol ||
            geo[b.cam].focal * half_miss / t > kPreCheckMargin * tol)
          continue;
        seeds.push_back({{static_cast<int>(i), static_cast<int>(j)}, 0.5 * (Pa + Pb), 0, bb});
      }
    }
    // Extended to every camera that agrees, the best-conditioned seeds first;
    // a seed whose two blobs already sit together in an extended candidate
    // that fits well would only find that candidate again (32 cameras: ~500
    // seeds per marker). Where it does not fit well (markers close together
    // in some images), every seed is extended and the greedy choice below
    // picks among them.
    std::sort(seeds.begin(), seeds.end(), [](const Candidate& x, const Candidate& y) {
      return std::fabs(x.cos_angle) < std::fabs(y.cos_angle);
    });
    std::vector<Candidate> cands;
    std::vector<char> settled(blobs.size(), 0);  // in a well-fitting extended candidate
    for (Candidate& c : seeds) {
      const int i = c.members[0], j = c.members[1];
      if (settled[i] && settled[j]) continue;  // both already in well-fitting points
      Eigen::Vector2d pa, pb;
      if (!geo[blobs[i].cam].Project(c.X, &pa) || !geo[blobs[j].cam].Project(c.X, &pb) ||
          (pa - blobs[i].uv).norm() > tol || (pb - blobs[j].uv).norm() > tol)
        continue;
      // Extended from the seed's point, then once more from the point refined
      // on those members (a seed's depth can be poor).
      const int cam_a = blobs[i].cam, cam_b = blobs[j].cam;
      auto extend = [&](const Eigen::Vector3d& X, Candidate* out) {
        out->members = {i, j};
        out->err = 0;
        for (int cam = 0; cam < M; ++cam) {
          Eigen::Vector2d p;
          if (by_cam[cam].empty() || !geo[cam].Project(X, &p)) continue;
          int best = -1;
          double best_e = tol;
          for (int k : by_cam[cam]) {
            const double ek = (p - blobs[k].uv).norm();
            if (ek <= best_e) {
              best_e = ek;
              best = k;
            }
          }
          if (cam == cam_a || cam == cam_b) {
            out->err += best >= 0 ? best_e : tol;
          } else if (best >= 0) {
            out->members.push_back(best);
            out->err += best_e;
          }
        }
        out->err /= out->members.size();
      };
      extend(c.X, &c);
      if (c.members.size() > 2) {
        const Eigen::Vector3d X = RefinePoint(geo, blobs, c.members, c.X);
        Candidate again = c;
        again.X = X;
        if (X.allFinite()) extend(X, &again);
        if (again.members.size() >= c.members.size()) c = std::move(again);
      }
      if (c.members.size() >= 3 && c.err <= kSettledErr * tol)
        for (int m : c.members) settled[m] = 1;
      cands.push_back(std::move(c));
    }
    std::sort(cands.begin(), cands.end(), [](const Candidate& x, const Candidate& y) {
      if (x.members.size() != y.members.size()) return x.members.size() > y.members.size();
      return x.err < y.err;
    });
    std::vector<char> used(blobs.size(), 0);
    std::vector<Eigen::Vector3d> frame_points;
    for (Candidate& c : cands) {
      // Blobs taken by a point accepted before leave the candidate (two
      // markers merged into one blob belong to one point); what remains is
      // accepted while it keeps two cameras and half of its members.
      const size_t had = c.members.size();
      c.members.erase(
          std::remove_if(c.members.begin(), c.members.end(), [&](int m) { return used[m] != 0; }),
          c.members.end());
      if (c.members.size() < 2 || 2 * c.members.size() < had) continue;
      for (int m : c.members) used[m] = 1;
      const Eigen::Vector3d X = RefinePoint(geo, blobs, c.members, c.X);
      std::vector<ReportResidual> res;
      bool ok = X.allFinite();
      for (int m : c.members) {
        Eigen::Vector2d p;
        if (!ok || !geo[blobs[m].cam].Project(X, &p)) {
          ok = false;
          break;
        }
        res.push_back({frame, blobs[m].cam, blobs[m].uv, blobs[m].uv - p,
                       static_cast<int>(rec.points.size())});
      }
      if (!ok) continue;
      rec.residuals.insert(rec.residuals.end(), res.begin(), res.end());
      rec.points.push_back(X);
      frame_points.push_back(X);
    }
    if (!frame_points.empty()) ++rec.frames_with_points;
    const int nm = dataset.wand.markers;
    const int np = static_cast<int>(frame_points.size());
    if (np >= nm && np <= 10 && dataset.wand.Length() > 0) {
      ++rec.wand_frames_tried;
      double best_cost = 1e300, best_len = 0;
      for (int a = 0; a < np; ++a)
        for (int b = a + 1; b < np; ++b)
          for (int c = (nm == 3 ? b + 1 : np); c < (nm == 3 ? np : np + 1); ++c) {
            double len = 0;
            const double cost =
                WandGeometryCost(frame_points, a, b, nm == 3 ? c : -1, dataset.wand, &len);
            if (cost < best_cost) {
              best_cost = cost;
              best_len = len;
            }
          }
      if (best_cost <= options.wand_gate * dataset.wand.Length())
        rec.wand_length_error.push_back(best_len - dataset.wand.Length());
    }
  }
  return rec;
}

// ---- a minimal JSON reader for the bench file ----------------------------------------

namespace {

struct Json {
  enum Type { kNull, kBool, kNumber, kString, kArray, kObject } type = kNull;
  double number = 0;
  std::string str;
  std::vector<Json> items;                            // array
  std::vector<std::pair<std::string, Json>> members;  // object, in file order
  const Json* Get(const std::string& key) const {
    for (const auto& m : members)
      if (m.first == key) return &m.second;
    return nullptr;
  }
};

class JsonParser {
 public:
  explicit JsonParser(const std::string& s) : s_(s) {}
  bool Parse(Json* out) {
    if (!Value(out, 0)) return false;
    Ws();
    return i_ == s_.size();
  }

 private:
  void Ws() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\n' || s_[i_] == '\r' || s_[i_] == '\t'))
      ++i_;
  }
  bool Lit(const char* w) {
    const size_t n = std::strlen(w);
    if (s_.compare(i_, n, w) != 0) return false;
    i_ += n;
    return true;
  }
  bool Str(std::string* out) {
    if (i_ >= s_.size() || s_[i_] != '"') return false;
    ++i_;
    while (i_ < s_.size() && s_[i_] != '"') {
      char c = s_[i_++];
      if (c == '\\') {
        if (i_ >= s_.size()) return false;
        const char e = s_[i_++];
        switch (e) {
          case 'n':
            c = '\n';
            break;
          case 't':
            c = '\t';
            break;
          case 'r':
            c = '\r';
            break;
          case 'b':
            c = '\b';
            break;
          case 'f':
            c = '\f';
            break;
          case 'u':
            if (i_ + 4 > s_.size()) return false;
            i_ += 4;
            c = '?';  // not needed for numbers and keys
            break;
          default:
            c = e;
        }
      }
      out->push_back(c);
    }
    if (i_ >= s_.size()) return false;
    ++i_;
    return true;
  }
  bool Value(Json* v, int depth) {
    if (depth > 64) return false;
    Ws();
    if (i_ >= s_.size()) return false;
    const char c = s_[i_];
    if (c == '{') {
      ++i_;
      v->type = Json::kObject;
      Ws();
      if (i_ < s_.size() && s_[i_] == '}') return ++i_, true;
      while (true) {
        Ws();
        std::string key;
        if (!Str(&key)) return false;
        Ws();
        if (i_ >= s_.size() || s_[i_] != ':') return false;
        ++i_;
        Json val;
        if (!Value(&val, depth + 1)) return false;
        v->members.emplace_back(key, std::move(val));
        Ws();
        if (i_ < s_.size() && s_[i_] == ',') {
          ++i_;
          continue;
        }
        if (i_ < s_.size() && s_[i_] == '}') return ++i_, true;
        return false;
      }
    }
    if (c == '[') {
      ++i_;
      v->type = Json::kArray;
      Ws();
      if (i_ < s_.size() && s_[i_] == ']') return ++i_, true;
      while (true) {
        Json val;
        if (!Value(&val, depth + 1)) return false;
        v->items.push_back(std::move(val));
        Ws();
        if (i_ < s_.size() && s_[i_] == ',') {
          ++i_;
          continue;
        }
        if (i_ < s_.size() && s_[i_] == ']') return ++i_, true;
        return false;
      }
    }
    if (c == '"') {
      v->type = Json::kString;
      return Str(&v->str);
    }
    if (Lit("true")) {
      v->type = Json::kBool;
      v->number = 1;
      return true;
    }
    if (Lit("false")) {
      v->type = Json::kBool;
      return true;
    }
    if (Lit("null")) return true;
    const char* start = s_.c_str() + i_;
    char* endp = nullptr;
    const double x = std::strtod(start, &endp);
    if (endp == start) return false;
    i_ += endp - start;
    v->type = Json::kNumber;
    v->number = x;
    return true;
  }
  const std::string& s_;
  size_t i_ = 0;
};

// The sweep: the first array of objects whose elements have a numeric key
// naming the noise ("sigma", "noise", "sigma_px", ...).
const Json* FindSweep(const Json& j, std::string* sigma_key, int depth = 0) {
  if (depth > 8) return nullptr;
  if (j.type == Json::kArray && !j.items.empty() && j.items[0].type == Json::kObject) {
    for (const auto& m : j.items[0].members) {
      if (m.second.type != Json::kNumber) continue;
      if (m.first.find("sigma") != std::string::npos ||
          m.first.find("noise") != std::string::npos) {
        *sigma_key = m.first;
        return &j;
      }
    }
  }
  for (const auto& it : j.items)
    if (const Json* r = FindSweep(it, sigma_key, depth + 1)) return r;
  for (const auto& m : j.members)
    if (const Json* r = FindSweep(m.second, sigma_key, depth + 1)) return r;
  return nullptr;
}

// ---- page parts ------------------------------------------------------------------------

// Verdicts a file does not hold (written before them): an uncalibrated camera
// fails (the reader says so), a camera whose RMS is above worst_factor times
// the median warns; the whole by calibrate's rule (VerdictOf).
void CompleteVerdicts(const ReportOptions& opt, ReportCalibration* cal) {
  std::vector<double> rms;
  for (const auto& c : cal->cameras)
    if (c.calibrated && c.reprojection_rms >= 0) rms.push_back(c.reprojection_rms);
  const double med = rms.size() >= 3 ? Percentile(rms, 0.5) : 0;
  std::vector<std::string> all;
  int calibrated = 0;
  for (int i = 0; i < cal->num_cameras; ++i) {
    ReportCamera& c = cal->cameras[i];
    calibrated += c.calibrated;
    if (c.verdict.empty()) {
      c.verdict = "pass";
      if (med > 0 && c.reprojection_rms > opt.worst_factor * med) {
        c.verdict = "warn";
        c.next_step = "RMS " + Fmt(c.reprojection_rms, 2) + " px, " +
                      Fmt(c.reprojection_rms / med, 1) + "x the median: re-check its intrinsics (" +
                      "cameras/" + CamName(i) + ".yaml)";
      }
    }
    all.push_back(c.verdict);
  }
  if (cal->verdict.empty()) cal->verdict = VerdictOf(all, calibrated >= 2);
}

// The cameras that did not pass, worst first: failures (uncalibrated ones
// first), then warnings, each by RMS from the highest.
std::vector<int> WorstFirst(const ReportCalibration& cal) {
  std::vector<int> out;
  for (int i = 0; i < cal.num_cameras; ++i)
    if (cal.cameras[i].verdict != "pass") out.push_back(i);
  auto rank = [&](int i) {
    const ReportCamera& c = cal.cameras[i];
    return c.verdict == "fail" ? (c.calibrated ? 1 : 0) : 2;
  };
  std::stable_sort(out.begin(), out.end(), [&](int a, int b) {
    if (rank(a) != rank(b)) return rank(a) < rank(b);
    return cal.cameras[a].reprojection_rms > cal.cameras[b].reprojection_rms;
  });
  return out;
}

struct Page {
  const ReportInputs& in;
  const ReportOptions& opt;
  ReportCalibration cal;  // the file's, verdicts completed (CompleteVerdicts)
  ReportReconstruction rec;
  bool has_rec = false;
  // Truth camera centres in the calibration's frame (when known).
  std::vector<Eigen::Vector3d> truth_centers;
  // Rigid map from the truth world into the calibration frame.
  Rigid3d calib_from_truth;
  bool truth_usable = false;
  // Errors after the best rigid alignment of the calibrated centres onto the
  // true ones (Umeyama, no scale): the error of the camera network itself,
  // without that of the world frame. Empty with fewer than 3 cameras.
  std::vector<double> aligned_error;
  std::vector<std::string> notes;
  std::string html;

  explicit Page(const ReportInputs& i, const ReportOptions& o) : in(i), opt(o), cal(i.calibration) {
    CompleteVerdicts(opt, &cal);
  }

  void Note(const std::string& s) { html += "<p class=\"note\">" + Esc(s) + "</p>\n"; }
};

// Is the calibration frame the truth world (triangle) or the reference camera?
void PrepareTruth(Page* p) {
  const ReportTruth& tr = p->in.truth;
  if (!tr.has_cameras) return;
  if (p->cal.world_frame == "triangle") {
    p->calib_from_truth = Rigid3d();
  } else {
    // Calibration in the reference camera's frame: truth world -> reference camera.
    p->calib_from_truth = tr.cam_from_world[p->cal.reference_camera];
  }
  for (const Rigid3d& T : tr.cam_from_world)
    p->truth_centers.push_back(p->calib_from_truth * T.Center());
  p->truth_usable = true;
  const auto& cal = p->cal;
  std::vector<int> ids;
  for (int i = 0; i < cal.num_cameras; ++i)
    if (cal.cameras[i].calibrated) ids.push_back(i);
  if (ids.size() >= 3) {
    Eigen::Matrix3Xd src(3, ids.size()), dst(3, ids.size());
    for (size_t k = 0; k < ids.size(); ++k) {
      src.col(k) = cal.cameras[ids[k]].cam_from_world.Center();
      dst.col(k) = p->truth_centers[ids[k]];
    }
    const Eigen::Matrix4d T = Eigen::umeyama(src, dst, false);
    if (T.allFinite()) {
      p->aligned_error.assign(cal.num_cameras, -1);
      for (int i : ids)
        p->aligned_error[i] = (T.topLeftCorner<3, 3>() * cal.cameras[i].cam_from_world.Center() +
                               T.topRightCorner<3, 1>() - p->truth_centers[i])
                                  .norm();
    }
  }
}

void Summary(Page* p) {
  const auto& cal = p->cal;
  int ok = 0;
  for (const auto& c : cal.cameras) ok += c.calibrated;
  std::string& h = p->html;
  h += "<section id=\"summary\"><h2>Summary</h2>\n";
  // The verdict first: the whole, then the cameras that did not pass, worst
  // first, each with what to do.
  const std::vector<int> worst = WorstFirst(cal);
  const std::string verdict = cal.verdict.empty() ? "poor" : cal.verdict;
  std::string upper = verdict;
  for (char& ch : upper) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
  h += "<div class=\"verdict " + Esc(verdict) + "\" id=\"verdict\"><b>Verdict: " + Esc(upper) +
       "</b> &#8212; ";
  if (worst.empty()) {
    h += "every camera passed (" + std::to_string(cal.num_cameras) + " of " +
         std::to_string(cal.num_cameras) + ")";
  } else {
    int fails = 0;
    for (int i : worst) fails += cal.cameras[i].verdict == "fail";
    h += std::to_string(cal.num_cameras - static_cast<int>(worst.size())) + " of " +
         std::to_string(cal.num_cameras) + " cameras passed, " + std::to_string(fails) +
         " failed, " + std::to_string(worst.size() - fails) + " with a warning";
  }
  if (!cal.verdict_in_file) h += " <span class=\"muted\">(derived here: not in the file)</span>";
  h += "\n";
  if (!worst.empty()) {
    h += "<ol class=\"next\">";
    for (int i : worst) {
      const ReportCamera& c = cal.cameras[i];
      h += "<li><span class=\"tag " + std::string(c.verdict == "fail" ? "bad" : "warn") + "\">" +
           Esc(c.verdict) + "</span> <b>" + CamName(i) + "</b>: " +
           Esc(c.next_step.empty() ? std::string("no next step in the file") : c.next_step) +
           "</li>";
    }
    h += "</ol>";
  }
  h += "</div>\n<table class=\"kv\">\n";
  auto row = [&](const std::string& k, const std::string& v, const std::string& cls = "") {
    h += "<tr><th>" + k + "</th><td" + (cls.empty() ? "" : " class=\"" + cls + "\"") + ">" + v +
         "</td></tr>\n";
  };
  row("calibration", "<code>" + Esc(p->in.calibration_path) + "</code>");
  row("dataset", p->in.has_dataset ? "<code>" + Esc(p->in.dataset_dir) + "</code>"
                                   : "<span class=\"muted\">none given</span>");
  row("cameras", std::to_string(ok) + " of " + std::to_string(cal.num_cameras) + " calibrated",
      ok == cal.num_cameras ? "good" : "bad");
  row("reference camera", CamName(cal.reference_camera));
  row("world frame", cal.world_frame == "triangle" ? "floor triangle (metres, z up)"
                     : cal.world_frame == "reference_camera"
                         ? "the reference camera's frame (metres; x right, y down, z forward)"
                         : Esc(cal.world_frame.empty() ? "not stated" : cal.world_frame));
  row("reprojection RMS", cal.reprojection_rms >= 0
                              ? Fmt(cal.reprojection_rms, 4) +
                                    " px (2-D distance; per coordinate " +
                                    Fmt(cal.reprojection_rms / std::sqrt(2.0), 4) + " px)"
                              : "<span class=\"muted\">not in the file</span>");
  row("wand length RMS (&#949;<sub>d</sub>)", cal.wand_length_rms >= 0
                                                  ? Fmt(cal.wand_length_rms * 1000, 3) + " mm"
                                                  : "<span class=\"muted\">not in the file</span>");
  if (p->has_rec) {
    std::vector<double> mags;
    for (const auto& r : p->rec.residuals) mags.push_back(r.residual.norm());
    row("re-triangulated here",
        std::to_string(p->rec.points.size()) + " markers in " +
            std::to_string(p->rec.frames_with_points) + " frames; residual RMS " +
            Fmt(Rms(mags), 4) + " px; wand length RMS " +
            (p->rec.wand_length_error.empty()
                 ? std::string("n/a")
                 : Fmt(Rms(p->rec.wand_length_error) * 1000, 3) + " mm over " +
                       std::to_string(p->rec.wand_length_error.size()) + " frames"));
  }
  if (p->truth_usable) {
    std::vector<double> errs;
    for (int i = 0; i < cal.num_cameras; ++i)
      if (cal.cameras[i].calibrated)
        errs.push_back((cal.cameras[i].cam_from_world.Center() - p->truth_centers[i]).norm());
    if (!errs.empty())
      row("camera centres vs truth",
          "RMS " + Fmt(Rms(errs) * 1000, 3) + " mm, max " +
              Fmt(*std::max_element(errs.begin(), errs.end()) * 1000, 3) + " mm");
    std::vector<double> al;
    for (double e : p->aligned_error)
      if (e >= 0) al.push_back(e);
    if (!al.empty())
      row("&#8230; after rigid alignment",
          "RMS " + Fmt(Rms(al) * 1000, 3) + " mm, max " +
              Fmt(*std::max_element(al.begin(), al.end()) * 1000, 3) +
              " mm (the network's own error, without the world frame's)");
  }
  for (const auto& e : cal.extra_summary) row(Esc(e.first), Esc(e.second));
  h += "</table>\n";
  std::vector<std::string> bad;
  for (int i = 0; i < cal.num_cameras; ++i)
    if (!cal.cameras[i].calibrated) bad.push_back(CamName(i) + ": " + cal.cameras[i].reason);
  if (!bad.empty()) {
    h += "<div class=\"alert\"><b>Not calibrated:</b><ul>";
    for (const auto& b : bad) h += "<li>" + Esc(b) + "</li>";
    h += "</ul></div>\n";
  }
  std::vector<std::string> notes = p->in.notes;
  notes.insert(notes.end(), cal.notes.begin(), cal.notes.end());
  if (!notes.empty()) {
    h += "<details class=\"notes\"><summary>" + std::to_string(notes.size()) +
         " note(s) on the inputs</summary><ul>";
    for (const auto& n : notes) h += "<li>" + Esc(n) + "</li>";
    h += "</ul></details>\n";
  }
  h += "</section>\n";
}

// ---- vision graph ----

void VisionGraphSection(Page* p) {
  const auto& cal = p->cal;
  const int M = cal.num_cameras;
  std::string& h = p->html;
  h += "<section id=\"graph\"><h2>Vision graph</h2>\n";
  bool has_parent = false;
  for (const auto& c : cal.cameras) has_parent = has_parent || c.parent >= -1;
  const bool has_rms = cal.pair_rms.rows() == M;
  if (!has_rms && !has_parent) {
    p->Note(
        "calibration.yaml has neither the pairwise RMS matrix (vision_graph_rms) nor the "
        "Dijkstra parents: no graph to draw.");
    h += "</section>\n";
    return;
  }
  h += "<p>Nodes are cameras; an edge joins two cameras whose pairwise calibration succeeded, "
       "labelled with its RMS reprojection error (px). Heavy blue edges are the Dijkstra tree "
       "from the reference camera (gold); red nodes are not calibrated.</p>\n";
  const double W = 560, H = 520, cx = W / 2, cy = H / 2 + 5, R = std::min(W, H) / 2 - 50;
  Svg svg(W, H);
  std::vector<Eigen::Vector2d> pos(M);
  for (int i = 0; i < M; ++i) {
    const double a = -M_PI / 2 + 2 * M_PI * i / M;
    pos[i] = Eigen::Vector2d(cx + R * std::cos(a), cy + R * std::sin(a));
  }
  auto is_tree = [&](int a, int b) {
    return cal.cameras[b].parent == a || cal.cameras[a].parent == b;
  };
  // Edges first, tree edges on top.
  for (int pass = 0; pass < 2; ++pass) {
    for (int a = 0; a < M; ++a) {
      for (int b = a + 1; b < M; ++b) {
        const bool tree = is_tree(a, b);
        const bool edge =
            has_rms ? (cal.pair_rms(a, b) >= 0 && std::isfinite(cal.pair_rms(a, b))) : tree;
        if (!edge || (pass == 0) == tree) continue;
        svg.Line(pos[a].x(), pos[a].y(), pos[b].x(), pos[b].y(),
                 tree ? Svg::Attr("stroke", "#1f4e9c") + Svg::Attr("stroke-width", 4.5)
                      : Svg::Attr("stroke", "#9aa3ad") + Svg::Attr("stroke-width", 1.2));
      }
    }
  }
  // Labels (for big graphs only those of the tree).
  if (has_rms) {
    for (int a = 0; a < M; ++a) {
      for (int b = a + 1; b < M; ++b) {
        const double w = cal.pair_rms(a, b);
        if (!(w >= 0) || !std::isfinite(w)) continue;
        const bool tree = is_tree(a, b);
        if (M > 16 && !tree) continue;
        // Along the edge, staggered so that crossing edges' labels do not coincide.
        const double f = 0.5 + 0.12 * (((a + b) % 3) - 1);
        const Eigen::Vector2d m = pos[a] + f * (pos[b] - pos[a]);
        const std::string label = Fmt(w, w < 10 ? 3 : 1);
        const double tw = 6.2 * label.size() + 6;
        svg.Rect(m.x() - tw / 2, m.y() - 8, tw, 15,
                 Svg::Attr("fill", "white") + Svg::Attr("fill-opacity", 0.85) + Svg::Attr("rx", 3) +
                     Svg::Attr("stroke", tree ? "#1f4e9c" : "#c8cdd2"));
        svg.Text(m.x(), m.y() + 3.5, label,
                 Svg::Attr("font-size", 10.5) + Svg::Attr("fill", tree ? "#1f4e9c" : "#444") +
                     (tree ? Svg::Attr("font-weight", "bold") : ""),
                 "middle");
      }
    }
  }
  for (int i = 0; i < M; ++i) {
    const auto& c = cal.cameras[i];
    const bool ref = i == cal.reference_camera;
    std::string title = CamName(i);
    if (!c.calibrated) title += " — not calibrated: " + c.reason;
    if (ref) title += " (reference)";
    svg.BeginGroup("", title);
    if (ref)
      svg.Circle(pos[i].x(), pos[i].y(), 24,
                 Svg::Attr("fill", "none") + Svg::Attr("stroke", "#b8860b") +
                     Svg::Attr("stroke-width", 2));
    svg.Circle(pos[i].x(), pos[i].y(), 19,
               Svg::Attr("fill", !c.calibrated ? "#fbd5d5"
                                 : ref         ? "#ffd966"
                                               : "#eef3fb") +
                   Svg::Attr("stroke", !c.calibrated ? "#c62828" : "#1f4e9c") +
                   Svg::Attr("stroke-width", 2) +
                   (!c.calibrated ? Svg::Attr("stroke-dasharray", "4 3") : ""));
    svg.Text(pos[i].x(), pos[i].y() + 4.5, CamName(i),
             Svg::Attr("font-size", 11.5) + Svg::Attr("font-weight", "bold") +
                 Svg::Attr("fill", !c.calibrated ? "#c62828" : "#1b2a41"),
             "middle");
    if (!c.calibrated)
      svg.Text(pos[i].x(), pos[i].y() + 34, "not calibrated",
               Svg::Attr("font-size", 10.5) + Svg::Attr("fill", "#c62828"), "middle");
    svg.EndGroup();
  }
  h += "<div class=\"row\"><div class=\"panel\">" + svg.Str() + "</div>\n";

  // The adjacency matrix (the paper's Fig. 15a).
  h += "<div class=\"panel\">";
  if (has_rms) {
    std::vector<double> edges;
    for (int a = 0; a < M; ++a)
      for (int b = a + 1; b < M; ++b)
        if (cal.pair_rms(a, b) >= 0 && std::isfinite(cal.pair_rms(a, b)))
          edges.push_back(cal.pair_rms(a, b));
    const double medw = edges.empty() ? 0 : Percentile(edges, 0.5);
    auto skipped = [&](int a, int b) {
      return cal.pair_skipped.rows() == M && cal.pair_skipped(a, b) != 0;
    };
    int num_skipped = 0;
    h += "<h3>Adjacency matrix (pairwise RMS, px)</h3><div class=\"scroll\"><table "
         "class=\"matrix\"><tr><th></th>";
    for (int b = 0; b < M; ++b) h += "<th>" + CamName(b) + "</th>";
    h += "</tr>\n";
    for (int a = 0; a < M; ++a) {
      h += "<tr><th>" + CamName(a) + "</th>";
      for (int b = 0; b < M; ++b) {
        const double w = cal.pair_rms(a, b);
        if (a == b) {
          h += "<td class=\"diag\">&#8212;</td>";
        } else if ((!(w >= 0) || !std::isfinite(w)) && skipped(a, b)) {
          h += "<td class=\"skip\">skipped</td>";
          ++num_skipped;
        } else if (!(w >= 0) || !std::isfinite(w)) {
          h += "<td class=\"inf\">INF</td>";
        } else {
          // Green at the median edge to orange at 3x it (where calibrate calls a
          // camera's pairwise fits suspect): relative to the noise, not to the
          // best edge.
          const double f = std::clamp(medw > 0 ? (w / medw - 1) / 2 : 0, 0.0, 1.0);
          char style[96];
          std::snprintf(style, sizeof style, "background:hsl(%d,70%%,%d%%)",
                        static_cast<int>(120 - 90 * f), static_cast<int>(88 - 10 * f));
          h += std::string("<td style=\"") + style + "\"" +
               (is_tree(a, b) ? " class=\"tree\"" : "") + ">" + Fmt(w, 3) + "</td>";
        }
      }
      h += "</tr>\n";
    }
    h += "</table></div><p class=\"small\">INF: no edge (too few common frames or an insane "
         "pairwise error). Bold: on the Dijkstra tree.";
    if (num_skipped > 0)
      h += " skipped: not calibrated by design (" + std::to_string(num_skipped / 2) +
           " pairs; the partner limit calibrates each camera's pairs with most common frames, "
           "and more only where the graph would split); not a failure.";
    h += "</p>\n";
  } else {
    p->Note(
        "no pairwise RMS matrix (vision_graph_rms) in calibration.yaml; only the Dijkstra "
        "tree is drawn.");
  }
  if (cal.common_frames.rows() == M) {
    h += "<h3>Common wand frames per pair</h3><div class=\"scroll\"><table "
         "class=\"matrix\"><tr><th></th>";
    for (int b = 0; b < M; ++b) h += "<th>" + CamName(b) + "</th>";
    h += "</tr>\n";
    for (int a = 0; a < M; ++a) {
      h += "<tr><th>" + CamName(a) + "</th>";
      for (int b = 0; b < M; ++b)
        h += a == b ? "<td class=\"diag\">&#8212;</td>"
                    : "<td" + std::string(cal.common_frames(a, b) == 0 ? " class=\"inf\"" : "") +
                          ">" + std::to_string(cal.common_frames(a, b)) + "</td>";
      h += "</tr>\n";
    }
    h += "</table></div>\n";
  }
  if (has_parent) {
    h += "<p class=\"small\">Dijkstra paths: ";
    for (int i = 0; i < M; ++i) {
      if (i == cal.reference_camera) continue;
      std::string path = CamName(i);
      int cur = i, guard = 0;
      while (cal.cameras[cur].parent >= 0 && guard++ < M) {
        cur = cal.cameras[cur].parent;
        path += " &#8592; " + CamName(cur);
      }
      if (cur != cal.reference_camera) path += " (unreachable)";
      h += path + (i + 1 < M ? "; " : "");
    }
    h += "</p>\n";
  }
  h += "</div></div></section>\n";
}

// ---- camera layout ----

struct View {
  std::string name;
  int ax, ay;             // world axes drawn right and up
  double sx = 1, sy = 1;  // signs
  std::string xlabel, ylabel;
  Eigen::Vector2d Of(const Eigen::Vector3d& p) const { return {sx * p[ax], sy * p[ay]}; }
};

void LayoutSection(Page* p) {
  const auto& cal = p->cal;
  const int M = cal.num_cameras;
  std::string& h = p->html;
  h += "<section id=\"layout\"><h2>Camera layout</h2>\n";
  std::vector<int> drawable;
  for (int i = 0; i < M; ++i)
    if (cal.cameras[i].calibrated) drawable.push_back(i);
  if (drawable.empty()) {
    p->Note("no calibrated camera to draw.");
    h += "</section>\n";
    return;
  }
  const bool tri = cal.world_frame == "triangle";
  std::vector<View> views;
  if (tri) {
    views.push_back({"from above", 0, 1, 1, 1, "x (m)", "y (m)"});
    views.push_back({"from the side", 0, 2, 1, 1, "x (m)", "z (m), up"});
  } else {
    views.push_back(
        {"from above (reference camera: x right, z forward)", 0, 2, 1, 1, "x (m)", "z (m)"});
    views.push_back(
        {"from the side (reference camera: z forward, -y up)", 2, 1, 1, -1, "z (m)", "-y (m)"});
  }
  // Scene extent from the camera centres (and the wand points).
  std::vector<Eigen::Vector3d> centers;
  for (int i : drawable) centers.push_back(cal.cameras[i].cam_from_world.Center());
  Eigen::Vector3d lo = centers[0], hi = centers[0];
  for (const auto& c : centers) {
    lo = lo.cwiseMin(c);
    hi = hi.cwiseMax(c);
  }
  double extent = (hi - lo).norm();
  if (!(extent > 0)) extent = 2.0;
  const double depth = 0.22 * extent;
  // Frustum rays: samples along the image border.
  std::vector<std::vector<Eigen::Vector3d>> far(M);
  for (int i : drawable) {
    const ReportCamera& c = cal.cameras[i];
    if (!c.has_intrinsics) continue;
    const Eigen::Matrix3d Rt = c.cam_from_world.R().transpose();
    const Eigen::Vector3d C = c.cam_from_world.Center();
    const double w = c.camera.width - 1, hh = c.camera.height - 1;
    for (int k = 0; k < 16; ++k) {
      const double t = (k % 4) / 4.0;
      Eigen::Vector2d uv;
      switch (k / 4) {
        case 0:
          uv = {t * w, 0};
          break;
        case 1:
          uv = {w, t * hh};
          break;
        case 2:
          uv = {w - t * w, hh};
          break;
        default:
          uv = {0, hh - t * hh};
          break;
      }
      const auto b = c.camera.CamFromImg(uv);
      if (b) far[i].push_back(C + depth * (Rt * *b));
    }
  }
  h += "<p>Each camera's viewing frustum (image border rays to " + Fmt(depth, 2) +
       " m) and optical axis";
  if (p->truth_usable) h += "; black rings: true centres (simulator)";
  if (!p->in.truth.occluders.empty()) h += "; grey: occluders";
  if (p->has_rec) h += "; dots: triangulated wand markers";
  h += ". World axes: x red, y green, z blue";
  h += tri ? " (the frame set by the floor triangle)." : " (the reference camera's frame).";
  h += "</p>\n<div class=\"row\">";
  // Wand points subsampled for the drawing.
  std::vector<Eigen::Vector3d> cloud;
  if (p->has_rec) {
    const size_t n = p->rec.points.size(), step = std::max<size_t>(1, n / 2500);
    for (size_t k = 0; k < n; k += step) cloud.push_back(p->rec.points[k]);
  }
  for (const View& v : views) {
    // Bounds of what is drawn.
    std::vector<Eigen::Vector2d> pts;
    for (const auto& c : centers) pts.push_back(v.Of(c));
    for (int i : drawable)
      for (const auto& f : far[i]) pts.push_back(v.Of(f));
    for (const auto& c : p->truth_centers) pts.push_back(v.Of(c));
    pts.push_back(v.Of(Eigen::Vector3d::Zero()));
    std::vector<std::vector<Eigen::Vector2d>> boxes;
    for (const auto& b : p->in.truth.occluders) {
      std::vector<Eigen::Vector2d> corners;
      for (int k = 0; k < 8; ++k) {
        const Eigen::Vector3d q((k & 1) ? b.max.x() : b.min.x(), (k & 2) ? b.max.y() : b.min.y(),
                                (k & 4) ? b.max.z() : b.min.z());
        corners.push_back(v.Of(p->calib_from_truth * q));
      }
      boxes.push_back(ConvexHull(corners));
      pts.insert(pts.end(), corners.begin(), corners.end());
    }
    Eigen::Vector2d blo = pts[0], bhi = pts[0];
    for (const auto& q : pts) {
      blo = blo.cwiseMin(q);
      bhi = bhi.cwiseMax(q);
    }
    Eigen::Vector2d span = (bhi - blo).cwiseMax(Eigen::Vector2d::Constant(0.5));
    blo -= 0.06 * span;
    bhi += 0.06 * span;
    span = bhi - blo;
    const double W = 560, margin = 46;
    const double scale = (W - 2 * margin) / span.x();
    const double H = std::clamp(span.y() * scale + 2 * margin, 220.0, 640.0);
    const double sc = std::min(scale, (H - 2 * margin) / span.y());
    const double ox = margin + 0.5 * ((W - 2 * margin) - sc * span.x());
    const double oy = margin + 0.5 * ((H - 2 * margin) - sc * span.y());
    auto X = [&](const Eigen::Vector2d& q) {
      return Eigen::Vector2d(ox + (q.x() - blo.x()) * sc, H - oy - (q.y() - blo.y()) * sc);
    };
    Svg svg(W, H);
    svg.Rect(0.5, 0.5, W - 1, H - 1, Svg::Attr("fill", "#fcfcfd") + Svg::Attr("stroke", "#dde"));
    // Grid at nice steps.
    const double step = NiceCeil(std::max(span.x(), span.y()) / 8);
    for (double gx = std::ceil(blo.x() / step) * step; gx <= bhi.x(); gx += step) {
      const Eigen::Vector2d a = X({gx, blo.y()}), b = X({gx, bhi.y()});
      svg.Line(a.x(), a.y(), b.x(), b.y(), Svg::Attr("stroke", "#eceff3"));
      svg.Text(a.x(), H - 8, TickLabel(gx, step),
               Svg::Attr("font-size", 10) + Svg::Attr("fill", "#778"), "middle");
    }
    for (double gy = std::ceil(blo.y() / step) * step; gy <= bhi.y(); gy += step) {
      const Eigen::Vector2d a = X({blo.x(), gy}), b = X({bhi.x(), gy});
      svg.Line(a.x(), a.y(), b.x(), b.y(), Svg::Attr("stroke", "#eceff3"));
      svg.Text(8, a.y() + 3.5, TickLabel(gy, step),
               Svg::Attr("font-size", 10) + Svg::Attr("fill", "#778"));
    }
    svg.Text(W - 10, H - 22, v.xlabel, Svg::Attr("font-size", 11) + Svg::Attr("fill", "#556"),
             "end");
    svg.Text(10, 16, v.ylabel, Svg::Attr("font-size", 11) + Svg::Attr("fill", "#556"));
    svg.Text(W / 2, 18, v.name,
             Svg::Attr("font-size", 13) + Svg::Attr("font-weight", "bold") +
                 Svg::Attr("fill", "#1b2a41"),
             "middle");
    for (const auto& b : boxes) {
      std::vector<Eigen::Vector2d> q;
      for (const auto& c : b) q.push_back(X(c));
      svg.Poly(q, true,
               Svg::Attr("fill", "#8d949c") + Svg::Attr("fill-opacity", 0.55) +
                   Svg::Attr("stroke", "#5f666d"));
    }
    for (const auto& c : cloud) {
      const Eigen::Vector2d q = X(v.Of(c));
      svg.Circle(q.x(), q.y(), 0.9, Svg::Attr("fill", "#6b7785") + Svg::Attr("fill-opacity", 0.25));
    }
    // World axes.
    {
      const Eigen::Vector2d o = X(v.Of(Eigen::Vector3d::Zero()));
      const double L = 0.12 * extent;
      const char* colors[3] = {"#d62728", "#2ca02c", "#1f77b4"};
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector2d e = X(v.Of(L * Eigen::Vector3d::Unit(k)));
        if ((e - o).norm() > 3) svg.Arrow(o.x(), o.y(), e.x(), e.y(), colors[k], 2);
      }
      svg.Circle(o.x(), o.y(), 3, Svg::Attr("fill", "#222"));
    }
    if (tri && p->in.has_dataset && p->in.dataset.has_triangle) {
      const auto& t = p->in.dataset.triangle;
      for (int k = 0; k < 4; ++k) {
        const Eigen::Vector2d q = X(v.Of(t.Centre(k)));
        svg.Circle(q.x(), q.y(), 3.5, Svg::Attr("fill", "#ff7f0e") + Svg::Attr("stroke", "#222"));
        if (k < static_cast<int>(t.names.size()))
          svg.Text(q.x() + 5, q.y() - 4, t.names[k],
                   Svg::Attr("font-size", 10) + Svg::Attr("fill", "#a04d00"));
      }
    }
    std::vector<Eigen::Vector4d> placed;  // label boxes: x, baseline y, width, height
    for (int i : drawable) {
      const ReportCamera& c = cal.cameras[i];
      const Eigen::Vector3d C = c.cam_from_world.Center();
      const Eigen::Vector2d q = X(v.Of(C));
      svg.BeginGroup("", CamName(i) + " at (" + Fmt(C.x(), 3) + ", " + Fmt(C.y(), 3) + ", " +
                             Fmt(C.z(), 3) + ") m");
      if (!far[i].empty()) {
        std::vector<Eigen::Vector2d> hp = {v.Of(C)};
        for (const auto& f : far[i]) hp.push_back(v.Of(f));
        std::vector<Eigen::Vector2d> hull;
        for (const auto& z : ConvexHull(hp)) hull.push_back(X(z));
        svg.Poly(hull, true,
                 Svg::Attr("fill", CamColor(i)) + Svg::Attr("fill-opacity", 0.13) +
                     Svg::Attr("stroke", CamColor(i)) + Svg::Attr("stroke-width", 1));
      }
      const Eigen::Vector3d axis = c.cam_from_world.R().transpose().col(2);
      const Eigen::Vector2d e = X(v.Of(C + depth * axis));
      svg.Line(q.x(), q.y(), e.x(), e.y(),
               Svg::Attr("stroke", CamColor(i)) + Svg::Attr("stroke-width", 1.5) +
                   Svg::Attr("stroke-dasharray", "5 3"));
      svg.Circle(q.x(), q.y(), 5.5, Svg::Attr("fill", CamColor(i)) + Svg::Attr("stroke", "#111"));
      // Label beside the centre, moved where it does not cover another label.
      const std::string label = CamName(i);
      const double lw = 7.0 * label.size(), lh = 12;
      const double offs[][2] = {{8, -7},  {8, 16}, {-8 - lw, -7},  {-8 - lw, 16},
                                {8, -20}, {8, 29}, {-8 - lw, -20}, {-8 - lw, 29}};
      Eigen::Vector2d at(q.x() + 8, q.y() - 7);
      for (const auto& o : offs) {
        const Eigen::Vector2d cand(q.x() + o[0], q.y() + o[1]);
        bool clear = true;
        for (const auto& r : placed)
          clear = clear && (cand.x() + lw < r[0] || cand.x() > r[0] + r[2] ||
                            cand.y() < r[1] - r[3] || cand.y() - lh > r[1]);
        if (clear) {
          at = cand;
          break;
        }
      }
      placed.push_back(Eigen::Vector4d(at.x(), at.y(), lw, lh));
      svg.Text(at.x(), at.y(), label,
               Svg::Attr("font-size", 11.5) + Svg::Attr("font-weight", "bold") +
                   Svg::Attr("fill", "#1b2a41"));
      svg.EndGroup();
    }
    for (size_t i = 0; i < p->truth_centers.size(); ++i) {
      const Eigen::Vector2d q = X(v.Of(p->truth_centers[i]));
      svg.Circle(
          q.x(), q.y(), 8,
          Svg::Attr("fill", "none") + Svg::Attr("stroke", "#111") + Svg::Attr("stroke-width", 1));
    }
    h += "<div class=\"panel\">" + svg.Str() + "</div>\n";
  }
  h += "</div>\n";
  std::vector<std::string> missing;
  for (int i = 0; i < M; ++i)
    if (!cal.cameras[i].calibrated) missing.push_back(CamName(i));
  if (!missing.empty()) {
    std::string s;
    for (const auto& m : missing) s += (s.empty() ? "" : ", ") + m;
    h += "<p class=\"bad\">Not drawn (not calibrated): " + Esc(s) + ".</p>\n";
  }
  if (p->in.truth.occluders.empty() && p->in.has_dataset)
    p->Note("no occluders known (truth/scene.yaml absent or without occluders).");
  h += "</section>\n";
}

// ---- per-camera table ----

void CameraTable(Page* p) {
  const auto& cal = p->cal;
  const int M = cal.num_cameras;
  std::string& h = p->html;
  // Errors against the truth are flagged relative to the noise: above 3x the
  // camera's own position sigma and twice the median error (never merely the
  // largest one).
  std::vector<double> terr(M, -1);
  std::vector<char> truth_flag(M, 0);
  if (p->truth_usable) {
    std::vector<double> all;
    for (int i = 0; i < M; ++i)
      if (cal.cameras[i].calibrated) {
        terr[i] = (cal.cameras[i].cam_from_world.Center() - p->truth_centers[i]).norm();
        all.push_back(terr[i]);
      }
    const double med = all.empty() ? 0 : Percentile(all, 0.5);
    for (int i = 0; i < M; ++i)
      truth_flag[i] = terr[i] > 0 && cal.cameras[i].has_position_std &&
                      terr[i] > 3 * cal.cameras[i].position_std.norm() && terr[i] > 2 * med;
  }
  // Residual RMS per camera from the re-triangulation.
  std::vector<std::vector<double>> res(M);
  if (p->has_rec)
    for (const auto& r : p->rec.residuals) res[r.camera].push_back(r.residual.norm());
  h += "<section id=\"cameras\"><h2>Cameras</h2>\n<div class=\"scroll\"><table "
       "class=\"data cams\">\n<tr><th>camera</th><th>status</th><th>model</th><th>obser&#173;"
       "vations</th><th>RMS (px)</th>";
  if (p->has_rec) h += "<th>re-triang. RMS (px)</th>";
  h += "<th>position x, y, z (m)</th><th>&#177; 1&#963; x, y, z (mm)</th>";
  if (p->truth_usable) h += "<th>true position (m)</th><th>error vs truth (mm)</th>";
  if (!p->aligned_error.empty()) h += "<th>after rigid alignment (mm)</th>";
  h += "<th>parent</th><th>flags</th></tr>\n";
  for (int i = 0; i < M; ++i) {
    const ReportCamera& c = cal.cameras[i];
    const std::string cls = !c.calibrated ? "uncal" : c.verdict != "pass" ? "worst" : "";
    h += "<tr" + (cls.empty() ? std::string() : " class=\"" + cls + "\"") + "><td><b>" +
         CamName(i) + "</b>" + (i == cal.reference_camera ? " (ref)" : "") + "</td>";
    h += c.calibrated ? "<td class=\"good\">calibrated</td>"
                      : "<td class=\"reason\"><span class=\"bad\">NOT CALIBRATED</span><br>" +
                            Esc(c.reason) + "</td>";
    h += "<td class=\"nowrap\">" +
         (c.has_intrinsics
              ? std::string(CameraModelName(c.camera.model)) + " " +
                    std::to_string(c.camera.width) + "&#215;" + std::to_string(c.camera.height)
              : std::string("&#8212;")) +
         "</td>";
    h += "<td class=\"num\">" + (c.observations >= 0 ? std::to_string(c.observations) : "&#8212;") +
         "</td>";
    h += "<td class=\"num\">" + (c.reprojection_rms >= 0 ? Fmt(c.reprojection_rms, 4) : "&#8212;") +
         "</td>";
    if (p->has_rec)
      h += "<td class=\"num\">" + (res[i].empty() ? std::string("&#8212;") : Fmt(Rms(res[i]), 4)) +
           "</td>";
    if (c.calibrated) {
      const Eigen::Vector3d C = c.cam_from_world.Center();
      h += "<td class=\"num\">" + Fmt(C.x(), 3) + ", " + Fmt(C.y(), 3) + ", " + Fmt(C.z(), 3) +
           "</td>";
    } else {
      h += "<td>&#8212;</td>";
    }
    h += "<td class=\"num\">" +
         (c.has_position_std && c.calibrated
              ? Fmt(c.position_std.x() * 1000, 1) + ", " + Fmt(c.position_std.y() * 1000, 1) +
                    ", " + Fmt(c.position_std.z() * 1000, 1)
              : std::string("&#8212;")) +
         "</td>";
    if (p->truth_usable) {
      const Eigen::Vector3d T = p->truth_centers[i];
      h += "<td class=\"num\">" + Fmt(T.x(), 3) + ", " + Fmt(T.y(), 3) + ", " + Fmt(T.z(), 3) +
           "</td>";
      h += "<td class=\"num" + std::string(truth_flag[i] ? " hot" : "") + "\">" +
           (terr[i] >= 0 ? Fmt(terr[i] * 1000, 3) : "&#8212;") + "</td>";
      if (!p->aligned_error.empty())
        h += "<td class=\"num\">" +
             (p->aligned_error[i] >= 0 ? Fmt(p->aligned_error[i] * 1000, 3) : "&#8212;") + "</td>";
    }
    h += "<td>" + (c.parent >= 0 ? CamName(c.parent) : c.parent == -1 ? "&#8212;" : "?") + "</td>";
    std::string flags;
    if (!c.calibrated) flags += "<span class=\"tag bad\">uncalibrated</span> ";
    if (c.calibrated && c.verdict != "pass")
      flags += "<span class=\"tag " + std::string(c.verdict == "fail" ? "bad" : "warn") + "\">" +
               Esc(c.verdict) + "</span> <span class=\"small\">" + Esc(c.next_step) + "</span> ";
    if (truth_flag[i]) flags += "<span class=\"tag warn\">error &gt; 3&#963;</span> ";
    h += "<td>" + flags + "</td></tr>\n";
  }
  h += "</table></div>\n<p class=\"small\">Reprojection RMS is the RMS of the 2-D distance "
       "&#8214;p &#8722; p&#770;&#8214; over the camera's marker observations (from "
       "calibration.yaml). ";
  if (p->has_rec)
    h += "&#8220;Re-triangulated&#8221; recomputes it here by triangulating the wand markers from "
         "the calibrated cameras (no labels), so it can differ slightly. ";
  h += "Flagged and highlighted: the cameras calibrate did not pass (its verdict: RMS against "
       "the median relative to the noise, pairwise fits against the others'), and errors "
       "against the truth above 3&#215; the camera's position &#963; and twice the median "
       "error. A clean calibration has no flag.";
  if (p->truth_usable && cal.world_frame != "triangle")
    h += " Truth is expressed in the reference camera's true frame for the comparison.";
  h += "</p>\n";
  if (!p->truth_usable && p->in.has_dataset)
    p->Note("no simulator truth (truth/cameras.yaml) in the dataset: no error against truth.");
  h += "</section>\n";
}

// ---- per-camera images ----

void CameraImages(Page* p) {
  const auto& cal = p->cal;
  const int M = cal.num_cameras;
  std::string& h = p->html;
  h += "<section id=\"images\"><h2>Camera images</h2>\n";
  if (!p->in.has_dataset) {
    p->Note(
        "no dataset folder given: wand observations, coverage and residuals need "
        "`vsncal report calibration.yaml DATASET_DIR`.");
    h += "</section>\n";
    return;
  }
  // Every blob is counted; the coverage and the dots are the wand's markers
  // only (the whole wand identified in a camera's blobs of a frame, as capture
  // identifies it), on capture's grid, so that capture and report agree.
  const CaptureOptions capture;
  const Dataset& ds = p->in.dataset;
  std::vector<int64_t> num_blobs(M, 0), wand_views(M, 0);
  std::vector<std::vector<Eigen::Vector2d>> obs(M);
  {
    std::vector<Eigen::Vector2d> uv;
    for (size_t k = 0; k < ds.blobs.size();) {
      const int64_t frame = ds.blobs[k].frame;
      const int cam = ds.blobs[k].camera;
      uv.clear();
      for (; k < ds.blobs.size() && ds.blobs[k].frame == frame && ds.blobs[k].camera == cam; ++k)
        uv.push_back(ds.blobs[k].uv);
      if (cam < 0 || cam >= M || cam >= static_cast<int>(ds.cameras.size())) continue;
      num_blobs[cam] += static_cast<int64_t>(uv.size());
      const std::vector<int> idx = WandMarkersInView(ds.cameras[cam], uv, ds.wand, capture.wand_id);
      if (!idx.empty()) ++wand_views[cam];
      for (int i : idx)
        if (i >= 0 && i < static_cast<int>(uv.size())) obs[cam].push_back(uv[i]);
    }
  }
  std::vector<std::vector<const ReportResidual*>> res(M);
  if (p->has_rec)
    for (const auto& r : p->rec.residuals) res[r.camera].push_back(&r);
  // One magnification for all cameras, so that they compare.
  std::vector<double> mags;
  for (const auto& r : p->rec.residuals) mags.push_back(r.residual.norm());
  const double p95 = Percentile(mags, 0.95);
  h += "<p>Each camera's image with its wand markers (blue, up to " +
       std::to_string(p->opt.max_points_per_camera) +
       " drawn; frames where the camera's blobs hold the whole wand, spurious blobs left out), "
       "the coverage grid of <code>vsncal capture</code> (" +
       std::to_string(capture.grid_cols) + "&#215;" + std::to_string(capture.grid_rows) +
       " cells; green: cells with wand markers, shade by count; red: empty), ";
  double mag = 1;
  if (p->has_rec && p95 > 0) {
    mag = NiceFloor(0.03 * 640 / p95);
    h += "and the residual vectors (observed &#8722; reprojected) magnified <b>&#215;" +
         Fmt(mag, mag < 1 ? 2 : 0) + "</b> (red).";
  } else {
    h += "and no residual vectors (none computed).";
  }
  // The paper's k-means++ selection (Algorithm 1) for each camera's pair with
  // its Dijkstra parent (the reference camera: its first child; without a
  // tree: the camera sharing most points), on the re-triangulated
  // correspondences (u1, v1, u2, v2).
  std::vector<std::vector<Eigen::Vector2d>> chosen(M);
  std::vector<std::string> chosen_note(M);
  if (p->has_rec && p->opt.developer) {
    std::vector<std::vector<std::pair<int, Eigen::Vector2d>>> views(p->rec.points.size());
    for (const auto& r : p->rec.residuals) views[r.point].push_back({r.camera, r.uv});
    for (int i = 0; i < M; ++i) {
      int partner = cal.cameras[i].parent >= 0 ? cal.cameras[i].parent : -1;
      for (int j = 0; j < M && partner < 0; ++j)
        if (cal.cameras[j].parent == i) partner = j;
      if (partner < 0) {
        std::vector<int> common(M, 0);
        for (const auto& v : views) {
          bool has_i = false;
          for (const auto& e : v) has_i = has_i || e.first == i;
          if (has_i)
            for (const auto& e : v)
              if (e.first != i) ++common[e.first];
        }
        const int best =
            static_cast<int>(std::max_element(common.begin(), common.end()) - common.begin());
        if (common[best] > 0) partner = best;
      }
      if (partner < 0) continue;
      std::vector<Eigen::Vector4d> x;
      std::vector<Eigen::Vector2d> uv_i;
      for (const auto& v : views) {
        const Eigen::Vector2d *a = nullptr, *b = nullptr;
        for (const auto& e : v) {
          if (e.first == i) a = &e.second;
          if (e.first == partner) b = &e.second;
        }
        if (a && b) {
          x.push_back(Eigen::Vector4d(a->x(), a->y(), b->x(), b->y()));
          uv_i.push_back(*a);
        }
      }
      if (x.size() < 2) continue;
      PointSelectionOptions so;
      so.k = p->opt.kmeans_points;
      for (int k : SelectPointsKMeansPP(x, so)) chosen[i].push_back(uv_i[k]);
      chosen_note[i] = "k-means++: " + std::to_string(chosen[i].size()) + " of " +
                       std::to_string(x.size()) + " correspondences with " + CamName(partner);
    }
    h += " Orange rings: the points the paper's k-means++ selection (Algorithm 1, k = " +
         std::to_string(p->opt.kmeans_points) +
         ", seed 1) picks from the correspondences with the camera's Dijkstra parent.";
  }
  h += "</p>\n";
  h += "<div class=\"cards\">\n";
  for (int i = 0; i < M; ++i) {
    const ReportCamera& c = cal.cameras[i];
    int w = 0, hh = 0;
    if (c.has_intrinsics) {
      w = c.camera.width;
      hh = c.camera.height;
    } else if (i < static_cast<int>(p->in.dataset.cameras.size())) {
      w = p->in.dataset.cameras[i].width;
      hh = p->in.dataset.cameras[i].height;
    }
    h += std::string("<div class=\"card") + (c.calibrated ? "" : " uncal") + "\"><h3>" +
         CamName(i) + (c.calibrated ? "" : " &#8212; NOT CALIBRATED") + "</h3>";
    if (w <= 0 || hh <= 0) {
      h += "<p class=\"note\">image size unknown</p></div>\n";
      continue;
    }
    const double W = 320, s = W / w, H = hh * s;
    Svg svg(W, H);
    svg.Rect(0, 0, W, H, Svg::Attr("fill", "#f7f8fa"));
    const int gx = capture.grid_cols, gy = capture.grid_rows;
    std::vector<int> cnt(gx * gy, 0);
    Camera frame;
    frame.width = w;
    frame.height = hh;
    for (const auto& uv : obs[i]) ++cnt[CoverageCell(frame, uv, gx, gy)];
    const int maxc = *std::max_element(cnt.begin(), cnt.end());
    int covered = 0;
    for (int y = 0; y < gy; ++y) {
      for (int x = 0; x < gx; ++x) {
        const int n = cnt[y * gx + x];
        covered += n > 0;
        const double op = n == 0 ? 0.55 : 0.12 + 0.5 * std::log1p(n) / std::log1p(maxc);
        svg.Rect(x * W / gx, y * H / gy, W / gx, H / gy,
                 Svg::Attr("fill", n == 0 ? "#f6c9c4" : "#5cb85c") + Svg::Attr("fill-opacity", op) +
                     Svg::Attr("stroke", "#ffffff") + Svg::Attr("stroke-width", 0.6));
      }
    }
    const size_t step =
        std::max<size_t>(1, obs[i].size() / std::max(1, p->opt.max_points_per_camera));
    for (size_t k = 0; k < obs[i].size(); k += step)
      svg.Circle((obs[i][k].x() + 0.5) * s, (obs[i][k].y() + 0.5) * s, 1.1,
                 Svg::Attr("fill", "#1f3b73") + Svg::Attr("fill-opacity", 0.45));
    for (const auto& uv : chosen[i])
      svg.Circle((uv.x() + 0.5) * s, (uv.y() + 0.5) * s, 2.2,
                 Svg::Attr("fill", "none") + Svg::Attr("stroke", "#ff7f0e") +
                     Svg::Attr("stroke-width", 0.8) + Svg::Attr("stroke-opacity", 0.85));
    const size_t rstep =
        std::max<size_t>(1, res[i].size() / std::max(1, p->opt.max_residual_vectors));
    for (size_t k = 0; k < res[i].size(); k += rstep) {
      const ReportResidual& r = *res[i][k];
      const Eigen::Vector2d a = (r.uv + Eigen::Vector2d::Constant(0.5)) * s;
      const Eigen::Vector2d b = a + mag * s * r.residual;
      svg.Line(a.x(), a.y(), b.x(), b.y(),
               Svg::Attr("stroke", "#d62728") + Svg::Attr("stroke-width", 0.9) +
                   Svg::Attr("stroke-opacity", 0.8));
    }
    svg.Rect(0.5, 0.5, W - 1, H - 1,
             Svg::Attr("fill", "none") + Svg::Attr("stroke", c.calibrated ? "#667" : "#c62828") +
                 Svg::Attr("stroke-width", c.calibrated ? 1 : 3));
    h += svg.Str();
    std::vector<double> m;
    for (const auto* r : res[i]) m.push_back(r->residual.norm());
    h += "<p class=\"small\">" + std::to_string(w) + "&#215;" + std::to_string(hh) + " px; " +
         std::to_string(num_blobs[i]) + " blobs, " + std::to_string(obs[i].size()) +
         " of them wand markers in " + std::to_string(wand_views[i]) + " frames; coverage " +
         std::to_string(static_cast<int>(std::lround(100.0 * covered / (gx * gy)))) + "% of " +
         std::to_string(gx * gy) + " cells";
    if (!m.empty())
      h += "; residual RMS " + Fmt(Rms(m), 3) + " px (" + std::to_string(m.size()) + ")";
    if (!chosen_note[i].empty()) h += "; " + chosen_note[i];
    if (!c.calibrated) h += "<br><span class=\"bad\">" + Esc(c.reason) + "</span>";
    h += "</p></div>\n";
  }
  h += "</div></section>\n";
}

// ---- histograms ----

std::string HistogramSvg(const std::vector<double>& v, double lo, double hi, int bins,
                         const std::string& xlabel, const std::string& color,
                         const std::vector<std::pair<double, std::string>>& marks) {
  const double W = 560, H = 250, ml = 52, mr = 16, mt = 16, mb = 44;
  Svg svg(W, H);
  std::vector<int> cnt(bins, 0);
  int under = 0, over = 0;
  for (double x : v) {
    if (x < lo) {
      ++under;
      continue;
    }
    if (x > hi) {
      ++over;
      continue;
    }
    ++cnt[std::clamp(static_cast<int>((x - lo) / (hi - lo) * bins), 0, bins - 1)];
  }
  const int maxc = std::max(1, *std::max_element(cnt.begin(), cnt.end()));
  const double ystep = NiceCeil(maxc / 5.0), ymax = std::ceil(maxc / ystep) * ystep;
  const double pw = W - ml - mr, ph = H - mt - mb;
  auto X = [&](double x) { return ml + (x - lo) / (hi - lo) * pw; };
  auto Y = [&](double c) { return mt + ph - c / ymax * ph; };
  for (double c = 0; c <= ymax + 1e-9; c += ystep) {
    svg.Line(ml, Y(c), W - mr, Y(c), Svg::Attr("stroke", c == 0 ? "#889" : "#eceff3"));
    svg.Text(ml - 6, Y(c) + 3.5, TickLabel(c, ystep),
             Svg::Attr("font-size", 10) + Svg::Attr("fill", "#556"), "end");
  }
  for (int b = 0; b < bins; ++b) {
    if (!cnt[b]) continue;
    const double x0 = X(lo + (hi - lo) * b / bins), x1 = X(lo + (hi - lo) * (b + 1) / bins);
    svg.Rect(x0 + 0.5, Y(cnt[b]), std::max(0.5, x1 - x0 - 1), Y(0) - Y(cnt[b]),
             Svg::Attr("fill", color));
  }
  const double xstep = NiceCeil((hi - lo) / 8);
  for (double x = std::ceil(lo / xstep) * xstep; x <= hi + 1e-9 * xstep; x += xstep) {
    svg.Line(X(x), Y(0), X(x), Y(0) + 4, Svg::Attr("stroke", "#889"));
    svg.Text(X(x), Y(0) + 16, TickLabel(x, xstep),
             Svg::Attr("font-size", 10) + Svg::Attr("fill", "#556"), "middle");
  }
  svg.Text(ml + pw / 2, H - 6, xlabel, Svg::Attr("font-size", 11.5) + Svg::Attr("fill", "#334"),
           "middle");
  svg.Text(14, mt + ph / 2, "count",
           Svg::Attr("font-size", 11) + Svg::Attr("fill", "#334") +
               Svg::Attr("transform", "rotate(-90 14 " + SvgNum(mt + ph / 2) + ")"),
           "middle");
  int k = 0;
  for (const auto& m : marks) {
    if (m.first < lo || m.first > hi) continue;
    svg.Line(X(m.first), mt, X(m.first), Y(0),
             Svg::Attr("stroke", "#c62828") + Svg::Attr("stroke-width", 1.5) +
                 Svg::Attr("stroke-dasharray", "5 3"));
    svg.Text(X(m.first) + 4, mt + 12 + 13 * k++, m.second,
             Svg::Attr("font-size", 10.5) + Svg::Attr("fill", "#c62828"));
  }
  if (under || over)
    svg.Text(W - mr, mt + 10,
             (under ? std::to_string(under) + " below" : "") + (under && over ? ", " : "") +
                 (over ? std::to_string(over) + " beyond the axis" : ""),
             Svg::Attr("font-size", 10) + Svg::Attr("fill", "#777"), "end");
  return svg.Str();
}

void HistogramSection(Page* p) {
  std::string& h = p->html;
  h += "<section id=\"histograms\"><h2>Residuals and wand lengths</h2>\n";
  if (!p->has_rec) {
    p->Note(p->in.has_dataset ? "no residuals: no calibrated camera pair sees the wand."
                              : "no dataset folder given: no residual or wand-length histograms.");
    h += "</section>\n";
    return;
  }
  h += "<div class=\"row\">";
  std::vector<double> mags;
  for (const auto& r : p->rec.residuals) mags.push_back(r.residual.norm());
  if (!mags.empty()) {
    const double rms = Rms(mags), hi = NiceCeil(std::max(1e-6, Percentile(mags, 0.995)) * 1.05);
    h += "<div class=\"panel\"><h3>Reprojection residuals &#8214;p &#8722; p&#770;&#8214;</h3>" +
         HistogramSvg(mags, 0, hi, 40, "residual (px)", "#4e79a7",
                      {{rms, "RMS " + Fmt(rms, 3) + " px"}}) +
         "<p class=\"small\">" + std::to_string(mags.size()) + " marker observations; median " +
         Fmt(Percentile(mags, 0.5), 3) + " px, 95% " + Fmt(Percentile(mags, 0.95), 3) +
         " px, max " + Fmt(*std::max_element(mags.begin(), mags.end()), 3) + " px.</p></div>\n";
  }
  const auto& e = p->rec.wand_length_error;
  if (!e.empty()) {
    std::vector<double> mm;
    for (double x : e) mm.push_back(1000 * x);
    std::vector<double> a;
    for (double x : mm) a.push_back(std::fabs(x));
    const double lim = NiceCeil(std::max(1e-6, Percentile(a, 0.995)) * 1.05);
    const double rms = Rms(mm);
    double mean = std::accumulate(mm.begin(), mm.end(), 0.0) / mm.size();
    h += "<div class=\"panel\"><h3>Wand length error (reconstructed &#8722; true)</h3>" +
         HistogramSvg(mm, -lim, lim, 40, "length error (mm)", "#59a14f",
                      {{0, "0"}, {mean, "mean " + Fmt(mean, 3) + " mm"}}) +
         "<p class=\"small\">" + std::to_string(mm.size()) +
         " frames with the whole wand triangulated (true length " +
         Fmt(p->in.dataset.wand.Length() * 1000, 1) + " mm); RMS " + Fmt(rms, 3) + " mm" +
         (p->cal.wand_length_rms >= 0 ? " (calibration.yaml: &#949;<sub>d</sub> = " +
                                            Fmt(p->cal.wand_length_rms * 1000, 3) + " mm)"
                                      : "") +
         ". " + std::to_string(p->rec.wand_frames_tried - static_cast<int>(mm.size())) +
         " frame(s) left out: no subset of their points has the wand's shape within " +
         Fmt(p->opt.wand_gate * p->in.dataset.wand.Length() * 1000, 0) +
         " mm (blobs associated wrongly without labels).</p></div>\n";
  } else {
    h += "<div class=\"panel\">";
    p->Note("no frame with the whole wand triangulated: no wand-length histogram.");
    h += "</div>";
  }
  h += "</div></section>\n";
}

// ---- outliers ----

void OutlierSection(Page* p) {
  const auto& cal = p->cal;
  std::string& h = p->html;
  h += "<section id=\"outliers\"><h2>Rejected outliers</h2>\n";
  if (!cal.has_outliers) {
    p->Note("calibration.yaml lists no rejected outliers (key rejected_outliers).");
    h += "</section>\n";
    return;
  }
  if (cal.outliers.empty()) {
    h += "<p class=\"good\">None rejected.</p></section>\n";
    return;
  }
  std::vector<ReportOutlier> o = cal.outliers;
  std::sort(o.begin(), o.end(), [](const ReportOutlier& a, const ReportOutlier& b) {
    return a.frame < b.frame || (a.frame == b.frame && a.camera < b.camera);
  });
  std::map<int, int> per_cam;
  for (const auto& x : o) ++per_cam[x.camera];
  h += "<p>" + std::to_string(o.size()) + " observation(s) rejected. Per camera: ";
  std::string list;
  for (const auto& pc : per_cam)
    list += (list.empty() ? "" : ", ") + CamName(pc.first) + " " + std::to_string(pc.second);
  h += list + ".</p>\n";
  // Stretches: runs of rejections with gaps of at most 10 frames.
  struct Stretch {
    int64_t first, last;
    int count;
    std::set<int> cams;
  };
  std::vector<Stretch> st;
  for (const auto& x : o) {
    if (st.empty() || x.frame - st.back().last > 10) st.push_back({x.frame, x.frame, 0, {}});
    st.back().last = x.frame;
    ++st.back().count;
    st.back().cams.insert(x.camera);
  }
  std::sort(st.begin(), st.end(),
            [](const Stretch& a, const Stretch& b) { return a.count > b.count; });
  h += "<h3>Stretches of the wave (most rejections first)</h3><table class=\"data\"><tr><th>frames"
       "</th><th>rejections</th><th>cameras</th></tr>\n";
  for (size_t k = 0; k < st.size() && k < 20; ++k) {
    std::string cams;
    for (int c : st[k].cams) cams += (cams.empty() ? "" : ", ") + CamName(c);
    h += "<tr><td class=\"num\">" + std::to_string(st[k].first) +
         (st[k].last != st[k].first ? "&#8211;" + std::to_string(st[k].last) : "") +
         "</td><td class=\"num\">" + std::to_string(st[k].count) + "</td><td>" + cams +
         "</td></tr>\n";
  }
  h += "</table>\n";
  const size_t limit = 2000;
  h += "<details><summary>All rejections by frame and camera" +
       (o.size() > limit ? " (first " + std::to_string(limit) + ")" : std::string()) +
       "</summary><table class=\"data compact\"><tr><th>frame</th><th>camera</th></tr>\n";
  for (size_t k = 0; k < o.size() && k < limit; ++k)
    h += "<tr><td class=\"num\">" + std::to_string(o[k].frame) + "</td><td>" +
         CamName(o[k].camera) + "</td></tr>\n";
  h += "</table></details></section>\n";
}

// ---- noise sweep ----

void BenchSection(Page* p) {
  std::string& h = p->html;
  h += "<section id=\"sweep\"><h2>Noise sweep</h2>\n";
  // Values the paper states (issue 5 quotes them): Table II at sigma = 1 px
  // and its noise-free simulation.
  const std::string paper =
      "<p class=\"small\">The paper (Deng et al. 2020) reports, on its simulation, a reprojection "
      "error of 1.35 px at &#963; = 1.0 px (Table II) and 0.2158 px with a camera error of 0.31 mm "
      "when noise-free. Its &#949;<sub>r</sub> is per coordinate: the 2-D RMS over &#8730;2.</p>\n";
  if (p->in.bench_path.empty()) {
    h += "<p class=\"note\">no sweep yet: run <code>make bench</code> (it writes "
         "<code>build/bench/calibrate_noise.json</code>).</p>\n" +
         paper + "</section>\n";
    return;
  }
  Json j;
  JsonParser parser(p->in.bench_json);
  std::string sigma_key;
  const Json* sweep = parser.Parse(&j) ? FindSweep(j, &sigma_key) : nullptr;
  if (!sweep) {
    p->Note(p->in.bench_path + ": no sweep found (an array of objects with a sigma key).");
    h += paper + "</section>\n";
    return;
  }
  // Numeric columns, in the order of the first row.
  std::vector<std::string> cols;
  for (const auto& m : sweep->items[0].members)
    if (m.second.type == Json::kNumber && m.first != sigma_key) cols.push_back(m.first);
  std::vector<double> sig;
  std::vector<std::vector<double>> val(cols.size());
  for (const auto& row : sweep->items) {
    const Json* s = row.Get(sigma_key);
    if (!s || s->type != Json::kNumber) continue;
    sig.push_back(s->number);
    for (size_t c = 0; c < cols.size(); ++c) {
      const Json* x = row.Get(cols[c]);
      val[c].push_back(x && x->type == Json::kNumber ? x->number : NAN);
    }
  }
  h += "<p>From <code>" + Esc(p->in.bench_path) + "</code>.</p>\n";
  // Table.
  h += "<div class=\"scroll\"><table class=\"data\"><tr><th>" + Esc(sigma_key) + "</th>";
  for (const auto& c : cols) h += "<th>" + Esc(c) + "</th>";
  h += "</tr>\n";
  for (size_t r = 0; r < sig.size(); ++r) {
    h += "<tr><td class=\"num\">" + Fmt(sig[r], 3) + "</td>";
    for (size_t c = 0; c < cols.size(); ++c)
      h += "<td class=\"num\">" + Fmt(val[c][r], 4) + "</td>";
    h += "</tr>\n";
  }
  h += "</table></div>\n";
  // Charts: one per column group (px-like and the others), lines against sigma.
  auto chart = [&](const std::vector<size_t>& which, const std::string& ylabel) {
    if (which.empty() || sig.size() < 2) return std::string();
    const double W = 560, H = 280, ml = 56, mr = 150, mt = 16, mb = 40;
    Svg svg(W, H);
    double x0 = *std::min_element(sig.begin(), sig.end()),
           x1 = *std::max_element(sig.begin(), sig.end());
    double y1 = 0;
    for (size_t c : which)
      for (double y : val[c])
        if (std::isfinite(y)) y1 = std::max(y1, y);
    if (ylabel.find("px") != std::string::npos && x0 <= 1.0 && x1 >= 1.0) y1 = std::max(y1, 1.35);
    if (!(x1 > x0)) x1 = x0 + 1;
    const double ystep = NiceCeil(std::max(y1, 1e-9) / 5), ymax = std::ceil(y1 / ystep) * ystep;
    const double pw = W - ml - mr, ph = H - mt - mb;
    auto X = [&](double x) { return ml + (x - x0) / (x1 - x0) * pw; };
    auto Y = [&](double y) { return mt + ph - y / (ymax > 0 ? ymax : 1) * ph; };
    for (double y = 0; y <= ymax + 1e-12; y += ystep) {
      svg.Line(ml, Y(y), ml + pw, Y(y), Svg::Attr("stroke", y == 0 ? "#889" : "#eceff3"));
      svg.Text(ml - 6, Y(y) + 3.5, TickLabel(y, ystep),
               Svg::Attr("font-size", 10) + Svg::Attr("fill", "#556"), "end");
    }
    const double xstep = NiceCeil((x1 - x0) / 8);
    for (double x = std::ceil(x0 / xstep) * xstep; x <= x1 + 1e-9; x += xstep)
      svg.Text(X(x), Y(0) + 16, TickLabel(x, xstep),
               Svg::Attr("font-size", 10) + Svg::Attr("fill", "#556"), "middle");
    svg.Text(ml + pw / 2, H - 6, "pixel noise " + sigma_key, Svg::Attr("font-size", 11.5),
             "middle");
    svg.Text(ml, 11, ylabel, Svg::Attr("font-size", 11) + Svg::Attr("fill", "#334"));
    int k = 0;
    for (size_t c : which) {
      std::vector<Eigen::Vector2d> line;
      for (size_t r = 0; r < sig.size(); ++r)
        if (std::isfinite(val[c][r])) line.push_back({X(sig[r]), Y(val[c][r])});
      svg.Poly(line, false,
               Svg::Attr("fill", "none") + Svg::Attr("stroke", CamColor(k)) +
                   Svg::Attr("stroke-width", 2));
      for (const auto& q : line) svg.Circle(q.x(), q.y(), 3, Svg::Attr("fill", CamColor(k)));
      svg.Line(ml + pw + 12, mt + 10 + 16 * k, ml + pw + 30, mt + 10 + 16 * k,
               Svg::Attr("stroke", CamColor(k)) + Svg::Attr("stroke-width", 2));
      svg.Text(ml + pw + 34, mt + 14 + 16 * k, cols[c], Svg::Attr("font-size", 10));
      ++k;
    }
    if (ylabel.find("px") != std::string::npos && x0 <= 1.0 && x1 >= 1.0) {
      svg.Circle(
          X(1.0), Y(1.35), 5,
          Svg::Attr("fill", "none") + Svg::Attr("stroke", "#000") + Svg::Attr("stroke-width", 2));
      svg.Text(X(1.0) + 8, Y(1.35) - 6, "paper, Table II: 1.35", Svg::Attr("font-size", 10));
    }
    return "<div class=\"panel\">" + svg.Str() + "</div>";
  };
  std::vector<size_t> px, other;
  for (size_t c = 0; c < cols.size(); ++c) {
    const std::string& n = cols[c];
    if (n.find("paper") != std::string::npos && n.find("px") == std::string::npos &&
        n.find("reproj") == std::string::npos)
      other.push_back(c);
    else if (n.find("px") != std::string::npos || n.find("reproj") != std::string::npos)
      px.push_back(c);
    else if (n.find("mm") != std::string::npos || n.find("err") != std::string::npos ||
             n.find("center") != std::string::npos || n.find("centre") != std::string::npos ||
             n.find("length") != std::string::npos)
      other.push_back(c);
  }
  h += "<div class=\"row\">" + chart(px, "reprojection (px)") + chart(other, "reconstruction") +
       "</div>\n" + paper + "</section>\n";
}

const char* kCss = R"CSS(
:root { color-scheme: light; }
body { font-family: "DejaVu Sans", "Liberation Sans", Arial, Helvetica, sans-serif; margin: 0;
  background: #f3f5f8; color: #1b2a41; font-size: 14px; line-height: 1.45; }
header { background: #1b2a41; color: #fff; padding: 16px 28px; }
header h1 { margin: 0; font-size: 22px; }
header p { margin: 4px 0 0; color: #c9d3e0; font-size: 12.5px; }
nav { padding: 8px 28px; background: #e4e9f0; font-size: 13px; }
nav a { margin-right: 14px; color: #1f4e9c; text-decoration: none; }
main { padding: 8px 28px 40px; max-width: 1240px; }
section { background: #fff; border-radius: 8px; padding: 12px 20px 16px; margin: 16px 0;
  box-shadow: 0 1px 3px rgba(0,0,0,.08); }
h2 { font-size: 18px; margin: 4px 0 10px; border-bottom: 2px solid #e4e9f0; padding-bottom: 4px; }
h3 { font-size: 14px; margin: 8px 0 6px; }
.row { display: flex; flex-wrap: wrap; gap: 16px; align-items: flex-start; }
.panel { flex: 1 1 540px; min-width: 0; }
svg.fig { max-width: 100%; height: auto; display: block; }
.cards { display: flex; flex-wrap: wrap; gap: 14px; }
.card { width: 340px; border: 1px solid #dde3ea; border-radius: 6px; padding: 8px 10px; background: #fff; }
.card h3 { margin: 0 0 6px; }
.card.uncal { border: 2px solid #c62828; background: #fff6f6; }
table { border-collapse: collapse; }
table.kv th { text-align: left; padding: 3px 14px 3px 0; color: #556; font-weight: normal; }
table.kv td { padding: 3px 0; }
table.data th, table.data td { border: 1px solid #dde3ea; padding: 4px 8px; }
table.data th { background: #eef2f7; font-size: 12.5px; }
table.data tr.uncal td { background: #fde8e8; }
table.data tr.worst td { background: #fff4d6; }
.verdict { padding: 8px 14px; margin: 4px 0 12px; border-radius: 4px; font-size: 15px; }
.verdict.good { background: #e6f4ea; border-left: 6px solid #2e7d32; }
.verdict.usable { background: #fff8e1; border-left: 6px solid #f0a020; }
.verdict.poor { background: #fde8e8; border-left: 6px solid #c62828; }
.verdict ol { margin: 6px 0 2px; font-size: 13.5px; }
table.compact td { padding: 1px 8px; }
table.matrix th, table.matrix td { border: 1px solid #dde3ea; padding: 2px 5px; font-size: 11.5px;
  text-align: right; font-variant-numeric: tabular-nums; }
table.matrix th { background: #eef2f7; }
td.inf { background: #f3d1d1; color: #a11; font-weight: bold; text-align: center; }
td.skip { background: #eceef1; color: #667; font-style: italic; text-align: center; }
td.diag { background: #f0f0f0; color: #aaa; text-align: center; }
td.tree { font-weight: bold; outline: 2px solid #1f4e9c; outline-offset: -2px; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td.hot { background: #ffd8b0; font-weight: bold; }
td.reason { max-width: 220px; font-size: 12px; }
td.nowrap { white-space: nowrap; }
table.cams { font-size: 13px; }
table.cams th { font-size: 12px; }
.good { color: #2e7d32; }
.bad { color: #c62828; font-weight: bold; }
.muted { color: #889; }
.note { color: #6b5b00; background: #fff9e0; border-left: 4px solid #e0c050; padding: 4px 10px; margin: 6px 0; }
.alert { background: #fde8e8; border-left: 5px solid #c62828; padding: 6px 12px; margin: 8px 0; }
.alert ul { margin: 4px 0; }
.tag { display: inline-block; padding: 0 6px; border-radius: 8px; font-size: 11.5px; }
.tag.bad { background: #c62828; color: #fff; }
.tag.warn { background: #f0a020; color: #fff; }
.small { font-size: 12px; color: #445; }
.scroll { overflow-x: auto; }
details.notes { margin: 8px 0; font-size: 12.5px; }
code { background: #eef2f7; padding: 0 4px; border-radius: 3px; }
)CSS";

}  // namespace

bool DatasetMatchesCalibration(const ReportCalibration& calib, const Dataset& dataset,
                               const std::string& dataset_dir, const std::string& calib_path,
                               std::string* why) {
  const int m = static_cast<int>(dataset.cameras.size());
  if (m != calib.num_cameras) {
    if (why)
      *why = dataset_dir + ": " + std::to_string(m) + " cameras, " + calib_path + " has " +
             std::to_string(calib.num_cameras) + ": a dataset of another network";
    return false;
  }
  for (int i = 0; i < m; ++i) {
    const ReportCamera& c = calib.cameras[i];
    const Camera& d = dataset.cameras[i];
    if (c.has_intrinsics && (c.camera.width != d.width || c.camera.height != d.height)) {
      if (why)
        *why = dataset_dir + ": " + CamName(i) + " is " + std::to_string(d.width) + "x" +
               std::to_string(d.height) + ", " + calib_path + " says " +
               std::to_string(c.camera.width) + "x" + std::to_string(c.camera.height) +
               ": a dataset of another network";
      return false;
    }
  }
  return true;
}

namespace {

// "vsncal report: <stage> (<seconds> s)" on stderr after each stage, when on.
class Progress {
 public:
  explicit Progress(bool on) : on_(on), last_(std::chrono::steady_clock::now()) {}
  void Done(const std::string& stage) {
    const auto now = std::chrono::steady_clock::now();
    if (on_)
      std::fprintf(stderr, "vsncal report: %s (%.2f s)\n", stage.c_str(),
                   std::chrono::duration<double>(now - last_).count());
    last_ = now;
  }
  void Restart() { last_ = std::chrono::steady_clock::now(); }

 private:
  bool on_;
  std::chrono::steady_clock::time_point last_;
};

}  // namespace

std::string RenderReportHtml(const ReportInputs& in, const ReportOptions& opt) {
  Progress progress(opt.progress);
  Page p(in, opt);
  PrepareTruth(&p);
  if (in.has_dataset) {
    p.rec = ReconstructForReport(in.calibration, in.dataset, opt);
    p.has_rec = !p.rec.residuals.empty();
    progress.Done("re-triangulated " + std::to_string(p.rec.points.size()) + " wand markers in " +
                  std::to_string(p.rec.frames_with_points) + " frames");
  }
  const std::string title = opt.title.empty() ? "vsncal calibration report" : opt.title;
  char when[64] = "";
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  if (gmtime_r(&now, &tm)) std::strftime(when, sizeof when, "%Y-%m-%d %H:%M UTC", &tm);
  std::string& h = p.html;
  h += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
       "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>" +
       Esc(title) + "</title>\n<style>" + kCss + "</style>\n</head>\n<body>\n<header><h1>" +
       Esc(title) + "</h1><p>" + Esc(in.calibration_path) + " &#183; " +
       std::to_string(in.calibration.num_cameras) + " cameras &#183; generated " + when +
       " by vsncal report</p></header>\n"
       "<nav><a href=\"#summary\">summary</a><a href=\"#graph\">vision graph</a>"
       "<a href=\"#layout\">layout</a><a href=\"#cameras\">cameras</a><a href=\"#images\">images"
       "</a><a href=\"#histograms\">histograms</a><a href=\"#outliers\">outliers</a>" +
       std::string(opt.developer ? "<a href=\"#sweep\">noise sweep</a>" : "") + "</nav>\n<main>\n";
  Summary(&p);
  progress.Done("summary: verdict " + (p.cal.verdict.empty() ? "poor" : p.cal.verdict));
  VisionGraphSection(&p);
  progress.Done("vision graph");
  LayoutSection(&p);
  progress.Done("camera layout");
  CameraTable(&p);
  progress.Done("camera table");
  CameraImages(&p);
  progress.Done("camera images (" + std::to_string(in.calibration.num_cameras) + ")");
  HistogramSection(&p);
  progress.Done("histograms");
  OutlierSection(&p);
  progress.Done("outliers");
  if (opt.developer) {
    BenchSection(&p);
    progress.Done("noise sweep");
  }
  h += "</main>\n</body>\n</html>\n";
  return h;
}

namespace {

std::string FindBenchJson() {
  const std::string dir = "build/bench";
  if (FileExists(dir + "/calibrate_noise.json")) return dir + "/calibrate_noise.json";
  std::vector<std::string> found;
  if (DIR* d = opendir(dir.c_str())) {
    while (const dirent* e = readdir(d)) {
      const std::string n = e->d_name;
      if (n.size() > 5 && n.compare(n.size() - 5, 5, ".json") == 0 &&
          n.find("noise") != std::string::npos)
        found.push_back(dir + "/" + n);
    }
    closedir(d);
  }
  std::sort(found.begin(), found.end());
  return found.empty() ? "" : found[0];
}

}  // namespace

bool WriteReport(const std::string& calibration_yaml, const std::string& dataset_dir,
                 const std::string& out_html, std::string* error, const ReportOptions& options) {
  Progress progress(options.progress);
  ReportInputs in;
  in.calibration_path = calibration_yaml;
  if (!ReadCalibrationForReport(calibration_yaml, &in.calibration, error)) return false;
  progress.Done("read " + calibration_yaml);
  if (!dataset_dir.empty()) {
    in.dataset_dir = dataset_dir;
    std::string why;
    if (ReadDataset(dataset_dir, &in.dataset, &why)) {
      if (!DatasetMatchesCalibration(in.calibration, in.dataset, dataset_dir, calibration_yaml,
                                     error))
        return false;
      in.has_dataset = true;
      ReadTruthForReport(dataset_dir + "/truth", in.calibration.num_cameras, &in.truth, &in.notes);
      progress.Done("read " + dataset_dir + " (" + std::to_string(in.dataset.blobs.size()) +
                    " blobs)");
    } else {
      in.notes.push_back("dataset not used: " + why);
    }
  }
  if (options.developer)
    in.bench_path = options.bench_json.empty() ? FindBenchJson() : options.bench_json;
  if (!in.bench_path.empty()) {
    std::string why;
    if (!ReadWholeFile(in.bench_path, &in.bench_json, &why)) {
      in.notes.push_back("noise sweep not shown: " + why);
      in.bench_path.clear();
    }
  }
  const std::string html = RenderReportHtml(in, options);
  progress.Restart();
  if (!AtomicWriteFile(out_html, html, error)) return false;
  progress.Done("wrote " + out_html + " (" + std::to_string(html.size() / 1024) + " kB)");
  return true;
}

}  // namespace vsn
