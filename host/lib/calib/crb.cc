#include "host/lib/calib/crb.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <optional>
#include <sstream>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <opencv2/core.hpp>

#include <ceres/manifold.h>
#include <ceres/sphere_manifold.h>

#include "host/lib/estimators/cost_functions.h"
#include "host/lib/optim/bundle.h"
#include "host/lib/util/io_util.h"
#include "host/lib/util/yaml_util.h"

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
  cv::FileStorage fs;
  if (!OpenStorageFile(cam_path, &fs, error)) return false;
  try {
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
    if (error) *error = StorageError(e, cam_path);
    return false;
  }
  if (FileExists(dir + "/cameras/cam0.yaml") &&
      !ReadCameraFolder(dir + "/cameras", &t.cameras, error))
    return false;
  if (FileExists(dir + "/points.csv") &&
      !ForEachCsvRow(dir + "/points.csv", 4, error, [&](const std::vector<double>& v) {
        t.point_ids.push_back(static_cast<int64_t>(v[0]));
        t.points.emplace_back(v[1], v[2], v[3]);
      }))
    return false;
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
          if (v.size() >= 7)
            t.labelled_true.push_back({static_cast<int64_t>(v[0]), static_cast<int>(v[1]),
                                       static_cast<int>(v[2]), Eigen::Vector2d(v[5], v[6])});
        }))
      return false;
  }
  *truth = std::move(t);
  return true;
}

std::vector<int> FreeIntrinsics::Indices(CameraModelId model) const {
  return VisitCameraModel(model, [&](auto m) {
    using Model = decltype(m);
    std::vector<int> out;
    for (int i = 0; i < Model::kNumParams; ++i) {
      const bool is_focal = i == Model::kFx || i == Model::kFy;
      const bool is_center = i == Model::kCx || i == Model::kCy;
      if (all || (focal && is_focal) || (center && is_center)) out.push_back(i);
    }
    return out;
  });
}

bool ParseFreeIntrinsics(const std::string& text, FreeIntrinsics* free) {
  FreeIntrinsics f;
  std::stringstream ss(text);
  std::string item;
  bool any = false;
  while (std::getline(ss, item, ',')) {
    if (item == "focal") {
      f.focal = true;
    } else if (item == "center") {
      f.center = true;
    } else if (item == "all") {
      f.all = true;
    } else if (item != "none") {
      return false;
    }
    any = true;
  }
  if (!any) return false;
  *free = f;
  return true;
}

std::vector<MarkerObservation> SelectCrbObservations(const std::vector<MarkerObservation>& labelled,
                                                     int num_markers, CrbFrames frames) {
  // Each (frame, camera)'s markers.
  std::map<std::pair<int64_t, int>, int> count;
  for (const auto& o : labelled) ++count[{o.frame, o.camera}];
  std::map<int64_t, int> full_cams, cams, obs;
  for (const auto& [key, n] : count) {
    if (n == num_markers) ++full_cams[key.first];
    ++cams[key.first];
    obs[key.first] += n;
  }
  std::vector<MarkerObservation> out;
  for (const auto& o : labelled) {
    const bool keep = frames == CrbFrames::kFull ? full_cams[o.frame] >= 2
                                                 : cams[o.frame] >= 2 && 2 * obs[o.frame] > 5;
    if (keep) out.push_back(o);
  }
  return out;
}

std::vector<MarkerObservation> EstimatorObservations(const std::vector<MarkerObservation>& labelled,
                                                     int num_markers) {
  return SelectCrbObservations(labelled, num_markers, CrbFrames::kFull);
}

