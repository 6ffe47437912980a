// How a calibration ended, the same for `vsncal calibrate` and `vsncal
// capture --calibrate`: calibration.yaml written (whole or not at all), the
// verdict (good / usable / poor, calibration_io.h CalibrationVerdict), the
// cameras that did not pass or were not calibrated, and the exit status by
// calibrate's convention (0, or kExitPartly = 3).
#pragma once

#include <string>
#include <vector>

#include "host/lib/calib/calibrate.h"

namespace vsn {

struct CalibrationOutcome {
  std::string verdict;   // good, usable or poor
  int cameras_pass = 0;  // calibrated with verdict pass
  int num_cameras = 0;
  std::vector<std::string> problems;  // one line each: "cam3 FAIL: next step", "cam2 not
                                      // calibrated: why", "the vision graph is not connected: ..."
  int exit_status = 0;                // kExitOk, or kExitPartly

  // "good (7 of 8 cameras pass)"
  std::string Text() const;
};

// The verdict and exit status of a finished calibration.
CalibrationOutcome AssessCalibration(const CalibrationResult& result);

// Writes `result` to `path` atomically and assesses it. False with *error
// (nothing written) when the result names an input error or the write fails.
bool WriteCalibrationOutcome(const std::string& path, const CalibrationResult& result,
                             CalibrationOutcome* outcome, std::string* error);

}  // namespace vsn
