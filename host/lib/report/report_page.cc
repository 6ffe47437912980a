#include "host/lib/report/report_page.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include "host/lib/io/calibration_io.h"

namespace vsn {
namespace report_internal {

void CompleteVerdicts(const ReportOptions& opt, ReportCalibration* cal) {
  std::vector<double> rms;
  for (const auto& c : cal->cameras)
    if (c.calibrated && c.reprojection_rms >= 0) rms.push_back(c.reprojection_rms);
  const double med = rms.size() >= 3 ? Percentile(rms, 0.5) : 0;
  std::vector<std::string> all;
  int calibrated = 0;
  for (int i = 0; i < cal->num_cameras; ++i) {
    ReportCamera& c = cal->cameras[i];
    calibrated += c.calibrated;
    if (c.verdict.empty()) {
      c.verdict = "pass";
      if (med > 0 && c.reprojection_rms > opt.worst_factor * med) {
        c.verdict = "warn";
        c.next_step = "RMS " + Fmt(c.reprojection_rms, 2) + " px, " +
                      Fmt(c.reprojection_rms / med, 1) + "x the median: re-check its intrinsics (" +
                      "cameras/" + CamName(i) + ".yaml)";
      }
    }
    all.push_back(c.verdict);
  }
  if (cal->verdict.empty()) cal->verdict = VerdictOf(all, calibrated >= 2);
}

// The cameras that did not pass, worst first: failures (uncalibrated ones

Page::Page(const ReportInputs& i, const ReportOptions& o) : in(i), opt(o), cal(i.calibration) {
  CompleteVerdicts(opt, &cal);
}

// Is the calibration frame the truth world (triangle) or the reference camera?
void PrepareTruth(Page* p) {
  const ReportTruth& tr = p->in.truth;
  if (!tr.has_cameras) return;
  if (p->cal.world_frame == "triangle") {
    p->calib_from_truth = Rigid3d();
  } else {
    // Calibration in the reference camera's frame: truth world -> reference camera.
    p->calib_from_truth = tr.cam_from_world[p->cal.reference_camera];
  }
  for (const Rigid3d& T : tr.cam_from_world)
    p->truth_centers.push_back(p->calib_from_truth * T.Center());
  p->truth_usable = true;
  const auto& cal = p->cal;
  std::vector<int> ids;
  for (int i = 0; i < cal.num_cameras; ++i)
    if (cal.cameras[i].calibrated) ids.push_back(i);
  if (ids.size() >= 3) {
    Eigen::Matrix3Xd src(3, ids.size()), dst(3, ids.size());
    for (size_t k = 0; k < ids.size(); ++k) {
      src.col(k) = cal.cameras[ids[k]].cam_from_world.Center();
      dst.col(k) = p->truth_centers[ids[k]];
    }
    const Eigen::Matrix4d T = Eigen::umeyama(src, dst, false);
    if (T.allFinite()) {
      p->aligned_error.assign(cal.num_cameras, -1);
      for (int i : ids)
        p->aligned_error[i] = (T.topLeftCorner<3, 3>() * cal.cameras[i].cam_from_world.Center() +
                               T.topRightCorner<3, 1>() - p->truth_centers[i])
                                  .norm();
    }
  }
}

}  // namespace report_internal
}  // namespace vsn
