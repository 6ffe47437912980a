// How a calibration ended (calibration_outcome.h).
#include "host/lib/io/calibration_outcome.h"

#include "host/lib/util/args.h"
#include "host/lib/io/calibration_io.h"

namespace vsn {

std::string CalibrationOutcome::Text() const {
  return verdict + " (" + std::to_string(cameras_pass) + " of " + std::to_string(num_cameras) +
         " cameras pass)";
}

CalibrationOutcome AssessCalibration(const CalibrationResult& result) {
  CalibrationOutcome o;
  o.verdict = CalibrationVerdict(result);
  o.num_cameras = result.num_cameras;
  const int n_verdict = static_cast<int>(result.verdict.size());
  bool failed = o.verdict == "poor";
  for (int c = 0; c < result.num_cameras; ++c) {
    const bool calibrated = result.cameras[c].calibrated;
    if (c < n_verdict && result.verdict[c] == "pass" && calibrated) ++o.cameras_pass;
    if (c >= n_verdict || result.verdict[c] == "pass") continue;
    failed = failed || result.verdict[c] == "fail";
    if (calibrated)
      o.problems.push_back("cam" + std::to_string(c) + " " +
                           (result.verdict[c] == "fail" ? "FAIL" : "warning") + ": " +
                           result.next_step[c]);
  }
  if (!result.all_calibrated) {
    for (int c = 0; c < result.num_cameras; ++c)
      if (!result.cameras[c].calibrated)
        o.problems.push_back("cam" + std::to_string(c) +
                             " not calibrated: " + result.cameras[c].reason);
    if (result.components.size() > 1)
      o.problems.push_back("the vision graph is not connected: components " +
                           DescribeComponents(result.components));
    failed = true;
  }
  o.exit_status = failed ? kExitPartly : kExitOk;
  return o;
}

bool WriteCalibrationOutcome(const std::string& path, const CalibrationResult& result,
                             CalibrationOutcome* outcome, std::string* error) {
  if (!result.input_error.empty()) {
    *error = result.input_error + "; nothing written";
    return false;
  }
  if (!WriteCalibration(path, result, error)) return false;
  *outcome = AssessCalibration(result);
  return true;
}

}  // namespace vsn