namespace {

// One observation's 2 x (structure) and 2 x (camera-side) Jacobian rows.
struct ObsJacobian {
  int camera = 0;
  Eigen::Matrix<double, 2, Eigen::Dynamic> structure;   // 2 x 5 (wand frame) or 2 x 3 (point)
  Eigen::Matrix<double, 2, 6> pose;                     // [dq (Ceres's tangent, w / 2), dt]
  Eigen::Matrix<double, 2, Eigen::Dynamic> intrinsics;  // 2 x (the model's parameters)
};

// The information of one structure block (a wand frame or a point) on the
// camera-side parameters, the block marginalised:
//   S += Jc^T Jc - Jc^T Js (Js^T Js)^+ Js^T Jc.
// `pose_index`/`intr_index`: each camera's first column in S (-1: fixed);
// `free_idx`: each camera's free intrinsic indices.
void AddBlockInformation(const std::vector<ObsJacobian>& rows, const std::vector<int>& pose_index,
                         const std::vector<int>& intr_index,
                         const std::vector<std::vector<int>>& free_idx, Eigen::MatrixXd* S) {
  const int ns = static_cast<int>(rows.front().structure.cols());
  const int nr = 2 * static_cast<int>(rows.size());
  std::vector<int> cols;  // global column of each local column
  std::vector<std::vector<int>> local(rows.size());
  std::map<int, int> local_of;
  auto col = [&](int global) {
    auto it = local_of.find(global);
    if (it != local_of.end()) return it->second;
    const int l = static_cast<int>(cols.size());
    local_of[global] = l;
    cols.push_back(global);
    return l;
  };
  for (size_t r = 0; r < rows.size(); ++r) {
    const int c = rows[r].camera;
    if (pose_index[c] >= 0)
      for (int k = 0; k < 6; ++k) local[r].push_back(col(pose_index[c] + k));
    if (intr_index[c] >= 0)
      for (size_t k = 0; k < free_idx[c].size(); ++k)
        local[r].push_back(col(intr_index[c] + static_cast<int>(k)));
  }
  if (cols.empty()) return;
  Eigen::MatrixXd Js(nr, ns), Jc = Eigen::MatrixXd::Zero(nr, static_cast<int>(cols.size()));
  for (size_t r = 0; r < rows.size(); ++r) {
    const ObsJacobian& o = rows[r];
    const int row = 2 * static_cast<int>(r);
    Js.middleRows(row, 2) = o.structure;
    int k = 0;
    if (pose_index[o.camera] >= 0)
      for (int j = 0; j < 6; ++j) Jc.block(row, local[r][k++], 2, 1) = o.pose.col(j);
    if (intr_index[o.camera] >= 0)
      for (int i : free_idx[o.camera]) Jc.block(row, local[r][k++], 2, 1) = o.intrinsics.col(i);
  }
  // (Js^T Js)^+ by eigen-decomposition: a direction of the block that no
  // observation constrains carries no information on the cameras either.
  const Eigen::MatrixXd Hss = Js.transpose() * Js;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Hss);
  const Eigen::VectorXd& ev = eig.eigenvalues();
  const double tol = 1e-12 * std::max(1.0, ev.maxCoeff());
  Eigen::VectorXd inv(ns);
  for (int i = 0; i < ns; ++i) inv[i] = ev[i] > tol ? 1.0 / ev[i] : 0.0;
  const Eigen::MatrixXd Hss_pinv =
      eig.eigenvectors() * inv.asDiagonal() * eig.eigenvectors().transpose();
  const Eigen::MatrixXd Hcs = Jc.transpose() * Js;
  const Eigen::MatrixXd Sl = Jc.transpose() * Jc - Hcs * Hss_pinv * Hcs.transpose();
  for (size_t a = 0; a < cols.size(); ++a)
    for (size_t b = 0; b < cols.size(); ++b) (*S)(cols[a], cols[b]) += Sl(a, b);
}

