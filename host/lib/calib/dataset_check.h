// The pre-flight check of a dataset folder (`vsncal check DATASET_DIR`, also
// run by `vsncal calibrate` before it starts): what the folder holds, with
// numbers, and what a calibration of it can be expected to reach.
//
// The folder is read with the dataset reader (host/lib/dataset/dataset.h); where the
// reader would stop at the first bad row (a camera without a camera file, a
// blob outside its image) the same parser runs once more with those two
// checks loosened, so that every such row is counted, per camera. Then:
//   - file numbering: camN.yaml files the reader does not reach (a gap in
//     the numbers), camera files of cameras without a row in blobs.csv,
//     frame numbers (range, gaps);
//   - image sizes: each camera's size against the extent of its blobs;
//   - duplicate rows (the same frame, camera, u, v twice);
//   - the wand: camera-frames with exactly the wand's number of blobs, the
//     whole wand identified (wand_id.h), and for a 3-marker wand the spacing
//     ratio short:long seen in the images (angles along the great circle
//     through the three collinear bearings, median over the views) against
//     wand.yaml's;
//   - whole-wand frames per camera and shared per pair; pairs with enough of
//     them for the pairwise stage (CalibrateOptions::pair_min_common_frames),
//     the graph's components, cameras without a partner;
//   - stale files: files no vsncal command writes into a dataset folder.
// Problems stop a calibration (calibrate would refuse the folder or could not
// start); warnings do not.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "host/lib/calib/wand_id.h"

namespace vsn {

struct DatasetCheckOptions {
  int pair_min_common_frames = 30;  // as CalibrateOptions: pairs sharing fewer whole-wand
                                    // frames are not calibrated pairwise
  double ratio_problem = 0.10;      // |log(observed / wand.yaml)| of the spacing ratio above
                                    // this: a problem (perspective biases the image ratio a
                                    // little; calibrate checks it again in 3-D)
  int ratio_min_views = 30;         // fewer collinear 3-blob views: the ratio is not judged
  double ratio_min_span_px = 20.0;  // views spanning fewer pixels are not used for the ratio
  WandIdOptions wand_id;            // the identification calibrate uses
};

struct DatasetCheck {
  std::vector<std::string> problems;  // each stops a calibration (named, with numbers)
  std::vector<std::string> warnings;  // worth fixing; calibration goes on
  std::vector<std::string> lines;     // the report, in order (problems and warnings included)

  // The numbers (for tools and tests).
  int num_camera_files = 0;                    // cam0..camM-1.yaml read
  int num_cameras_in_blobs = 0;                // distinct camera ids in blobs.csv
  int64_t num_rows = 0;                        // rows of blobs.csv
  int64_t num_frames = 0;                      // distinct frame numbers
  int64_t duplicate_rows = 0;                  // rows equal to an earlier one
  int64_t rows_without_camera_file = 0;        // rows of camera ids >= num_camera_files
  int64_t rows_outside_image = 0;              // rows outside their camera's image
  std::vector<int64_t> rows_per_camera;        // per camera file
  std::vector<int64_t> expected_count_frames;  // frames with exactly the wand's number of blobs
  std::vector<int64_t> full_wand_frames;       // frames with the whole wand identified
  Eigen::MatrixXi common_frames;               // whole-wand frames shared per pair
  int num_pairs_enough = 0;                    // pairs with >= pair_min_common_frames
  std::vector<std::vector<int>> components;    // of the graph of those pairs
  double observed_ratio = 0;  // short:long spacing seen in the images (0 = not estimated)
  double wand_ratio = 0;      // wand.yaml's short:long (3-marker wand)
  int ratio_views = 0;        // views the observed ratio is the median of
  std::vector<std::string> stale_files;  // relative to the folder
};

// Checks the folder. Returns true when it has no problem (exit 0 of
// `vsncal check`); false with the problems in check->problems.
bool CheckDataset(const std::string& dir, const DatasetCheckOptions& options, DatasetCheck* check);

}  // namespace vsn
