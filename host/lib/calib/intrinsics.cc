#include "host/lib/calib/intrinsics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include <ceres/ceres.h>
#include <ceres/covariance.h>
#include <ceres/manifold.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <Eigen/Geometry>

#include "host/lib/util/io_util.h"

namespace vsn {

std::vector<Eigen::Vector3d> BoardPoints(const BoardSpec& board) {
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(board.NumCorners());
  for (int j = 0; j < board.rows; ++j)
    for (int i = 0; i < board.cols; ++i) pts.emplace_back(i * board.square, j * board.square, 0.0);
  return pts;
}

bool ParseBoardSize(const std::string& text, BoardSpec* board, std::string* error) {
  int cols = 0, rows = 0, used = 0;
  char x = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%n", &cols, &x, &rows, &used) != 3 ||
      used != static_cast<int>(text.size()) || (x != 'x' && x != 'X') || cols < 2 || rows < 2 ||
      cols > 1000 || rows > 1000) {
    if (error)
      *error = "board size '" + text + "' must be COLSxROWS inner corners, each >= 2 (e.g. 9x6)";
    return false;
  }
  board->cols = cols;
  board->rows = rows;
  return true;
}

bool LoadGrayImage(const std::string& path, cv::Mat* gray, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = path + ": " + why;
    return false;
  };
  if (!FileExists(path)) return fail("no such file");
  cv::Mat img;
  try {
    img = cv::imread(path, cv::IMREAD_GRAYSCALE | cv::IMREAD_ANYDEPTH);
  } catch (const cv::Exception& e) {
    return fail(std::string("cannot decode image: ") + e.what());
  }
  if (img.empty()) return fail("cannot read as an image (PGM, PNG or JPEG expected)");
  if (img.depth() == CV_8U) {
    *gray = img;
  } else {
    // 16-bit frames (e.g. 10-bit sensor data in 16-bit PGM): stretch to 8 bits.
    cv::normalize(img, *gray, 0, 255, cv::NORM_MINMAX, CV_8U);
  }
  return true;
}

bool DetectBoardCorners(const cv::Mat& gray, const BoardSpec& board,
                        std::vector<Eigen::Vector2d>* corners) {
  const cv::Size pattern(board.cols, board.rows);
  std::vector<cv::Point2f> found;
  bool ok = false;
  try {
    // The sector-based detector, then its exhaustive search. (The classic
    // findChessboardCorners is not used: on an image without the board it
    // takes 10-25 s per 640x480 image here, against 0.2-0.7 s.)
    ok = cv::findChessboardCornersSB(gray, pattern, found, cv::CALIB_CB_NORMALIZE_IMAGE);
    if (!ok) {
      found.clear();
      ok = cv::findChessboardCornersSB(gray, pattern, found,
                                       cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_EXHAUSTIVE);
    }
    if (ok && static_cast<int>(found.size()) == board.NumCorners()) {
      // Refined by cornerSubPix: on rendered boards with
      // known corners, findChessboardCornersSB alone is off by ~0.2 px RMS,
      // after cornerSubPix ~0.05 px. A small window (half-size 3..5 px) keeps
      // curved (distorted) edges from biasing it.
      double spacing = 1e9;
      for (int j = 0; j < board.rows; ++j)
        for (int i = 0; i + 1 < board.cols; ++i)
          spacing = std::min(spacing,
                             cv::norm(found[j * board.cols + i] - found[j * board.cols + i + 1]));
      const int win = std::clamp(static_cast<int>(std::lround(spacing * 0.2)), 3, 5);
      std::vector<cv::Point2f> refined = found;
      cv::cornerSubPix(
          gray, refined, cv::Size(win, win), cv::Size(-1, -1),
          cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4));
      for (size_t k = 0; k < found.size(); ++k)
        if (cv::norm(refined[k] - found[k]) < 2.0) found[k] = refined[k];
    }
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (!ok || static_cast<int>(found.size()) != board.NumCorners()) return false;
  corners->clear();
  for (const auto& p : found) corners->emplace_back(p.x, p.y);
  return true;
}

