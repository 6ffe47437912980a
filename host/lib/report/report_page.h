// The model the report's sections are drawn from (report_page.cc) and the
// sections, each appending one <section> to Page::html in its own file:
//   report_summary.cc       Summary: the verdict first, then the summary table
//   report_vision_graph.cc  VisionGraphSection: the graph and its matrices
//   report_layout.cc        LayoutSection: the cameras from above and from the side
//   report_camera_table.cc  CameraTable: one row per camera
//   report_camera_images.cc CameraImages: observations, coverage, residuals per image
//   report_histograms.cc    HistogramSection: residuals and wand-length errors
//   report_outliers.cc      OutlierSection: the rejected observations
//   report_history.cc       HistorySection: vsncal track's calibration-NNNN.yaml
//   report_bench.cc         BenchSection: the noise sweep of `make bench`
// report.cc puts them together into the page (RenderReportHtml). Internal to
// the report; its interface is report.h.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "host/lib/geometry/geometry.h"
#include "host/lib/report/report.h"
#include "host/lib/report/report_util.h"

namespace vsn {
namespace report_internal {

struct Page {
  const ReportInputs& in;
  const ReportOptions& opt;
  ReportCalibration cal;  // the file's, verdicts completed (CompleteVerdicts)
  ReportReconstruction rec;
  bool has_rec = false;
  // Truth camera centres in the calibration's frame (when known).
  std::vector<Eigen::Vector3d> truth_centers;
  // Rigid map from the truth world into the calibration frame.
  Rigid3d calib_from_truth;
  bool truth_usable = false;
  // Errors after the best rigid alignment of the calibrated centres onto the
  // true ones (Umeyama, no scale): the error of the camera network itself,
  // without that of the world frame. Empty with fewer than 3 cameras.
  std::vector<double> aligned_error;
  std::vector<std::string> notes;
  std::string html;

  // Copies the calibration and completes its verdicts (CompleteVerdicts).
  Page(const ReportInputs& i, const ReportOptions& o);

  void Note(const std::string& s) { html += "<p class=\"note\">" + Esc(s) + "</p>\n"; }
};

// Verdicts a file does not hold (written before them): an uncalibrated camera
// fails (the reader says so), a camera whose RMS is above worst_factor times
// the median warns; the whole by calibrate's rule (VerdictOf).
void CompleteVerdicts(const ReportOptions& opt, ReportCalibration* cal);

// The truth in the calibration's frame: truth_centers, calib_from_truth,
// aligned_error (when the dataset has simulator truth).
void PrepareTruth(Page* p);

void Summary(Page* p);
void VisionGraphSection(Page* p);
void LayoutSection(Page* p);
void CameraTable(Page* p);
void CameraImages(Page* p);
void HistogramSection(Page* p);
void OutlierSection(Page* p);
// Whether the page has a history section: generations found, the calibration
// is one, or a --calib-dir was given (then a note that it holds none).
bool HasHistory(const Page& p);
void HistorySection(Page* p);
void BenchSection(Page* p);

}  // namespace report_internal
}  // namespace vsn
