// `vsncal report`: a calibration as one self-contained HTML page (inline CSS
// and SVG, no scripts, no fonts or anything else from the network).
//
// Entry point for other code (`vsncal calibrate --report FILE`, `make demo`):
//
//   std::string error;
//   if (!vsn::WriteReport("calibration.yaml", "DATASET_DIR" /* or "" */, "report.html", &error))
//     fprintf(stderr, "%s\n", error.c_str());
//
// The page shows whatever the inputs hold and says what it skipped:
//   calibration.yaml  (required; issue-5 keys, read tolerantly: every key but
//                      num_cameras is optional, a missing one skips its panel
//                      with a note). Extra keys read when present:
//                        vision_graph {pairwise_rms, common_frames}  MxM matrices, pairwise
//                                            RMS px (-1 = INF, no edge) and full-wand frames
//                                            shared (also top-level vision_graph_rms,
//                                            common_frames); vision_graph.skipped_pairs, Nx2
//                                            (a, b): pairs the partner limit skipped (shown as
//                                            skipped, not as INF)
//                        dijkstra_parent     M values, -1 for the reference (or cam<i>/parent)
//                        outliers            Nx2 matrix (frame, camera), or a sequence of maps
//                                            {frame, camera} (also rejected_outliers);
//                                            num_outliers: 0 without the list means none
//                        verdict (good/usable/poor), cam<i>/verdict (pass/warn/fail) and
//                                            cam<i>/next_step: the page leads with them, worst
//                                            cameras first (derived when missing: uncalibrated
//                                            cameras fail, RMS above worst_factor x the median
//                                            warns)
//                        sigma_px, reprojection_rms_coord, num_wand_frames, num_observations,
//                        num_partial_observations, wand_length_frames, triangle_names +
//                        triangle_errors, triangle_rms_px, components: shown in the summary
//   DATASET_DIR       (optional) blobs.csv + cameras + wand.yaml: wand observations,
//                     coverage and, by triangulating the wand markers from the
//                     calibrated cameras, reprojection residuals and wand-length
//                     errors; truth/cameras.yaml (simulator): error against the
//                     truth; truth/scene.yaml: the occluders.
//   bench JSON        (optional, with ReportOptions::developer) the noise sweep of
//                     `make bench`.
//   calibration-NNNN.yaml  (optional) the generations `vsncal track` wrote (its
//                     --calib-dir) in ReportOptions::calib_dir, default the
//                     calibration's folder: the history of the calibration's
//                     changes (generation, t_realtime_us, changed_cameras, and
//                     how far each changed camera moved).
// A dataset of another network (camera count or image sizes differ from the
// calibration's) is refused (WriteReport fails, nothing written).
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "host/lib/camera/camera.h"
#include "host/lib/dataset/dataset.h"
#include "host/lib/geometry/geometry.h"