double ViewRms(const Camera& camera, const std::vector<Eigen::Vector3d>& board_points,
               const std::vector<Eigen::Vector2d>& corners, const Rigid3d& cam_from_board) {
  double sum = 0;
  for (size_t k = 0; k < corners.size(); ++k) {
    Eigen::Vector2d uv;
    double d2 = 1e6;
    if (camera.ImgFromCam(cam_from_board * board_points[k], &uv))
      d2 = (uv - corners[k]).squaredNorm();
    sum += std::min(d2, 1e6);
  }
  return corners.empty() ? 0.0 : std::sqrt(sum / corners.size());
}

namespace {

// A view's pose in the refinement's blocks: q (w, x, y, z), t.
struct ViewPose {
  double q[4] = {1, 0, 0, 0};
  double t[3] = {0, 0, 1};

  static ViewPose FromRigid(const Rigid3d& r) {
    ViewPose p;
    const Eigen::Quaterniond q = r.rotation.normalized();
    p.q[0] = q.w();
    p.q[1] = q.x();
    p.q[2] = q.y();
    p.q[3] = q.z();
    for (int i = 0; i < 3; ++i) p.t[i] = r.translation[i];
    return p;
  }
  Rigid3d ToRigid() const {
    return Rigid3d(Eigen::Quaterniond(q[0], q[1], q[2], q[3]), Eigen::Vector3d(t[0], t[1], t[2]));
  }
};

// ---- initialization ----------------------------------------------------------
// Pose of one view under a guessed camera: corners back-projected to
// normalized pinhole coordinates (rays within ~78 degrees of the axis), then
// planar PnP (IPPE). False if too few rays.
bool InitialPose(const Camera& camera, const std::vector<Eigen::Vector3d>& board_points,
                 const std::vector<Eigen::Vector2d>& corners, Rigid3d* cam_from_board) {
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  for (size_t k = 0; k < corners.size(); ++k) {
    const auto ray = camera.CamFromImg(corners[k]);
    if (!ray || ray->z() < 0.2) continue;
    obj.emplace_back(board_points[k].x(), board_points[k].y(), 0.0);
    img.emplace_back(ray->x() / ray->z(), ray->y() / ray->z());
  }
  if (obj.size() < 4) return false;
  cv::Mat rvec, tvec;
  try {
    if (!cv::solvePnP(obj, img, cv::Mat::eye(3, 3, CV_64F), cv::noArray(), rvec, tvec, false,
                      cv::SOLVEPNP_IPPE))
      return false;
  } catch (const cv::Exception&) {
    return false;
  }
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Eigen::Matrix3d Re;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) Re(r, c) = R.at<double>(r, c);
  const Eigen::Vector3d t(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  if (!(t.z() > 0)) return false;
  *cam_from_board = Rigid3d(Re, t);
  return true;
}

// Tries a geometric ladder of focal lengths (distortion zero, principal point
// at the centre; for plumb_bob also OpenCV's homography-based guess) and keeps
// the one whose PnP poses reproject best.
bool InitializeCamera(CameraModelId model, int width, int height,
                      const std::vector<Eigen::Vector3d>& board_points,
                      const std::vector<BoardView>& views, Camera* camera,
                      std::vector<Rigid3d>* poses) {
  const double size = std::max(width, height);
  std::vector<double> focals;
  for (int i = 0; i < 28; ++i) focals.push_back(size * 0.12 * std::pow(1.15, i));
  if (model == CameraModelId::kPlumbBob) {
    try {
      std::vector<std::vector<cv::Point3f>> obj(views.size());
      std::vector<std::vector<cv::Point2f>> img(views.size());
      for (size_t v = 0; v < views.size(); ++v)
        for (size_t k = 0; k < board_points.size(); ++k) {
          obj[v].emplace_back(board_points[k].x(), board_points[k].y(), 0.f);
          img[v].emplace_back(views[v].corners[k].x(), views[v].corners[k].y());
        }
      const cv::Mat K = cv::initCameraMatrix2D(obj, img, cv::Size(width, height));
      const double f = 0.5 * (K.at<double>(0, 0) + K.at<double>(1, 1));
      if (std::isfinite(f) && f > 0) focals.push_back(f);
    } catch (const cv::Exception&) {
      // the ladder alone
    }
  }
  double best_cost = HUGE_VAL;
  for (double f : focals) {
    Camera c;
    c.model = model;
    c.width = width;
    c.height = height;
    c.params.assign(CameraModelNumParams(model), 0.0);
    c.params[0] = c.params[1] = f;
    c.params[2] = 0.5 * (width - 1);
    c.params[3] = 0.5 * (height - 1);
    std::vector<Rigid3d> p(views.size());
    double cost = 0;
    for (size_t v = 0; v < views.size(); ++v) {
      if (!InitialPose(c, board_points, views[v].corners, &p[v])) {
        cost = HUGE_VAL;
        break;
      }
      const double rms = ViewRms(c, board_points, views[v].corners, p[v]);
      cost += std::min(rms, 100.0) * std::min(rms, 100.0);
    }
    if (cost < best_cost) {
      best_cost = cost;
      *camera = c;
      *poses = p;
    }
  }
  return std::isfinite(best_cost);
}

// ---- refinement ---------------------------------------------------------------
// Builds the problem over the kept views (robust: soft-L1 on 1 px, for the
// first round before outlier views are known).
template <typename Model>
void BuildProblem(const std::vector<Eigen::Vector3d>& board_points,
                  const std::vector<BoardView>& views, const std::vector<bool>& kept, bool robust,
                  double* intrinsics, std::vector<ViewPose>* poses, ceres::Problem* problem) {
  for (size_t v = 0; v < views.size(); ++v) {
    if (!kept[v]) continue;
    ViewPose& pose = (*poses)[v];
    for (size_t k = 0; k < board_points.size(); ++k) {
      problem->AddResidualBlock(
          BoardCornerReprojection<Model>::Create(views[v].corners[k], board_points[k]),
          robust ? new ceres::SoftLOneLoss(1.0) : nullptr, intrinsics, pose.q, pose.t);
    }
    problem->SetManifold(pose.q, new ceres::QuaternionManifold);
  }
  // Focal lengths stay positive.
  problem->SetParameterLowerBound(intrinsics, 0, 1.0);
  problem->SetParameterLowerBound(intrinsics, 1, 1.0);
}

bool SolveProblem(ceres::Problem* problem, const IntrinsicsOptions& options,
                  ceres::Solver::Summary* summary) {
  ceres::Solver::Options so;
  // Many poses around one intrinsics block: eliminate the poses.
  so.linear_solver_type = problem->NumParameterBlocks() > 3 ? ceres::DENSE_SCHUR : ceres::DENSE_QR;
  so.max_num_iterations = options.max_iterations;
  so.num_threads = options.num_threads;
  so.function_tolerance = 1e-12;
  so.gradient_tolerance = 1e-12;
  so.parameter_tolerance = 1e-12;
  so.logging_type = ceres::SILENT;
  ceres::Solve(so, problem, summary);
  return summary->IsSolutionUsable();
}

// Refits one (rejected) view's pose with the intrinsics held, so that its
// reported error is its own, not that of a stale pose.
template <typename Model>
void RefitPose(const std::vector<Eigen::Vector3d>& board_points, const BoardView& view,
               const IntrinsicsOptions& options, std::vector<double> intrinsics, ViewPose* pose) {
  ceres::Problem problem;
  for (size_t k = 0; k < board_points.size(); ++k)
    problem.AddResidualBlock(
        BoardCornerReprojection<Model>::Create(view.corners[k], board_points[k]),
        new ceres::SoftLOneLoss(1.0), intrinsics.data(), pose->q, pose->t);
  problem.SetManifold(pose->q, new ceres::QuaternionManifold);
  problem.SetParameterBlockConstant(intrinsics.data());
  ceres::Solver::Summary summary;
  SolveProblem(&problem, options, &summary);
}

template <typename Model>
void Calibrate(const BoardSpec& board, int width, int height, const std::vector<BoardView>& views,
               const IntrinsicsOptions& options, IntrinsicsSummary* out) {
  const std::vector<Eigen::Vector3d> board_points = BoardPoints(board);
  Camera camera;
  std::vector<Rigid3d> init_poses;
  if (!InitializeCamera(options.model, width, height, board_points, views, &camera, &init_poses)) {
    out->message = "initialization failed: no focal length gave a pose for every view";
    return;
  }
  std::vector<double> intrinsics = camera.params;
  std::vector<ViewPose> poses;
  for (const auto& p : init_poses) poses.push_back(ViewPose::FromRigid(p));
  std::vector<bool> kept(views.size(), true);
  std::vector<double> rms(views.size(), 0.0);
  int num_kept = static_cast<int>(views.size());

  auto update_rms = [&]() {
    camera.params = intrinsics;
    for (size_t v = 0; v < views.size(); ++v)
      rms[v] = ViewRms(camera, board_points, views[v].corners, poses[v].ToRigid());
  };
  auto solve = [&](bool robust, ceres::Problem* problem, ceres::Solver::Summary* summary) {
    BuildProblem<Model>(board_points, views, kept, robust, intrinsics.data(), &poses, problem);
    return SolveProblem(problem, options, summary);
  };

  // Round 0 robust, then reject and re-solve until no view stands out.
  {
    ceres::Problem problem;
    ceres::Solver::Summary summary;
    if (!solve(true, &problem, &summary)) {
      out->message = "refinement failed: " + summary.message;
      return;
    }
  }
  for (int round = 0; round < options.max_reject_rounds; ++round) {
    update_rms();
    std::vector<double> kept_rms;
    for (size_t v = 0; v < views.size(); ++v)
      if (kept[v]) kept_rms.push_back(rms[v]);
    std::nth_element(kept_rms.begin(), kept_rms.begin() + kept_rms.size() / 2, kept_rms.end());
    const double median = kept_rms[kept_rms.size() / 2];
    const double limit = std::max(options.reject_ratio * median, options.reject_min_px);
    bool any = false;
    for (size_t v = 0; v < views.size(); ++v) {
      if (kept[v] && rms[v] > limit) {
        kept[v] = false;
        --num_kept;
        any = true;
      }
    }
    if (!any) break;
    if (num_kept < options.min_views) {
      out->message = "only " + std::to_string(num_kept) +
                     " views left after rejecting those with RMS above " + std::to_string(limit) +
                     " px; need " + std::to_string(options.min_views);
      break;
    }
    ceres::Problem problem;
    ceres::Solver::Summary summary;
    solve(false, &problem, &summary);
  }

  // Final solve, plain least squares over the kept views, then the covariance.
  ceres::Problem problem;
  ceres::Solver::Summary summary;
  const bool solved = num_kept >= options.min_views && solve(false, &problem, &summary);
  for (size_t v = 0; v < views.size(); ++v)
    if (!kept[v]) RefitPose<Model>(board_points, views[v], options, intrinsics, &poses[v]);
  update_rms();

  out->camera = camera;
  out->num_views = num_kept;
  double sum = 0;
  int n = 0;
  out->coverage.assign(options.coverage_rows, std::vector<int>(options.coverage_cols, 0));
  out->views.clear();
  for (size_t v = 0; v < views.size(); ++v) {
    ViewResult r;
    r.name = views[v].name;
    r.rms_px = rms[v];
    r.rejected = !kept[v];
    r.cam_from_board = poses[v].ToRigid();
    out->views.push_back(r);
    if (!kept[v]) continue;
    sum += rms[v] * rms[v] * views[v].corners.size();
    n += static_cast<int>(views[v].corners.size());
    for (const auto& c : views[v].corners) {
      const int col = std::clamp(static_cast<int>((c.x() + 0.5) * options.coverage_cols / width), 0,
                                 options.coverage_cols - 1);
      const int row = std::clamp(static_cast<int>((c.y() + 0.5) * options.coverage_rows / height),
                                 0, options.coverage_rows - 1);
      ++out->coverage[row][col];
    }
  }
  out->num_corners = n;
  out->rms_px = n > 0 ? std::sqrt(sum / n) : 0.0;
  if (!solved) {
    if (out->message.empty()) out->message = "refinement failed: " + summary.message;
    return;
  }

  // Standard deviations: Ceres covariance scaled by the residual variance.
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.null_space_rank = -1;
  co.num_threads = options.num_threads;
  ceres::Covariance covariance(co);
  const std::vector<std::pair<const double*, const double*>> blocks = {
      {intrinsics.data(), intrinsics.data()}};
  const int dof = summary.num_residuals_reduced - summary.num_effective_parameters_reduced;
  if (dof > 0 && covariance.Compute(blocks, &problem)) {
    const int n = static_cast<int>(intrinsics.size());
    std::vector<double> cov(n * n);
    covariance.GetCovarianceBlock(intrinsics.data(), intrinsics.data(), cov.data());
    const double sigma2 = 2.0 * summary.final_cost / dof;
    out->param_stddev.resize(n);
    for (int i = 0; i < n; ++i)
      out->param_stddev[i] = std::sqrt(std::max(0.0, cov[i * n + i] * sigma2));
  } else {
    out->message = "parameter covariance not available (degenerate views)";
  }
  out->usable = true;
}

// The plausibility checks of a solved summary (see IntrinsicsOptions): the
// reasons, "" when none.
std::string Implausible(const IntrinsicsSummary& s, const IntrinsicsOptions& options) {
  std::vector<std::string> why;
  char buf[200];
  const auto& p = s.camera.params;
  const double cx = p[2], cy = p[3];
  if (!(cx >= 0 && cx < s.camera.width && cy >= 0 && cy < s.camera.height)) {
    std::snprintf(buf, sizeof buf, "principal point (%.1f, %.1f) is outside the %dx%d image", cx,
                  cy, s.camera.width, s.camera.height);
    why.push_back(buf);
  }
  if (s.param_stddev.size() >= 2) {
    for (int i = 0; i < 2; ++i) {
      const double rel = s.param_stddev[i] / std::abs(p[i]);
      if (!(rel <= options.max_focal_rel_stddev)) {
        std::snprintf(buf, sizeof buf,
                      "%s %.5g has a standard deviation of %.1f %% (limit %.0f %%)",
                      i == 0 ? "fx" : "fy", p[i], 100 * rel, 100 * options.max_focal_rel_stddev);
        why.push_back(buf);
      }
    }
  }
  if (s.rms_px > options.refuse_min_rms_px &&
      s.rms_px > options.max_rms_over_noise * s.corner_noise_px) {
    std::snprintf(buf, sizeof buf,
                  "reprojection RMS %.3f px is %.0fx the corner noise (%.3f px, from the grids)",
                  s.rms_px, s.rms_px / std::max(s.corner_noise_px, 1e-9), s.corner_noise_px);
    why.push_back(buf);
  }
  std::string out;
  for (const auto& w : why) out += (out.empty() ? "" : "; ") + w;
  return out;
}

}  // namespace