// Evaluates a cost functor of cost_functions.h (parameter blocks: intrinsics,
// q, t, then the structure blocks) and fills the observation's Jacobian;
// `structure_plus` maps each structure block's ambient Jacobian to its tangent.
bool EvaluateObservation(ceres::CostFunction* cost, const std::vector<const double*>& params,
                         const std::vector<int>& structure_sizes,
                         const std::vector<Eigen::MatrixXd>& structure_plus, int np,
                         const double* q, ObsJacobian* out) {
  std::vector<Eigen::Matrix<double, 2, Eigen::Dynamic, Eigen::RowMajor>> J;
  J.emplace_back(2, np);
  J.emplace_back(2, 4);
  J.emplace_back(2, 3);
  for (int n : structure_sizes) J.emplace_back(2, n);
  std::vector<double*> jac;
  for (auto& m : J) jac.push_back(m.data());
  double res[2];
  if (!cost->Evaluate(params.data(), res, jac.data())) return false;
  ceres::QuaternionManifold qm;
  Eigen::Matrix<double, 4, 3, Eigen::RowMajor> qplus;
  qm.PlusJacobian(q, qplus.data());
  out->intrinsics = J[0];
  out->pose.leftCols<3>() = J[1] * qplus;
  out->pose.rightCols<3>() = J[2];
  int total = 0;
  for (const auto& P : structure_plus) total += static_cast<int>(P.cols());
  out->structure.resize(2, total);
  int at = 0;
  for (size_t b = 0; b < structure_plus.size(); ++b) {
    const int n = static_cast<int>(structure_plus[b].cols());
    out->structure.middleCols(at, n) = J[3 + b] * structure_plus[b];
    at += n;
  }
  return out->pose.allFinite() && out->structure.allFinite() && out->intrinsics.allFinite();
}

// The noise-free pixel of a point (reference frame) in a camera.
std::optional<Eigen::Vector2d> Predicted(const Camera& cam, const PoseBlock& pose,
                                         const Eigen::Vector3d& x) {
  Eigen::Vector2d uv;
  if (!cam.ImgFromCam(pose.ToRigid() * x, &uv)) return std::nullopt;
  return uv;
}

}  // namespace

