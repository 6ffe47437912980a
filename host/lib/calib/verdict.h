// The verdict of a calibration: per camera pass / warn / fail with a next
// step a user can act on (CalibrationResult::verdict, ::next_step), and the
// check of what the user typed (wand.yaml, camera files) against the data
// (CalibrationResult::input_error, ::observed_ab_bc). The overall verdict
// (good / usable / poor) follows from the cameras' (calibration_io.h).
#pragma once

#include <vector>

#include "host/lib/calib/calibrate.h"
#include "host/lib/dataset/dataset.h"
#include "host/lib/calib/observations.h"

namespace vsn {

// Judges a solved calibration (result->state the final bundle state, its
// metrics filled in) from the dataset and the pairwise fits it started from.
void JudgeCalibration(const Dataset& dataset, const std::vector<PairCalibration>& pairs,
                      CalibrationResult* result);

}  // namespace vsn