double CornerNoisePx(const BoardSpec& board, const std::vector<BoardView>& views) {
  // Fourth differences (1, -4, 6, -4, 1) along rows and columns: zero on any
  // cubic, so perspective and lens curvature barely enter; the third (1, -3,
  // 3, -1) on boards with 4 corners a side.
  const int order = std::min(4, std::max(board.cols, board.rows) - 1);
  static const double kCoef[5][5] = {{1}, {1, -1}, {1, -2, 1}, {1, -3, 3, -1}, {1, -4, 6, -4, 1}};
  double weight = 0;
  for (int k = 0; k <= order; ++k) weight += kCoef[order][k] * kCoef[order][k];
  std::vector<double> d2;
  for (const auto& v : views) {
    if (static_cast<int>(v.corners.size()) != board.NumCorners()) continue;
    auto at = [&](int i, int j) { return v.corners[j * board.cols + i]; };
    for (int j = 0; j < board.rows; ++j)
      for (int i = 0; i + order < board.cols; ++i) {
        Eigen::Vector2d d = Eigen::Vector2d::Zero();
        for (int k = 0; k <= order; ++k) d += kCoef[order][k] * at(i + k, j);
        d2.push_back(d.squaredNorm());
      }
    for (int j = 0; j + order < board.rows; ++j)
      for (int i = 0; i < board.cols; ++i) {
        Eigen::Vector2d d = Eigen::Vector2d::Zero();
        for (int k = 0; k <= order; ++k) d += kCoef[order][k] * at(i, j + k);
        d2.push_back(d.squaredNorm());
      }
  }
  if (d2.empty() || order < 2) return 0.0;
  std::nth_element(d2.begin(), d2.begin() + d2.size() / 2, d2.end());
  // |d|^2 ~ weight sigma^2 chi^2(2), whose median is 2 ln 2.
  return std::sqrt(d2[d2.size() / 2] / (weight * 2.0 * std::log(2.0)));
}