bool ComputeCrb(const CrbProblem& pb, const CrbOptions& options, CrbResult* result,
                std::string* error) {
  const int m = static_cast<int>(pb.cameras.size());
  const int ref = options.reference;
  if (ref < 0 || ref >= m || static_cast<int>(pb.cam_from_world.size()) != m) {
    if (error) *error = "crb: cameras and truth poses disagree (or a bad reference camera)";
    return false;
  }
  if (pb.frames.size() != pb.markers.size()) {
    if (error) *error = "crb: one marker list per frame needed";
    return false;
  }
  if (pb.point_ids.size() != pb.points.size()) {
    if (error) *error = "crb: one position per point id needed";
    return false;
  }
  // Poses in the reference camera's frame; blocks as the functors take them.
  const Rigid3d world_from_ref = pb.cam_from_world[ref].Inverse();
  const Rigid3d ref_from_world = pb.cam_from_world[ref];
  std::vector<PoseBlock> pose;
  for (int c = 0; c < m; ++c) pose.emplace_back(pb.cam_from_world[c] * world_from_ref);
  // Camera-side columns: 6 per non-reference camera, then the free intrinsics.
  std::vector<int> pose_index(m, -1), intr_index(m, -1);
  std::vector<std::vector<int>> free_idx(m);
  int dim = 0;
  for (int c = 0; c < m; ++c)
    if (c != ref) {
      pose_index[c] = dim;
      dim += 6;
    }
  for (int c = 0; c < m; ++c) {
    free_idx[c] = options.intrinsics.Indices(pb.cameras[c].model);
    if (!free_idx[c].empty()) {
      intr_index[c] = dim;
      dim += static_cast<int>(free_idx[c].size());
    }
  }
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(dim, dim);
  int n = 0, nf = 0, npoints = 0, structure_params = 0;
  const std::vector<double> offsets = pb.wand.Offsets();
  ceres::SphereManifold<3> sphere;

  // Wand frames: the observations of each frame.
  std::map<int64_t, std::vector<const MarkerObservation*>> by_frame;
  for (const MarkerObservation& o : pb.obs)
    if (o.camera >= 0 && o.camera < m && o.marker >= 0 &&
        o.marker < static_cast<int>(offsets.size()))
      by_frame[o.frame].push_back(&o);
  for (size_t i = 0; i < pb.frames.size(); ++i) {
    auto it = by_frame.find(pb.frames[i]);
    if (it == by_frame.end() || pb.markers[i].size() < 2) continue;
    const Eigen::Vector3d a = ref_from_world * pb.markers[i].front();
    const Eigen::Vector3d b = ref_from_world * pb.markers[i].back();
    double point[3] = {a.x(), a.y(), a.z()};
    const Eigen::Vector3d d = (b - a).normalized();
    double dir[3] = {d.x(), d.y(), d.z()};
    Eigen::Matrix<double, 3, 2, Eigen::RowMajor> dplus;
    sphere.PlusJacobian(dir, dplus.data());
    const std::vector<Eigen::MatrixXd> plus = {Eigen::MatrixXd::Identity(3, 3),
                                               Eigen::MatrixXd(dplus)};
    std::vector<ObsJacobian> rows;
    std::map<int, int> cams;
    for (const MarkerObservation* o : it->second) {
      const int c = o->camera;
      const Camera& cam = pb.cameras[c];
      const Eigen::Vector3d x = a + offsets[o->marker] * d;
      const auto uv = Predicted(cam, pose[c], x);
      if (!uv) continue;
      std::unique_ptr<ceres::CostFunction> cost(VisitCameraModel(cam.model, [&](auto model) {
        using Model = decltype(model);
        return WandMarkerReprojection<Model>::Create(*uv, offsets[o->marker]);
      }));
      ObsJacobian row;
      row.camera = c;
      if (!EvaluateObservation(cost.get(), {cam.params.data(), pose[c].q, pose[c].t, point, dir},
                               {3, 3}, plus, static_cast<int>(cam.params.size()), pose[c].q, &row))
        continue;
      rows.push_back(row);
      ++cams[c];
    }
    if (cams.size() < 2 || 2 * rows.size() <= 5) continue;
    AddBlockInformation(rows, pose_index, intr_index, free_idx, &S);
    n += 2 * static_cast<int>(rows.size());
    structure_params += 5;
    ++nf;
  }

  // Unpaired points.
  std::map<int64_t, int> point_of;
  for (size_t i = 0; i < pb.point_ids.size(); ++i) point_of[pb.point_ids[i]] = static_cast<int>(i);
  std::map<int64_t, std::vector<int>> by_point;  // id -> cameras
  for (const UnpairedObservation& o : pb.point_obs)
    if (o.camera >= 0 && o.camera < m && point_of.count(o.point))
      by_point[o.point].push_back(o.camera);
  for (const auto& [id, cams] : by_point) {
    const Eigen::Vector3d x = ref_from_world * pb.points[point_of[id]];
    double point[3] = {x.x(), x.y(), x.z()};
    const std::vector<Eigen::MatrixXd> plus = {Eigen::MatrixXd::Identity(3, 3)};
    std::vector<ObsJacobian> rows;
    for (int c : cams) {
      const Camera& cam = pb.cameras[c];
      const auto uv = Predicted(cam, pose[c], x);
      if (!uv) continue;
      std::unique_ptr<ceres::CostFunction> cost(VisitCameraModel(cam.model, [&](auto model) {
        using Model = decltype(model);
        return PointReprojection<Model>::Create(*uv);
      }));
      ObsJacobian row;
      row.camera = c;
      if (!EvaluateObservation(cost.get(), {cam.params.data(), pose[c].q, pose[c].t, point}, {3},
                               plus, static_cast<int>(cam.params.size()), pose[c].q, &row))
        continue;
      rows.push_back(row);
    }
    if (rows.size() < 2) continue;
    AddBlockInformation(rows, pose_index, intr_index, free_idx, &S);
    n += 2 * static_cast<int>(rows.size());
    structure_params += 3;
    ++npoints;
  }

  result->num_residuals = n;
  result->num_parameters = dim + structure_params;
  result->num_frames = nf;
  result->num_points = npoints;
  result->center_cov_ref.assign(m, Eigen::Matrix3d::Zero());
  result->center_rms.assign(m, 0.0);
  result->pose_cov.assign(m, Eigen::Matrix<double, 6, 6>::Zero());
  result->intrinsic_index = free_idx;
  result->intrinsic_cov.assign(m, Eigen::MatrixXd());
  if (dim == 0) return true;
  // Jacobi-scaled (the columns mix radians, metres and pixels), then
  // Cholesky; a tiny pivot means a direction the observations do not fix.
  const Eigen::VectorXd d = S.diagonal();
  const bool positive = (d.array() > 0).all();
  const Eigen::VectorXd scale =
      positive ? Eigen::VectorXd(d.cwiseSqrt().cwiseInverse()) : Eigen::VectorXd::Ones(dim);
  const Eigen::MatrixXd Ss = scale.asDiagonal() * S * scale.asDiagonal();
  Eigen::LLT<Eigen::MatrixXd> llt(Ss);
  if (!positive || llt.info() != Eigen::Success ||
      !(Eigen::MatrixXd(llt.matrixL()).diagonal().array().square().minCoeff() > 1e-12)) {
    if (error)
      *error =
          "crb: the information matrix is singular (a camera or an intrinsic parameter is "
          "not constrained by the observations)";
    return false;
  }
  const double s2 = options.sigma * options.sigma;
  const Eigen::MatrixXd cov =
      s2 * scale.asDiagonal() * llt.solve(Eigen::MatrixXd::Identity(dim, dim)) * scale.asDiagonal();
  ceres::QuaternionManifold qm;
  for (int c = 0; c < m; ++c) {
    if (intr_index[c] >= 0) {
      const int k = static_cast<int>(free_idx[c].size());
      result->intrinsic_cov[c] = cov.block(intr_index[c], intr_index[c], k, k);
    }
    if (pose_index[c] < 0) continue;
    const Eigen::Matrix<double, 6, 6> P = cov.block<6, 6>(pose_index[c], pose_index[c]);
    result->pose_cov[c] = PoseCovFromCeresTangent(P);
    // d(centre)/d(Ceres's tangent) by central differences through the manifold.
    Eigen::Matrix<double, 3, 6> Jc;
    const double h = 1e-7;
    for (int k = 0; k < 6; ++k) {
      Eigen::Vector3d cpm[2];
      for (int sgn = 0; sgn < 2; ++sgn) {
        const double step = sgn == 0 ? h : -h;
        double delta[3] = {0, 0, 0};
        double qn[4];
        Eigen::Vector3d tn(pose[c].t[0], pose[c].t[1], pose[c].t[2]);
        if (k < 3)
          delta[k] = step;
        else
          tn[k - 3] += step;
        qm.Plus(pose[c].q, delta, qn);
        cpm[sgn] = Rigid3d(Eigen::Quaterniond(qn[0], qn[1], qn[2], qn[3]), tn).Center();
      }
      Jc.col(k) = (cpm[0] - cpm[1]) / (2 * h);
    }
    result->center_cov_ref[c] = Jc * P * Jc.transpose();
    result->center_rms[c] = std::sqrt(result->center_cov_ref[c].trace());
  }
  return true;
}

bool ComputeCrb(const std::vector<Camera>& cameras, const std::vector<Rigid3d>& cam_from_world,
                int reference, const WandSpec& wand, const std::vector<int64_t>& frames,
                const std::vector<std::vector<Eigen::Vector3d>>& markers,
                const std::vector<MarkerObservation>& obs, double sigma, CrbResult* result,
                std::string* error) {
  CrbProblem pb;
  pb.cameras = cameras;
  pb.cam_from_world = cam_from_world;
  pb.wand = wand;
  pb.frames = frames;
  pb.markers = markers;
  pb.obs = obs;
  CrbOptions options;
  options.sigma = sigma;
  options.reference = reference;
  return ComputeCrb(pb, options, result, error);
}

}  // namespace vsn
