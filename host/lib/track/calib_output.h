// The calibration monitor's outputs (`vsncal track`, issue 18; the monitor
// itself is host/lib/track/calib_monitor.h): the status CSV rows, the
// vsn.calib_status_t message, the new calibration generations
// DIR/calibration-NNNN.yaml, and the history for the end summary.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "host/lib/track/calib_monitor.h"
#include "host/lib/calib/calibrate.h"
#include "vsn/calib_status_t.hpp"

namespace vsn {

// "t_realtime_us,camera,state,rms_px,offset_px,correction_deg,correction_mm\n"
const char* CalibStatusCsvHeader();
// One row per calibrated camera (rms_px, offset_px empty without samples).
std::string CalibStatusCsvRows(const std::vector<CameraCalibStatus>& status, int64_t t_us);

// The monitor's state as a vsn.calib_status_t (at most MAX_CAMERAS cameras).
void ToCalibStatusMessage(const CalibMonitor& monitor, int generation, int64_t trigger,
                          int64_t t_us, int64_t t_host_us, calib_status_t* msg);

// The first NNNN above every DIR/calibration-NNNN.yaml there (1 in an empty
// or missing folder).
int NextCalibrationNumber(const std::string& dir);
// Writes DIR/calibration-NNNN.yaml (NNNN = *number, 4 digits or more)
// atomically, never over an existing file (the number goes up until a free
// one); *number and *path get what was written.
bool WriteCalibrationGeneration(const std::string& dir, const CalibrationResult& calib,
                                int64_t t_realtime_us, const std::vector<int>& changed, int* number,
                                std::string* path, std::string* error);

// The state changes as text, one line each ("  cam3 ok -> suspect at trigger
// 512 (t +5.12 s)", "... -> recovering (correction 0.498 deg, 5.1 mm)"), and
// the continuous refinement's corrections ("  cam2 refined at trigger 800
// (t +8.00 s), correction 0.0123 deg, 0.04 mm").
std::string CalibHistoryText(const CalibMonitor& monitor, int64_t t0_us);

}  // namespace vsn
