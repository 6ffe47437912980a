// Cameras the robust bundle-adjustment passes lost, re-initialised: by
// resection on the wand markers the other cameras determine, or registered
// again by the incremental registration (registration.h).
#pragma once

#include <optional>
#include <vector>

#include "host/lib/calib/calibrate.h"
#include "host/lib/calib/observations.h"
#include "host/lib/calib/registration.h"
#include "host/lib/dataset/dataset.h"
#include "host/lib/optim/bundle.h"

namespace vsn {

// Cameras that the robust pass could not reconcile (typically a wrong
// pairwise pose chained in): most of their observations came out as
// outliers. Each with a `reachable` initial pose is re-initialised by PnP
// RANSAC on the markers of the active frames (sigma: the residuals' pixel
// sigma); its observations become inliers. Returns how many.
int ResectLostCameras(const CalibrateOptions& opt, double sigma, const std::vector<char>& reachable,
                      BundleState* st);

// The registration's items: every frame's full views (m cameras, nm
// markers), every unpaired point.
std::vector<RegistrationItem> RegistrationItems(const WandObservations& full_views,
                                                const std::vector<UnpairedObservation>& points,
                                                int m, int nm);

// Cameras out of the problem registered again on what the active cameras
// triangulate; `initial` and R's init text updated. Returns how many came back.
int RecoverCameras(const CalibrateOptions& opt, const WandObservations& full_views,
                   const Dataset& ds, std::vector<std::optional<Rigid3d>>& initial, double sigma,
                   BundleState* st, CalibrationResult* R);

}  // namespace vsn
