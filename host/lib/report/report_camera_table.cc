// The camera table section: one row per camera (status, model, RMS, position
// and its sigma, error against the truth, parent, flags).
#include <cmath>

#include "host/lib/report/report_page.h"

namespace vsn {
namespace report_internal {

void CameraTable(Page* p) {
  const auto& cal = p->cal;
  const int M = cal.num_cameras;
  std::string& h = p->html;
  // Errors against the truth are flagged relative to the noise: above 3x the
  // camera's own position sigma and twice the median error (never merely the
  // largest one).
  std::vector<double> terr(M, -1);
  std::vector<char> truth_flag(M, 0);
  if (p->truth_usable) {
    std::vector<double> all;
    for (int i = 0; i < M; ++i)
      if (cal.cameras[i].calibrated) {
        terr[i] = (cal.cameras[i].cam_from_world.Center() - p->truth_centers[i]).norm();
        all.push_back(terr[i]);
      }
    const double med = all.empty() ? 0 : Percentile(all, 0.5);
    for (int i = 0; i < M; ++i)
      truth_flag[i] = terr[i] > 0 && cal.cameras[i].has_position_std &&
                      terr[i] > 3 * cal.cameras[i].position_std.norm() && terr[i] > 2 * med;
  }
  // Residual RMS per camera from the re-triangulation.
  std::vector<std::vector<double>> res(M);
  if (p->has_rec)
    for (const auto& r : p->rec.residuals) res[r.camera].push_back(r.residual.norm());
  h += "<section id=\"cameras\"><h2>Cameras</h2>\n<div class=\"scroll\"><table "
       "class=\"data cams\">\n<tr><th>camera</th><th>status</th><th>model</th><th>obser&#173;"
       "vations</th><th>RMS (px)</th>";
  if (p->has_rec) h += "<th>re-triang. RMS (px)</th>";
  h += "<th>position x, y, z (m)</th><th>&#177; 1&#963; x, y, z (mm)</th>";
  if (p->truth_usable) h += "<th>true position (m)</th><th>error vs truth (mm)</th>";
  if (!p->aligned_error.empty()) h += "<th>after rigid alignment (mm)</th>";
  h += "<th>parent</th><th>flags</th></tr>\n";
  for (int i = 0; i < M; ++i) {
    const ReportCamera& c = cal.cameras[i];
    const std::string cls = !c.calibrated ? "uncal" : c.verdict != "pass" ? "worst" : "";
    h += "<tr" + (cls.empty() ? std::string() : " class=\"" + cls + "\"") + "><td><b>" +
         CamName(i) + "</b>" + (i == cal.reference_camera ? " (ref)" : "") + "</td>";
    h += c.calibrated ? "<td class=\"good\">calibrated</td>"
                      : "<td class=\"reason\"><span class=\"bad\">NOT CALIBRATED</span><br>" +
                            Esc(c.reason) + "</td>";
    h += "<td class=\"nowrap\">" +
         (c.has_intrinsics
              ? std::string(CameraModelName(c.camera.model)) + " " +
                    std::to_string(c.camera.width) + "&#215;" + std::to_string(c.camera.height)
              : std::string("&#8212;")) +
         "</td>";
    h += "<td class=\"num\">" + (c.observations >= 0 ? std::to_string(c.observations) : "&#8212;") +
         "</td>";
    h += "<td class=\"num\">" + (c.reprojection_rms >= 0 ? Fmt(c.reprojection_rms, 4) : "&#8212;") +
         "</td>";
    if (p->has_rec)
      h += "<td class=\"num\">" + (res[i].empty() ? std::string("&#8212;") : Fmt(Rms(res[i]), 4)) +
           "</td>";
    if (c.calibrated) {
      const Eigen::Vector3d C = c.cam_from_world.Center();
      h += "<td class=\"num\">" + Fmt(C.x(), 3) + ", " + Fmt(C.y(), 3) + ", " + Fmt(C.z(), 3) +
           "</td>";
    } else {
      h += "<td>&#8212;</td>";
    }
    h += "<td class=\"num\">" +
         (c.has_position_std && c.calibrated
              ? Fmt(c.position_std.x() * 1000, 1) + ", " + Fmt(c.position_std.y() * 1000, 1) +
                    ", " + Fmt(c.position_std.z() * 1000, 1)
              : std::string("&#8212;")) +
         "</td>";
    if (p->truth_usable) {
      const Eigen::Vector3d T = p->truth_centers[i];
      h += "<td class=\"num\">" + Fmt(T.x(), 3) + ", " + Fmt(T.y(), 3) + ", " + Fmt(T.z(), 3) +
           "</td>";
      h += "<td class=\"num" + std::string(truth_flag[i] ? " hot" : "") + "\">" +
           (terr[i] >= 0 ? Fmt(terr[i] * 1000, 3) : "&#8212;") + "</td>";
      if (!p->aligned_error.empty())
        h += "<td class=\"num\">" +
             (p->aligned_error[i] >= 0 ? Fmt(p->aligned_error[i] * 1000, 3) : "&#8212;") + "</td>";
    }
    h += "<td>" + (c.parent >= 0 ? CamName(c.parent) : c.parent == -1 ? "&#8212;" : "?") + "</td>";
    std::string flags;
    if (!c.calibrated) flags += "<span class=\"tag bad\">uncalibrated</span> ";
    if (c.calibrated && c.verdict != "pass")
      flags += "<span class=\"tag " + std::string(c.verdict == "fail" ? "bad" : "warn") + "\">" +
               Esc(c.verdict) + "</span> <span class=\"small\">" + Esc(c.next_step) + "</span> ";
    if (truth_flag[i]) flags += "<span class=\"tag warn\">error &gt; 3&#963;</span> ";
    h += "<td>" + flags + "</td></tr>\n";
  }
  h += "</table></div>\n<p class=\"small\">Reprojection RMS is the RMS of the 2-D distance "
       "&#8214;p &#8722; p&#770;&#8214; over the camera's marker observations (from "
       "calibration.yaml). ";
  if (p->has_rec)
    h += "&#8220;Re-triangulated&#8221; recomputes it here by triangulating the wand markers from "
         "the calibrated cameras (no labels), so it can differ slightly. ";
  h += "Flagged and highlighted: the cameras calibrate did not pass (its verdict: RMS against "
       "the median relative to the noise, pairwise fits against the others'), and errors "
       "against the truth above 3&#215; the camera's position &#963; and twice the median "
       "error. A clean calibration has no flag.";
  if (p->truth_usable && cal.world_frame != "triangle")
    h += " Truth is expressed in the reference camera's true frame for the comparison.";
  h += "</p>\n";
  if (!p->truth_usable && p->in.has_dataset)
    p->Note("no simulator truth (truth/cameras.yaml) in the dataset: no error against truth.");
  h += "</section>\n";
}

}  // namespace report_internal
}  // namespace vsn