IntrinsicsSummary CalibrateIntrinsics(const BoardSpec& board, int width, int height,
                                      const std::vector<BoardView>& views,
                                      const IntrinsicsOptions& options) {
  IntrinsicsSummary out;
  out.camera.model = options.model;
  out.camera.width = width;
  out.camera.height = height;
  if (static_cast<int>(views.size()) < options.min_views) {
    out.message = "need at least " + std::to_string(options.min_views) +
                  " views with the board, have " + std::to_string(views.size());
    return out;
  }
  for (const auto& v : views) {
    if (static_cast<int>(v.corners.size()) != board.NumCorners()) {
      out.message = v.name + ": " + std::to_string(v.corners.size()) + " corners, the board has " +
                    std::to_string(board.NumCorners());
      return out;
    }
  }
  VisitCameraModel(options.model, [&](auto m) {
    Calibrate<decltype(m)>(board, width, height, views, options, &out);
  });
  if (!out.usable) return out;
  std::vector<BoardView> kept;
  for (size_t v = 0; v < views.size() && v < out.views.size(); ++v)
    if (!out.views[v].rejected) kept.push_back(views[v]);
  out.corner_noise_px = CornerNoisePx(board, kept);
  const std::string why = Implausible(out, options);
  if (!why.empty()) {
    out.usable = false;
    out.implausible = true;
    out.message = why + ": check --board (it counts inner corners)";
  }
  return out;
}

