// The summary section: calibrate's verdict first (the whole, then the cameras
// that did not pass, worst first, each with its next step), then the summary
// table, the cameras not calibrated and the notes on the inputs.
#include <algorithm>
#include <cctype>
#include <cmath>

#include "host/lib/report/report_page.h"

namespace vsn {
namespace report_internal {

namespace {

std::vector<int> WorstFirst(const ReportCalibration& cal) {
  std::vector<int> out;
  for (int i = 0; i < cal.num_cameras; ++i)
    if (cal.cameras[i].verdict != "pass") out.push_back(i);
  auto rank = [&](int i) {
    const ReportCamera& c = cal.cameras[i];
    return c.verdict == "fail" ? (c.calibrated ? 1 : 0) : 2;
  };
  std::stable_sort(out.begin(), out.end(), [&](int a, int b) {
    if (rank(a) != rank(b)) return rank(a) < rank(b);
    return cal.cameras[a].reprojection_rms > cal.cameras[b].reprojection_rms;
  });
  return out;
}

}  // namespace

void Summary(Page* p) {
  const auto& cal = p->cal;
  int ok = 0;
  for (const auto& c : cal.cameras) ok += c.calibrated;
  std::string& h = p->html;
  h += "<section id=\"summary\"><h2>Summary</h2>\n";
  // The verdict first: the whole, then the cameras that did not pass, worst
  // first, each with what to do.
  const std::vector<int> worst = WorstFirst(cal);
  const std::string verdict = cal.verdict.empty() ? "poor" : cal.verdict;
  std::string upper = verdict;
  for (char& ch : upper) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
  h += "<div class=\"verdict " + Esc(verdict) + "\" id=\"verdict\"><b>Verdict: " + Esc(upper) +
       "</b> &#8212; ";
  if (worst.empty()) {
    h += "every camera passed (" + std::to_string(cal.num_cameras) + " of " +
         std::to_string(cal.num_cameras) + ")";
  } else {
    int fails = 0;
    for (int i : worst) fails += cal.cameras[i].verdict == "fail";
    h += std::to_string(cal.num_cameras - static_cast<int>(worst.size())) + " of " +
         std::to_string(cal.num_cameras) + " cameras passed, " + std::to_string(fails) +
         " failed, " + std::to_string(worst.size() - fails) + " with a warning";
  }
  if (!cal.verdict_in_file) h += " <span class=\"muted\">(derived here: not in the file)</span>";
  h += "\n";
  if (!worst.empty()) {
    h += "<ol class=\"next\">";
    for (int i : worst) {
      const ReportCamera& c = cal.cameras[i];
      h += "<li><span class=\"tag " + std::string(c.verdict == "fail" ? "bad" : "warn") + "\">" +
           Esc(c.verdict) + "</span> <b>" + CamName(i) + "</b>: " +
           Esc(c.next_step.empty() ? std::string("no next step in the file") : c.next_step) +
           "</li>";
    }
    h += "</ol>";
  }
  h += "</div>\n<table class=\"kv\">\n";
  auto row = [&](const std::string& k, const std::string& v, const std::string& cls = "") {
    h += "<tr><th>" + k + "</th><td" + (cls.empty() ? "" : " class=\"" + cls + "\"") + ">" + v +
         "</td></tr>\n";
  };
  row("calibration", "<code>" + Esc(p->in.calibration_path) + "</code>");
  row("dataset", p->in.has_dataset ? "<code>" + Esc(p->in.dataset_dir) + "</code>"
                                   : "<span class=\"muted\">none given</span>");
  row("cameras", std::to_string(ok) + " of " + std::to_string(cal.num_cameras) + " calibrated",
      ok == cal.num_cameras ? "good" : "bad");
  row("reference camera", CamName(cal.reference_camera));
  row("world frame", cal.world_frame == "triangle" ? "floor triangle (metres, z up)"
                     : cal.world_frame == "reference_camera"
                         ? "the reference camera's frame (metres; x right, y down, z forward)"
                         : Esc(cal.world_frame.empty() ? "not stated" : cal.world_frame));
  row("reprojection RMS", cal.reprojection_rms >= 0
                              ? Fmt(cal.reprojection_rms, 4) +
                                    " px (2-D distance; per coordinate " +
                                    Fmt(cal.reprojection_rms / std::sqrt(2.0), 4) + " px)"
                              : "<span class=\"muted\">not in the file</span>");
  row("wand length RMS (&#949;<sub>d</sub>)", cal.wand_length_rms >= 0
                                                  ? Fmt(cal.wand_length_rms * 1000, 3) + " mm"
                                                  : "<span class=\"muted\">not in the file</span>");
  if (p->has_rec) {
    std::vector<double> mags;
    for (const auto& r : p->rec.residuals) mags.push_back(r.residual.norm());
    row("re-triangulated here",
        std::to_string(p->rec.points.size()) + " markers in " +
            std::to_string(p->rec.frames_with_points) + " frames; residual RMS " +
            Fmt(Rms(mags), 4) + " px; wand length RMS " +
            (p->rec.wand_length_error.empty()
                 ? std::string("n/a")
                 : Fmt(Rms(p->rec.wand_length_error) * 1000, 3) + " mm over " +
                       std::to_string(p->rec.wand_length_error.size()) + " frames"));
  }
  if (p->truth_usable) {
    std::vector<double> errs;
    for (int i = 0; i < cal.num_cameras; ++i)
      if (cal.cameras[i].calibrated)
        errs.push_back((cal.cameras[i].cam_from_world.Center() - p->truth_centers[i]).norm());
    if (!errs.empty())
      row("camera centres vs truth",
          "RMS " + Fmt(Rms(errs) * 1000, 3) + " mm, max " +
              Fmt(*std::max_element(errs.begin(), errs.end()) * 1000, 3) + " mm");
    std::vector<double> al;
    for (double e : p->aligned_error)
      if (e >= 0) al.push_back(e);
    if (!al.empty())
      row("&#8230; after rigid alignment",
          "RMS " + Fmt(Rms(al) * 1000, 3) + " mm, max " +
              Fmt(*std::max_element(al.begin(), al.end()) * 1000, 3) +
              " mm (the network's own error, without the world frame's)");
  }
  for (const auto& e : cal.extra_summary) row(Esc(e.first), Esc(e.second));
  h += "</table>\n";
  std::vector<std::string> bad;
  for (int i = 0; i < cal.num_cameras; ++i)
    if (!cal.cameras[i].calibrated) bad.push_back(CamName(i) + ": " + cal.cameras[i].reason);
  if (!bad.empty()) {
    h += "<div class=\"alert\"><b>Not calibrated:</b><ul>";
    for (const auto& b : bad) h += "<li>" + Esc(b) + "</li>";
    h += "</ul></div>\n";
  }
  std::vector<std::string> notes = p->in.notes;
  notes.insert(notes.end(), cal.notes.begin(), cal.notes.end());
  if (!notes.empty()) {
    h += "<details class=\"notes\"><summary>" + std::to_string(notes.size()) +
         " note(s) on the inputs</summary><ul>";
    for (const auto& n : notes) h += "<li>" + Esc(n) + "</li>";
    h += "</ul></details>\n";
  }
  h += "</section>\n";
}

}  // namespace report_internal
}  // namespace vsn
