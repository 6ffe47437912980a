// Intrinsic calibration of one camera from checkerboard images: corner
// detection (OpenCV), an initialization (a focal-length search with planar
// PnP per view), and a Ceres refinement of all intrinsics and every view's
// pose through the shared camera models (camera_models.h). Views whose error
// is far above the rest are rejected by name; the result carries per-view
// RMS, parameter standard deviations and a coverage grid.
//
// Parameter layout of the refinement (documented once, here):
//   intrinsics      Model::kNumParams doubles in the model's order, one block
//                   shared by every view.
//   q_cam_from_board  per view, 4 doubles, Ceres order (w, x, y, z), on
//                   ceres::QuaternionManifold.
//   t_cam_from_board  per view, 3 doubles, metres:
//                   point_in_cam = R(q) * point_in_board + t.
// Residuals: 2 per corner, predicted minus observed pixel, unweighted (the
// maximum-likelihood estimate under isotropic Gaussian corner noise).
#pragma once

#include <string>
#include <vector>

#include <ceres/autodiff_cost_function.h>
#include <ceres/rotation.h>
#include <opencv2/core.hpp>

#include <Eigen/Core>

#include "host/lib/camera/camera.h"
#include "host/lib/geometry/geometry.h"

namespace vsn {

// A checkerboard, counted as OpenCV counts it.
struct BoardSpec {
  int cols = 0;         // inner corners along a row (OpenCV's pattern width)
  int rows = 0;         // inner corners along a column (pattern height)
  double square = 0.0;  // side of one square, metres
  int NumCorners() const { return cols * rows; }
};

// Corner i + cols * j at (i * square, j * square, 0) in the board frame:
// the order of OpenCV's detectors.
std::vector<Eigen::Vector3d> BoardPoints(const BoardSpec& board);

// "COLSxROWS" (e.g. "9x6"), each at least 2. False with a reason.
bool ParseBoardSize(const std::string& text, BoardSpec* board, std::string* error);

// Loads an image as 8-bit gray: PGM (8 or 16 bit; 16-bit is scaled by its
// min/max to 0..255), PNG, JPEG, anything OpenCV's imgcodecs reads.
// False with "PATH: reason".
bool LoadGrayImage(const std::string& path, cv::Mat* gray, std::string* error);

// Finds all inner corners of `board` (findChessboardCornersSB, then its
// exhaustive mode; refined by cornerSubPix), in BoardPoints order, pixels with
// (0,0) the centre of the top-left pixel. False unless the board is found whole.
bool DetectBoardCorners(const cv::Mat& gray, const BoardSpec& board,
                        std::vector<Eigen::Vector2d>* corners);

// One image with its detected corners.
struct BoardView {
  std::string name;                      // image file, for messages
  std::vector<Eigen::Vector2d> corners;  // pixels, BoardPoints order
};

struct IntrinsicsOptions {
  CameraModelId model = CameraModelId::kFisheye;  // camera model to fit
  double reject_ratio = 3.0;   // a view is rejected when its RMS exceeds this times the median...
  double reject_min_px = 0.5;  // ...and this many pixels (no view below it is ever rejected)
  int max_reject_rounds = 3;   // solve / reject rounds before the final solve
  int min_views = 3;           // fewer usable views is a failure
  int max_iterations = 200;    // Ceres iterations per solve
  int coverage_cols = 8;       // coverage grid over the image, columns
  int coverage_rows = 6;       // and rows
  int num_threads = 1;         // Ceres threads
  // Plausibility: a solved result is refused (a wrong --board most often) when
  // its principal point is outside the image, when fx or fy has a standard
  // deviation above this fraction of itself, ...
  double max_focal_rel_stddev = 0.03;
  // ... or when its RMS is above this many times the corner noise (estimated
  // from the detected grids alone, CornerNoisePx) and above refuse_min_rms_px.
  double max_rms_over_noise = 5.0;
  double refuse_min_rms_px = 0.3;
};

struct ViewResult {
  std::string name;
  double rms_px = 0.0;    // RMS of this view's corner distances under the final camera
  bool rejected = false;  // excluded from the final solve
  Rigid3d cam_from_board;
};

struct IntrinsicsSummary {
  bool usable = false;
  std::string message;  // why not usable; otherwise notes (empty when none)
  // Solved, but refused by the plausibility checks (message says why and ends
  // "check --board (it counts inner corners)"); the parameters are the solution.
  bool implausible = false;
  double corner_noise_px = 0.0;  // CornerNoisePx of the kept views
  Camera camera;
  double rms_px = 0.0;               // RMS of 2-D corner distances over the kept views
  int num_views = 0;                 // views kept in the final solve
  int num_corners = 0;               // corners of the kept views
  std::vector<ViewResult> views;     // every input view, input order
  std::vector<double> param_stddev;  // 1-sigma, model order; empty if the covariance failed
  // Corners of the kept views per cell, coverage[row][col] (top row first).
  std::vector<std::vector<int>> coverage;
};

// Calibrates a camera of `width` x `height` pixels from the views (each with
// board.NumCorners() corners).
IntrinsicsSummary CalibrateIntrinsics(const BoardSpec& board, int width, int height,
                                      const std::vector<BoardView>& views,
                                      const IntrinsicsOptions& options);

// The corner noise (pixels, 1 sigma per coordinate) estimated without any
// camera model: the median of the squared fourth differences of neighbouring
// corners along the board's rows and columns (zero on a smooth grid; noise
// sigma gives 70 sigma^2 per coordinate). Strong lens curvature raises it.
double CornerNoisePx(const BoardSpec& board, const std::vector<BoardView>& views);

// RMS (pixels) of one view's corners under `camera` and the pose; points the
// model cannot project count as 1e3 px.
double ViewRms(const Camera& camera, const std::vector<Eigen::Vector3d>& board_points,
               const std::vector<Eigen::Vector2d>& corners, const Rigid3d& cam_from_board);

// The coverage grid as text, plus a hint naming the image regions that had
// no corners (where to add views).
std::string FormatCoverage(const IntrinsicsSummary& summary);

// Writes the camera file: the interchange keys exactly as WriteCameraFile
// writes them, then reprojection_rms, num_views, the board, the parameter
// standard deviations and the per-view errors. Atomic.
bool WriteIntrinsicsFile(const std::string& path, const BoardSpec& board,
                         const IntrinsicsSummary& summary, std::string* error);

// Residual of one board corner: intrinsics (Model::kNumParams), q_cam_from_board
// (4, Ceres order), t_cam_from_board (3) -> 2 pixel residuals.
template <typename Model>
struct BoardCornerReprojection {
  BoardCornerReprojection(const Eigen::Vector2d& observed, const Eigen::Vector3d& point_in_board)
      : observed_(observed), point_in_board_(point_in_board) {}

  template <typename T>
  bool operator()(const T* intrinsics, const T* q_cam_from_board, const T* t_cam_from_board,
                  T* residuals) const {
    const T p_board[3] = {T(point_in_board_.x()), T(point_in_board_.y()), T(point_in_board_.z())};
    T p_cam[3];
    ceres::QuaternionRotatePoint(q_cam_from_board, p_board, p_cam);
    for (int i = 0; i < 3; ++i) p_cam[i] += t_cam_from_board[i];
    T uv[2];
    if (!Model::ImgFromCam(intrinsics, p_cam, uv)) return false;
    residuals[0] = uv[0] - T(observed_.x());
    residuals[1] = uv[1] - T(observed_.y());
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector2d& observed,
                                     const Eigen::Vector3d& point_in_board) {
    return new ceres::AutoDiffCostFunction<BoardCornerReprojection, 2, Model::kNumParams, 4, 3>(
        new BoardCornerReprojection(observed, point_in_board));
  }

 private:
  Eigen::Vector2d observed_;
  Eigen::Vector3d point_in_board_;
};

}  // namespace vsn
