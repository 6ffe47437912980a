// calibration.yaml: the calibration result as OpenCV FileStorage YAML (format
// in README "## calibration.yaml"). The keys exactly:
//   num_cameras, reference_camera, world_frame (triangle | reference_camera),
//   reprojection_rms (px), wand_length_rms (metres);
//   cam<i>: image_width, image_height, distortion_model, camera_matrix,
//           distortion_coefficients, R (3x3 world to camera), t (3x1 m),
//           reprojection_rms (px), observations, position_std (3x1 m);
//           a camera that could not be calibrated: calibrated: 0 and reason
//           (and only its intrinsics and observations besides).
// Extra keys for reports (readers may ignore them): reprojection_rms_coord,
// sigma_px, num_wand_frames, num_observations, num_partial_observations,
// wand_length_frames, triangle_errors (+ triangle_names), triangle_rms_px,
// dijkstra_parent (per camera, -1 for the reference / unreachable),
// vision_graph { pairwise_rms (MxM px, -1 = INF), common_frames (MxM), skipped_pairs (Nx2:
//   a, b with a < b, the pairs the partner limit skipped by design; only when any) },
// outliers (Nx2 matrix of integers, dt d so frames up to 2^53 are exact:
// frame, camera), components (strings).
// The verdict (issue 15): top-level `verdict` (good | usable | poor, see
// CalibrationVerdict) and per camera `verdict` (pass | warn | fail) and
// `next_step` (what to do; "" on pass). Optional on read: files written
// before them still load (every camera then reads as "pass", no next step).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "host/lib/calib/calibrate.h"

namespace vsn {

// The whole calibration's verdict from the per-camera ones: "poor" when it is
// not usable or half of the cameras or more failed (or were left out),
// "usable" when some camera has a warning or failed, "good" when every camera
// passed. (`vsncal calibrate` exits 3 when a camera failed.)
std::string CalibrationVerdict(const CalibrationResult& result);
// The same rule on per-camera verdicts (an uncalibrated camera's is "fail")
// and whether at least two cameras are calibrated (the report's reader).
std::string VerdictOf(const std::vector<std::string>& camera_verdicts, bool usable);

// A calibration written by `vsncal track`'s monitor (issue 18) gets three
// more top-level keys: generation (NNNN of calibration-NNNN.yaml),
// t_realtime_us (board time of the change) and changed_cameras (a sequence
// of camera indices). Readers ignore them.
struct CalibrationGeneration {
  int generation = 0;
  int64_t t_realtime_us = 0;
  std::vector<int> changed_cameras;
};

// Serialises the result (written atomically: temporary file, then rename).
std::string CalibrationToYaml(const CalibrationResult& result,
                              const CalibrationGeneration* generation = nullptr);
bool WriteCalibration(const std::string& path, const CalibrationResult& result, std::string* error);

// Reads a calibration.yaml back into the fields of a CalibrationResult that
// the file holds (not the BA state or timings). Errors name the file and key.
// Every field is validated: num_cameras (1..4096) against the cam<i> maps,
// reference_camera in range, finite numbers, R orthonormal with determinant
// +1, every matrix through ReadSmallMatrix (yaml_util.h) with its size bound.
// The verdict keys are checked (good/usable/poor, pass/warn/fail, a string
// next_step) and fill result->verdict / next_step (all "pass", "" when the
// file has none); *verdict (optional) gets the file's top-level verdict, or
// CalibrationVerdict() of what was read when the file has none.
bool ReadCalibration(const std::string& path, CalibrationResult* result, std::string* error,
                     std::string* verdict = nullptr);
// The same from the file's text (errors name `path`); the fuzzer's entry.
bool ParseCalibration(const std::string& text, const std::string& path, CalibrationResult* result,
                      std::string* error, std::string* verdict = nullptr);

}  // namespace vsn
