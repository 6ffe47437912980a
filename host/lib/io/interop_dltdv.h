// DLTdv / easyWand / Argus files <-> the interchange dataset (docs/interop.md):
//   *_xypts.csv   one row per frame, columns pt<p>_cam<c>_X, pt<p>_cam<c>_Y for
//                 p = 1..P, c = 1..C (points outer, cameras inner), NaN (or an
//                 empty cell) where a point is missing; pixels 1-based
//                 (MATLAB: (1,1) = the centre of the top-left pixel)
//   profile .txt  easyWand's camera profile, one camera a line:
//                 camera focal width height ppx ppy model k1 k2 t1 t2 k3
//                 (principal point in the points' pixel convention, distortion
//                 Bouguet's = OpenCV's plumb_bob on normalised coordinates)
// The pixel conversions live here, one place for the import and the DLT export.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "host/lib/camera/camera.h"
#include "host/lib/dataset/dataset.h"

namespace vsn {

// Where a DLTdv file's y axis starts. DLTdv 8: y down from the top (like
// OpenCV, but 1-based); DLTdv 5-7: the image shown flipped, y up from the bottom.
enum class DltdvOrigin { kTopLeft, kBottomLeft };

// OpenCV pixel (0,0 = centre of the top-left pixel, y down) <-> DLTdv pixel.
//   top-left:    u = x - 1, v = y - 1
//   bottom-left: u = x - 1, v = height - y   (row r from the top, 1-based, is
//                shown at y = height - r + 1, so v = r - 1 = height - y)
Eigen::Vector2d DltdvToOpenCV(const Eigen::Vector2d& xy, int height, DltdvOrigin origin);
Eigen::Vector2d OpenCVToDltdv(const Eigen::Vector2d& uv, int height, DltdvOrigin origin);

// A parsed *_xypts.csv: values[row][((p * C) + c) * 2 + {0 = X, 1 = Y}], NaN
// where missing; line[row] is the row's line in the file (for errors).
struct XyptsTable {
  int num_points = 0;   // P
  int num_cameras = 0;  // C
  bool has_header = false;
  std::vector<std::vector<double>> values;
  std::vector<int> line;
  double Get(size_t row, int point, int camera, int axis) const {
    return values[row][(static_cast<size_t>(point) * num_cameras + camera) * 2 + axis];
  }
};

// Reads the table. With a header, P and C come from its names (which must be
// pt1_cam1_X, pt1_cam1_Y, pt1_cam2_X, ... in that order); without one (the
// first line is numbers) C must be given (> 0, from the profile) and P is the
// column count / 2C. Every row must have 2PC cells; a cell is a number, NaN or
// empty. Errors name the file and line.
bool ParseXypts(const std::string& text, const std::string& path, int cameras_without_header,
                XyptsTable* table, std::string* error);

// Reads easyWand's camera profile (whitespace- or comma-separated, blank lines
// and lines starting with '#' or '%' skipped): camera numbers 1..N each once,
// in any order; model 0 or 1 (the pinhole camera with Bouguet distortion).
// The cameras come out in OpenCV's convention: fx = fy = focal, (cx, cy) =
// DltdvToOpenCV(ppx, ppy), and for the bottom-left origin t1 (p1) negated
// (the y axis is mirrored). `last_line` gets the profile's last line number.
bool ParseEasyWandProfile(const std::string& text, const std::string& path, DltdvOrigin origin,
                          std::vector<Camera>* cameras, int* last_line, std::string* error);

struct DltdvImportOptions {
  double wand_length = 0;                      // metres, pt1 to pt2 (the wand's two ends)
  DltdvOrigin origin = DltdvOrigin::kTopLeft;  // of the points and the principal points
};

struct DltdvImportSummary {
  int frames = 0;              // rows of the wand file
  int wand_blobs = 0;          // blobs.csv rows
  int full_views = 0;          // camera-frames with both wand ends
  int points = 0;              // unpaired points kept (seen by >= 2 cameras)
  int point_observations = 0;  // points.csv rows
  int single_view_points = 0;  // background points seen by one camera only (not kept)
};

// The whole import: profile + wand file (+ background file, path may be
// empty) into a Dataset (cameras, blobs = both wand ends unlabelled, frame =
// the data row from 0, wand = 2 markers of wand_length, points = each
// (background row, point) seen by >= 2 cameras, ids from 0). Nothing is
// written; every error names a file (and line).
bool ImportDltdv(const std::string& xypts_path, const std::string& profile_path,
                 const std::string& background_path, const DltdvImportOptions& options,
                 Dataset* dataset, DltdvImportSummary* summary, std::string* error);

}  // namespace vsn
