// The interchange dataset folder (the format other tools and held-out test
// sets use; see README "Dataset folder"):
//   cameras/cam<i>.yaml   i = 0..M-1, OpenCV FileStorage camera files
//   blobs.csv             frame,camera,u,v[,t][,extra columns ignored]; t (issue 22) = that
//                         camera's board time of the frame (s, its own clock): free-running
//                         cameras, `frame` then that camera's own counter
//   wand.yaml             L_AB, L_BC (3 markers, B between) or markers: 2 and L_AB
//   triangle.csv          optional, same columns as blobs.csv, static floor triangle
//   triangle.yaml         optional, markers: 4x3 world coordinates (m), names: [E, F, G, D],
//                         radius or height: marker centres above the floor (m, default 0)
//   points.csv            optional, point,camera,u,v: unpaired ("background") points, each
//                         an unknown 3-D point seen by the cameras sharing its id
//   truth/                simulator only; never read by the solver
#pragma once

#include <cassert>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "host/lib/camera/camera.h"

namespace vsn {

struct BlobObservation {
  int64_t frame = 0;                             // frame index (the trigger), >= 0
  int camera = 0;                                // camera index, 0..M-1
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();  // pixels, (0,0) = centre of the top-left pixel
  double t = 0;  // the camera's board time of the frame (s, its own clock); blobs.csv's t column,
                 // 0 when the file has none (Dataset::has_time)
};

// The order of Dataset::blobs and triangle_blobs: by frame, then camera; the
// rows of one camera-frame keep their file order (a stable sort).
inline bool CameraFrameLess(const BlobObservation& a, const BlobObservation& b) {
  return a.frame != b.frame ? a.frame < b.frame : a.camera < b.camera;
}
// Puts blobs in that order (stable). Whatever fills a Dataset ends with it
// (ReadDataset does; capture, the DLTdv import and the unsynchronized twin too).
void SortByCameraFrame(std::vector<BlobObservation>* blobs);

// Calls fn(frame, camera, first, last) once for every camera-frame of `rows`,
// in order: rows[first, last) (at least one row) are that camera-frame's. Rows
// is any vector of observations with `frame` and `camera` members (blobs,
// labelled markers).
// Precondition: rows sorted by (frame, camera) (SortByCameraFrame), so that a
// camera-frame's rows are contiguous; a list out of that order (a
// camera-frame would be seen twice, in pieces) is a programmer error and
// stops at the assert.
template <typename Rows, typename Fn>
void ForEachCameraFrame(const Rows& rows, Fn&& fn) {
  size_t i = 0;
  while (i < rows.size()) {
    size_t j = i + 1;
    while (j < rows.size() && rows[j].frame == rows[i].frame && rows[j].camera == rows[i].camera)
      ++j;
    assert(j == rows.size() || rows[j].frame > rows[i].frame ||
           (rows[j].frame == rows[i].frame && rows[j].camera > rows[i].camera));
    fn(rows[i].frame, rows[i].camera, i, j);
    i = j;
  }
}

// One observation of an unpaired point (easyWand's and Argus's "background"
// points): a static or moving point whose 3-D position is unknown, seen by
// every camera that has a row with its id.
struct UnpairedObservation {
  int64_t point = 0;                             // the point's id, >= 0
  int camera = 0;                                // camera index, 0..M-1
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();  // pixels, as in blobs.csv
};

struct WandSpec {
  int markers = 3;    // 2 or 3
  double L_AB = 0.0;  // metres, A to B
  double L_BC = 0.0;  // metres, B to C (3 markers only)
  // Distance of each marker from A along the wand: {0, L_AB[, L_AB + L_BC]}.
  std::vector<double> Offsets() const;
  double Length() const { return markers == 3 ? L_AB + L_BC : L_AB; }
};

struct TriangleSpec {
  // World coordinates (metres) of the markers, rows in the order of `names`
  // (E, F, G collinear; D off that line), as triangle.yaml gives them.
  Eigen::Matrix<double, 4, 3> markers = Eigen::Matrix<double, 4, 3>::Zero();
  std::vector<std::string> names = {"E", "F", "G", "D"};
  // How far the marker centres sit above the floor (metres; triangle.yaml
  // `radius` or `height`, 0 when neither): the world origin is on the floor,
  // so the centres are at markers + height along +z (z up).
  double height = 0.0;
  // Marker k's centre in the world frame: markers.row(k) + (0, 0, height).
  Eigen::Vector3d Centre(int k) const {
    return markers.row(k).transpose() + Eigen::Vector3d(0, 0, height);
  }
};

struct Dataset {
  std::vector<Camera> cameras;
  std::vector<BlobObservation> blobs;  // sorted by (frame, camera): SortByCameraFrame
  bool has_time =
      false;  // blobs.csv carries t: free-running cameras (`calibrate --unsynchronized`)
  WandSpec wand;
  bool has_triangle = false;
  std::vector<BlobObservation> triangle_blobs;  // sorted by (frame, camera)
  TriangleSpec triangle;
  std::vector<UnpairedObservation> points;  // points.csv, sorted by (point, camera); may be empty
};

// Reads the folder; every error names the file (and line for CSV) and why:
// missing files, a camera id without a camera file, NaN or out-of-image
// coordinates, impossible wand lengths.
bool ReadDataset(const std::string& dir, Dataset* dataset, std::string* error);
// Writes cameras/, blobs.csv, wand.yaml and, when has_triangle, the triangle
// files; each file atomically.
bool WriteDataset(const std::string& dir, const Dataset& dataset, std::string* error);

// A fifth header column `t` (frame,camera,u,v,t) sets *has_time (optional)
// and fills BlobObservation::t: finite, the same on every row of one
// camera-frame, increasing with a camera's frame number (errors name the line).
bool ReadBlobsCsv(const std::string& path, const std::vector<Camera>& cameras,
                  std::vector<BlobObservation>* blobs, std::string* error,
                  bool* has_time = nullptr);
// The same on text already in memory; `path` only names it in errors.
bool ParseBlobsCsv(const std::string& text, const std::string& path,
                   const std::vector<Camera>& cameras, std::vector<BlobObservation>* blobs,
                   std::string* error, bool* has_time = nullptr);
// with_time: the 5-column form frame,camera,u,v,t.
bool WriteBlobsCsv(const std::string& path, const std::vector<BlobObservation>& blobs,
                   std::string* error, bool with_time = false);
// points.csv: header point,camera,u,v; a camera may see a point once.
bool ReadPointsCsv(const std::string& path, const std::vector<Camera>& cameras,
                   std::vector<UnpairedObservation>* points, std::string* error);
bool ParsePointsCsv(const std::string& text, const std::string& path,
                    const std::vector<Camera>& cameras, std::vector<UnpairedObservation>* points,
                    std::string* error);
bool WritePointsCsv(const std::string& path, const std::vector<UnpairedObservation>& points,
                    std::string* error);
bool ReadWandFile(const std::string& path, WandSpec* wand, std::string* error);
bool ParseWandYaml(const std::string& text, const std::string& path, WandSpec* wand,
                   std::string* error);
bool WriteWandFile(const std::string& path, const WandSpec& wand, std::string* error);
bool ReadTriangleFile(const std::string& path, TriangleSpec* triangle, std::string* error);
bool WriteTriangleFile(const std::string& path, const TriangleSpec& triangle, std::string* error);
// The inputs of a dataset folder that a reader takes: dir/cameras and the
// files blobs.csv, wand.yaml, triangle.csv, triangle.yaml, points.csv (for
// "the output is not an input" checks).
std::vector<std::string> DatasetInputPaths(const std::string& dir);

// Reads cameras/cam0.yaml, cam1.yaml, ... until the first missing index.
bool ReadCameraFolder(const std::string& dir, std::vector<Camera>* cameras, std::string* error);

}  // namespace vsn
