// The rejected-outlier section: counts per camera, stretches of the wave, the list.
#include <algorithm>
#include <map>
#include <set>

#include "host/lib/report/report_page.h"

namespace vsn {
namespace report_internal {

void OutlierSection(Page* p) {
  const auto& cal = p->cal;
  std::string& h = p->html;
  h += "<section id=\"outliers\"><h2>Rejected outliers</h2>\n";
  if (!cal.has_outliers) {
    p->Note("calibration.yaml lists no rejected outliers (key rejected_outliers).");
    h += "</section>\n";
    return;
  }
  if (cal.outliers.empty()) {
    h += "<p class=\"good\">None rejected.</p></section>\n";
    return;
  }
  std::vector<ReportOutlier> o = cal.outliers;
  std::sort(o.begin(), o.end(), [](const ReportOutlier& a, const ReportOutlier& b) {
    return a.frame < b.frame || (a.frame == b.frame && a.camera < b.camera);
  });
  std::map<int, int> per_cam;
  for (const auto& x : o) ++per_cam[x.camera];
  h += "<p>" + std::to_string(o.size()) + " observation(s) rejected. Per camera: ";
  std::string list;
  for (const auto& pc : per_cam)
    list += (list.empty() ? "" : ", ") + CamName(pc.first) + " " + std::to_string(pc.second);
  h += list + ".</p>\n";
  // Stretches: runs of rejections with gaps of at most 10 frames.
  struct Stretch {
    int64_t first, last;
    int count;
    std::set<int> cams;
  };
  std::vector<Stretch> st;
  for (const auto& x : o) {
    if (st.empty() || x.frame - st.back().last > 10) st.push_back({x.frame, x.frame, 0, {}});
    st.back().last = x.frame;
    ++st.back().count;
    st.back().cams.insert(x.camera);
  }
  std::sort(st.begin(), st.end(),
            [](const Stretch& a, const Stretch& b) { return a.count > b.count; });
  h += "<h3>Stretches of the wave (most rejections first)</h3><table class=\"data\"><tr><th>frames"
       "</th><th>rejections</th><th>cameras</th></tr>\n";
  for (size_t k = 0; k < st.size() && k < 20; ++k) {
    std::string cams;
    for (int c : st[k].cams) cams += (cams.empty() ? "" : ", ") + CamName(c);
    h += "<tr><td class=\"num\">" + std::to_string(st[k].first) +
         (st[k].last != st[k].first ? "&#8211;" + std::to_string(st[k].last) : "") +
         "</td><td class=\"num\">" + std::to_string(st[k].count) + "</td><td>" + cams +
         "</td></tr>\n";
  }
  h += "</table>\n";
  const size_t limit = 2000;
  h += "<details><summary>All rejections by frame and camera" +
       (o.size() > limit ? " (first " + std::to_string(limit) + ")" : std::string()) +
       "</summary><table class=\"data compact\"><tr><th>frame</th><th>camera</th></tr>\n";
  for (size_t k = 0; k < o.size() && k < limit; ++k)
    h += "<tr><td class=\"num\">" + std::to_string(o[k].frame) + "</td><td>" +
         CamName(o[k].camera) + "</td></tr>\n";
  h += "</table></details></section>\n";
}

}  // namespace report_internal
}  // namespace vsn
