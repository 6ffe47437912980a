// The history section: the calibration-NNNN.yaml `vsncal track` wrote (a
// camera recovered after a bump, or corrected by --refine-continuously),
// each with its generation, board time, changed cameras and how far each of
// them moved against the generation before.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <map>

#include <Eigen/Geometry>

#include "host/lib/report/report_page.h"
#include "host/lib/util/path_util.h"

namespace vsn {
namespace report_internal {

namespace {

// Rotation (deg) and centre move (mm) of a camera between two poses.
std::string Move(const Rigid3d& from, const Rigid3d& to) {
  const double deg =
      Eigen::AngleAxisd(to.rotation * from.rotation.conjugate()).angle() * 180 / M_PI;
  const double mm = (to.Center() - from.Center()).norm() * 1000;
  return Fmt(std::abs(deg), 3) + "&#176;, " + Fmt(mm, 1) + " mm";
}

// The board time as UTC when it looks like Unix time (after 2001), else "".
std::string Utc(int64_t t_us) {
  if (t_us < 1000000000LL * 1000000) return "";
  const std::time_t t = static_cast<std::time_t>(t_us / 1000000);
  std::tm tm{};
  char s[32] = "";
  if (!gmtime_r(&t, &tm) || !std::strftime(s, sizeof s, "%Y-%m-%d %H:%M:%S", &tm)) return "";
  char ms[8];
  std::snprintf(ms, sizeof ms, ".%03d", static_cast<int>(t_us / 1000 % 1000));
  return std::string(s) + ms + " UTC";
}

}  // namespace

bool HasHistory(const Page& p) {
  return !p.in.history.empty() || p.in.calibration.generation >= 0 || p.in.history_dir_given;
}

void HistorySection(Page* p) {
  const ReportInputs& in = p->in;
  std::string& h = p->html;
  h += "<section id=\"history\"><h2>Calibration history</h2>\n";
  if (in.history.empty()) {
    p->Note("no calibration-NNNN.yaml in " + in.history_dir +
            " (vsncal track writes one at every change of the calibration, into its --calib-dir;"
            " give that folder with --calib-dir).");
    h += "</section>\n";
    return;
  }
  // The base of the first generation's moves: the report's calibration when
  // it is not a generation itself (the file vsncal track started from).
  const bool base = in.calibration.generation < 0;
  const int64_t t0 = in.history.front().calibration.t_realtime_us;
  h += "<p>" + std::to_string(in.history.size()) + " generation(s) written by vsncal track in " +
       Esc(in.history_dir) +
       ": a camera recovered after a bump, or corrected by the continuous refinement. Each "
       "changed camera's move is against the generation before" +
       (base ? std::string(" (the first's against ") + Esc(in.calibration_path) + ")" : "") +
       ".</p>\n<div class=\"scroll\"><table class=\"data\"><tr><th>file</th><th>generation</th>"
       "<th>t_realtime_us</th><th>since the first</th><th>changed cameras</th><th>their move "
       "(rotation, centre)</th></tr>\n";
  const ReportCalibration* prev = base ? &in.calibration : nullptr;
  std::map<int, int> changes;  // per camera
  for (const ReportGeneration& g : in.history) {
    const ReportCalibration& c = g.calibration;
    const bool shown = SamePath(g.path, in.calibration_path);
    std::string cams, moves;
    for (int cam : c.changed_cameras) {
      changes[cam]++;
      cams += (cams.empty() ? "" : ", ") + CamName(cam);
      std::string m = "n/a";
      if (prev && cam < prev->num_cameras && cam < c.num_cameras && prev->cameras[cam].has_pose &&
          c.cameras[cam].has_pose)
        m = Move(prev->cameras[cam].cam_from_world, c.cameras[cam].cam_from_world);
      moves += (moves.empty() ? "" : "; ") + CamName(cam) + " " + m;
    }
    h += std::string("<tr") + (shown ? " class=\"worst\"" : "") + "><td class=\"nowrap\">" +
         Esc(g.path.substr(g.path.find_last_of('/') + 1)) +
         (shown ? " <span class=\"tag warn\">this report</span>" : "") + "</td><td class=\"num\">" +
         (c.generation >= 0 ? std::to_string(c.generation) : "n/a") + "</td><td class=\"num\">" +
         std::to_string(c.t_realtime_us) +
         (Utc(c.t_realtime_us).empty()
              ? ""
              : "<br><span class=\"small\">" + Utc(c.t_realtime_us) + "</span>") +
         "</td><td class=\"num\">+" + Fmt(static_cast<double>(c.t_realtime_us - t0) / 1e6, 2) +
         " s</td><td>" + (cams.empty() ? "none listed" : cams) + "</td><td>" +
         (moves.empty() ? "" : moves) + "</td></tr>\n";
    prev = &c;
  }
  h += "</table></div>\n";
  // Per camera: how often it changed and its whole move, first to last.
  const ReportCalibration& first = base ? in.calibration : in.history.front().calibration;
  const ReportCalibration& last = in.history.back().calibration;
  std::string per;
  for (const auto& pc : changes) {
    const int cam = pc.first;
    std::string m;
    if (cam < first.num_cameras && cam < last.num_cameras && first.cameras[cam].has_pose &&
        last.cameras[cam].has_pose)
      m = ", " + Move(first.cameras[cam].cam_from_world, last.cameras[cam].cam_from_world) +
          " in all";
    per += (per.empty() ? "" : "; ") + CamName(cam) + " " + std::to_string(pc.second) +
           " change(s)" + m;
  }
  if (!per.empty()) h += "<p>Per camera: " + per + ".</p>\n";
  h += "</section>\n";
}

}  // namespace report_internal
}  // namespace vsn