std::string FormatCoverage(const IntrinsicsSummary& summary) {
  const auto& g = summary.coverage;
  if (g.empty()) return "";
  const int rows = static_cast<int>(g.size()), cols = static_cast<int>(g[0].size());
  std::string s = "coverage: corners per cell of a " + std::to_string(cols) + "x" +
                  std::to_string(rows) + " grid over the image ('.' = none)\n";
  int empty = 0;
  bool zone_empty[3][3] = {};
  char buf[32];
  for (int r = 0; r < rows; ++r) {
    s += " ";
    for (int c = 0; c < cols; ++c) {
      if (g[r][c] == 0) {
        ++empty;
        zone_empty[r * 3 / rows][c * 3 / cols] = true;
        std::snprintf(buf, sizeof buf, " %5s", ".");
      } else {
        std::snprintf(buf, sizeof buf, " %5d", g[r][c]);
      }
      s += buf;
    }
    s += "\n";
  }
  if (empty == 0) {
    s += "every cell has corners\n";
    return s;
  }
  static const char* kZones[3][3] = {{"top-left", "top", "top-right"},
                                     {"left", "centre", "right"},
                                     {"bottom-left", "bottom", "bottom-right"}};
  s += std::to_string(empty) + " of " + std::to_string(rows * cols) +
       " cells have no corners; add views with the board near:";
  bool first = true;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      if (zone_empty[r][c]) {
        s += first ? " " : ", ";
        s += kZones[r][c];
        first = false;
      }
  s += "\n";
  return s;
}