namespace vsn {

// One camera of calibration.yaml, as far as the file says.
struct ReportCamera {
  bool calibrated = false;       // has a pose and no `calibrated: 0`
  std::string reason;            // why not calibrated (the file's `reason`)
  bool has_intrinsics = false;   // camera_matrix etc. parsed
  Camera camera;                 // intrinsics (valid when has_intrinsics)
  bool has_pose = false;         // R and t parsed
  Rigid3d cam_from_world;        // x_cam = R x_world + t, metres
  double reprojection_rms = -1;  // px (2-D distance RMS); < 0 = not in the file
  int observations = -1;         // marker observations used; < 0 = not in the file
  bool has_position_std = false;
  Eigen::Vector3d position_std = Eigen::Vector3d::Zero();  // metres, 1 sigma per axis
  int parent = -2;        // Dijkstra parent; -1 = root/unreachable; -2 = not in the file
  std::string verdict;    // "pass", "warn" or "fail" (calibrate's; derived when not in the file)
  std::string next_step;  // what to do about it ("" on pass)
};

struct ReportOutlier {
  int64_t frame = 0;
  int camera = 0;
};

// calibration.yaml as the report reads it.
struct ReportCalibration {
  int num_cameras = 0;
  int reference_camera = 0;
  std::string world_frame;       // "triangle", "reference_camera" or "" (missing)
  double reprojection_rms = -1;  // px; < 0 = missing
  double wand_length_rms = -1;   // metres (epsilon_d); < 0 = missing
  std::vector<ReportCamera> cameras;
  std::string verdict;  // "good", "usable" or "poor" (CalibrationVerdict, calibration_io.h)
  bool verdict_in_file = false;   // false: the file predates verdicts; derived from what it holds
  Eigen::MatrixXd pair_rms;       // MxM px, < 0 = INF; empty when missing
  Eigen::MatrixXi common_frames;  // MxM; empty when missing
  Eigen::MatrixXi pair_skipped;   // MxM, 1 = skipped by design (the partner limit); empty = none
  bool has_outliers = false;
  std::vector<ReportOutlier> outliers;
  std::vector<std::string> notes;  // keys that were missing or malformed
  // Further facts for the summary, as (label, plain text) pairs.
  std::vector<std::pair<std::string, std::string>> extra_summary;
  // A generation of `vsncal track` (calibration-NNNN.yaml): generation < 0 = not one.
  int generation = -1;
  int64_t t_realtime_us = 0;  // board time of the change
  std::vector<int> changed_cameras;
};

// One DIR/calibration-NNNN.yaml of the history.
struct ReportGeneration {
  std::string path;
  int number = 0;  // the NNNN of its name
  ReportCalibration calibration;
};

// Every dir/calibration-NNNN.yaml (vsncal track's generations) by NNNN, at
// most the newest max_files; unreadable ones (and the files left out) become notes.
void ReadCalibrationHistory(const std::string& dir, std::vector<ReportGeneration>* history,
                            std::vector<std::string>* notes, size_t max_files = 500);

// Reads calibration.yaml. Fails (error names the file) only when the file is
// unreadable or lacks num_cameras; anything else missing becomes a note.
bool ReadCalibrationForReport(const std::string& path, ReportCalibration* calib,
                              std::string* error);

// Simulator truth (DATASET/truth), when present.
struct ReportTruth {
  bool has_cameras = false;
  std::vector<Rigid3d> cam_from_world;  // truth world (metres, z up)
  struct Box {
    Eigen::Vector3d min, max;  // truth world, metres
  };
  std::vector<Box> occluders;
};
// Reads dir/cameras.yaml (cam<i>: R, t) and dir/scene.yaml (occluders), each
// optional; problems become notes.
void ReadTruthForReport(const std::string& truth_dir, int num_cameras, ReportTruth* truth,
                        std::vector<std::string>* notes);

struct ReportOptions {
  // Noise-sweep JSON of `make bench`. "" = the first of build/bench/calibrate_noise.json,
  // build/bench/*noise*.json relative to the working folder.
  std::string bench_json;
  int max_points_per_camera = 1500;  // wand observations drawn per camera image (subsampled)
  int max_residual_vectors = 400;    // residual arrows drawn per camera image
  double match_tolerance_px = 3.0;   // triangulation: a blob joins a point within this
                                     // (or 6x the calibration's RMS, if larger)
  int kmeans_points = 300;           // k of the k-means++ selection drawn per camera
  double wand_gate = 0.1;            // wand-length errors: a frame's best point subset must
                                     // match the wand's shape within this times its length
  double worst_factor = 1.5;         // files without verdicts: warn on cameras above this
                                     // times the median RMS
  std::string title;                 // page title; "" = "vsncal calibration report"
  bool developer = false;            // also the developer panels: the bench noise sweep and
                                     // the k-means++ selection rings (`--developer`)
  bool progress = false;             // one line per stage on stderr ("vsncal report: ...")
  std::string calib_dir;             // where vsncal track's calibration-NNNN.yaml are looked
                                     // for ("" = the calibration's folder; `--calib-dir`)
};

// Residuals of the wand markers triangulated from the calibrated cameras.
struct ReportResidual {
  int64_t frame = 0;
  int camera = 0;
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();        // observed, px
  Eigen::Vector2d residual = Eigen::Vector2d::Zero();  // observed - reprojected, px
  int point = 0;                                       // index into ReportReconstruction::points
};
struct ReportReconstruction {
  std::vector<ReportResidual> residuals;
  std::vector<Eigen::Vector3d> points;    // triangulated markers (world), metres
  std::vector<double> wand_length_error;  // reconstructed - true wand length, metres
  int wand_frames_tried = 0;  // frames with at least the wand's number of points; those whose
                              // best subset misses the wand's shape by more than the gate are
                              // not in wand_length_error (misassociated blobs)
  int frames_with_points = 0;
};

// Triangulates every frame's blobs from the calibrated cameras without using
// labels: two-view candidates within the tolerance, extended to every camera
// whose blob reprojects within it, accepted greedily (most cameras first),
// then refined by Gauss-Newton on the reprojection error. In every frame with
// at least the wand's number of points, the subset closest to the wand's shape
// gives a wand-length error (its end-to-end distance) when within the gate.
ReportReconstruction ReconstructForReport(const ReportCalibration& calib, const Dataset& dataset,
                                          const ReportOptions& options);

// Everything the page is made from (the parts not present are noted on it).
struct ReportInputs {
  std::string calibration_path;
  ReportCalibration calibration;
  std::string dataset_dir;  // "" = none
  bool has_dataset = false;
  Dataset dataset;
  ReportTruth truth;
  std::string bench_path;                 // "" = none found
  std::string bench_json;                 // its contents
  std::string history_dir;                // where the history was looked for
  bool history_dir_given = false;         // ReportOptions::calib_dir (a note when none is there)
  std::vector<ReportGeneration> history;  // its calibration-NNNN.yaml, by NNNN
  std::vector<std::string> notes;
};

// Whether the dataset is of the calibrated network: the same number of
// cameras and, for every camera with intrinsics in the calibration, the same
// image size. False with "DATASET: ..." naming the first difference.
bool DatasetMatchesCalibration(const ReportCalibration& calib, const Dataset& dataset,
                               const std::string& dataset_dir, const std::string& calib_path,
                               std::string* why);

// The HTML page.
std::string RenderReportHtml(const ReportInputs& inputs, const ReportOptions& options);

// Reads the calibration (and the dataset folder when not empty, and the bench
// JSON), renders the page and writes it atomically to out_html. Returns false
// with a one-line error (nothing written) when the calibration cannot be read,
// the dataset is another network's (DatasetMatchesCalibration) or the file
// cannot be written; a dataset that cannot be read only adds a note to the page.
bool WriteReport(const std::string& calibration_yaml, const std::string& dataset_dir,
                 const std::string& out_html, std::string* error,
                 const ReportOptions& options = ReportOptions());

}  // namespace vsn