bool WriteIntrinsicsFile(const std::string& path, const BoardSpec& board,
                         const IntrinsicsSummary& summary, std::string* error) {
  const Camera& camera = summary.camera;
  try {
    cv::FileStorage fs(
        ".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    // The interchange keys, exactly as WriteCameraFile writes them.
    WriteCameraKeys(camera, &fs);
    // The calibration's own record.
    fs << "reprojection_rms" << summary.rms_px;
    fs << "num_views" << summary.num_views;
    fs << "num_corners" << summary.num_corners;
    fs << "board_cols" << board.cols;
    fs << "board_rows" << board.rows;
    fs << "board_square" << board.square;
    if (!summary.param_stddev.empty()) {
      cv::Mat sd(static_cast<int>(summary.param_stddev.size()), 1, CV_64F);
      for (int i = 0; i < sd.rows; ++i) sd.at<double>(i) = summary.param_stddev[i];
      fs << "parameter_stddev" << sd;
    }
    fs << "view_errors"
       << "[";
    for (const auto& v : summary.views) {
      fs << "{"
         << "file" << v.name << "rms" << v.rms_px << "rejected" << (v.rejected ? 1 : 0) << "}";
    }
    fs << "]";
    return AtomicWriteFile(path, fs.releaseAndGetString(), error);
  } catch (const cv::Exception& e) {
    if (error) *error = path + ": " + e.what();
    return false;
  }
}

}  // namespace vsn
