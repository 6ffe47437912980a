// The report as a whole: the inputs read and checked (WriteReport,
// DatasetMatchesCalibration), the page's frame and style and its sections in
// order (RenderReportHtml). The parts: report_read.cc (calibration.yaml,
// truth), report_reconstruct.cc (the re-triangulation), report_json.cc (the
// bench file), report_page.cc (the page model) and one file per section (see
// report_page.h).
#include "host/lib/report/report.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <dirent.h>

#include "host/lib/util/io_util.h"
#include "host/lib/report/report_page.h"

namespace vsn {

using report_internal::CamName;
using report_internal::Esc;

namespace {

const char* kCss = R"CSS(
:root { color-scheme: light; }
body { font-family: "DejaVu Sans", "Liberation Sans", Arial, Helvetica, sans-serif; margin: 0;
  background: #f3f5f8; color: #1b2a41; font-size: 14px; line-height: 1.45; }
header { background: #1b2a41; color: #fff; padding: 16px 28px; }
header h1 { margin: 0; font-size: 22px; }
header p { margin: 4px 0 0; color: #c9d3e0; font-size: 12.5px; }
nav { padding: 8px 28px; background: #e4e9f0; font-size: 13px; }
nav a { margin-right: 14px; color: #1f4e9c; text-decoration: none; }
main { padding: 8px 28px 40px; max-width: 1240px; }
section { background: #fff; border-radius: 8px; padding: 12px 20px 16px; margin: 16px 0;
  box-shadow: 0 1px 3px rgba(0,0,0,.08); }
h2 { font-size: 18px; margin: 4px 0 10px; border-bottom: 2px solid #e4e9f0; padding-bottom: 4px; }
h3 { font-size: 14px; margin: 8px 0 6px; }
.row { display: flex; flex-wrap: wrap; gap: 16px; align-items: flex-start; }
.panel { flex: 1 1 540px; min-width: 0; }
svg.fig { max-width: 100%; height: auto; display: block; }
.cards { display: flex; flex-wrap: wrap; gap: 14px; }
.card { width: 340px; border: 1px solid #dde3ea; border-radius: 6px; padding: 8px 10px; background: #fff; }
.card h3 { margin: 0 0 6px; }
.card.uncal { border: 2px solid #c62828; background: #fff6f6; }
table { border-collapse: collapse; }
table.kv th { text-align: left; padding: 3px 14px 3px 0; color: #556; font-weight: normal; }
table.kv td { padding: 3px 0; }
table.data th, table.data td { border: 1px solid #dde3ea; padding: 4px 8px; }
table.data th { background: #eef2f7; font-size: 12.5px; }
table.data tr.uncal td { background: #fde8e8; }
table.data tr.worst td { background: #fff4d6; }
.verdict { padding: 8px 14px; margin: 4px 0 12px; border-radius: 4px; font-size: 15px; }
.verdict.good { background: #e6f4ea; border-left: 6px solid #2e7d32; }
.verdict.usable { background: #fff8e1; border-left: 6px solid #f0a020; }
.verdict.poor { background: #fde8e8; border-left: 6px solid #c62828; }
.verdict ol { margin: 6px 0 2px; font-size: 13.5px; }
table.compact td { padding: 1px 8px; }
table.matrix th, table.matrix td { border: 1px solid #dde3ea; padding: 2px 5px; font-size: 11.5px;
  text-align: right; font-variant-numeric: tabular-nums; }
table.matrix th { background: #eef2f7; }
td.inf { background: #f3d1d1; color: #a11; font-weight: bold; text-align: center; }
td.skip { background: #eceef1; color: #667; font-style: italic; text-align: center; }
td.diag { background: #f0f0f0; color: #aaa; text-align: center; }
td.tree { font-weight: bold; outline: 2px solid #1f4e9c; outline-offset: -2px; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td.hot { background: #ffd8b0; font-weight: bold; }
td.reason { max-width: 220px; font-size: 12px; }
td.nowrap { white-space: nowrap; }
table.cams { font-size: 13px; }
table.cams th { font-size: 12px; }
.good { color: #2e7d32; }
.bad { color: #c62828; font-weight: bold; }
.muted { color: #889; }
.note { color: #6b5b00; background: #fff9e0; border-left: 4px solid #e0c050; padding: 4px 10px; margin: 6px 0; }
.alert { background: #fde8e8; border-left: 5px solid #c62828; padding: 6px 12px; margin: 8px 0; }
.alert ul { margin: 4px 0; }
.tag { display: inline-block; padding: 0 6px; border-radius: 8px; font-size: 11.5px; }
.tag.bad { background: #c62828; color: #fff; }
.tag.warn { background: #f0a020; color: #fff; }
.small { font-size: 12px; color: #445; }
.scroll { overflow-x: auto; }
details.notes { margin: 8px 0; font-size: 12.5px; }
code { background: #eef2f7; padding: 0 4px; border-radius: 3px; }
)CSS";

}  // namespace

bool DatasetMatchesCalibration(const ReportCalibration& calib, const Dataset& dataset,
                               const std::string& dataset_dir, const std::string& calib_path,
                               std::string* why) {
  const int m = static_cast<int>(dataset.cameras.size());
  if (m != calib.num_cameras) {
    if (why)
      *why = dataset_dir + ": " + std::to_string(m) + " cameras, " + calib_path + " has " +
             std::to_string(calib.num_cameras) + ": a dataset of another network";
    return false;
  }
  for (int i = 0; i < m; ++i) {
    const ReportCamera& c = calib.cameras[i];
    const Camera& d = dataset.cameras[i];
    if (c.has_intrinsics && (c.camera.width != d.width || c.camera.height != d.height)) {
      if (why)
        *why = dataset_dir + ": " + CamName(i) + " is " + std::to_string(d.width) + "x" +
               std::to_string(d.height) + ", " + calib_path + " says " +
               std::to_string(c.camera.width) + "x" + std::to_string(c.camera.height) +
               ": a dataset of another network";
      return false;
    }
  }
  return true;
}

namespace {

// "vsncal report: <stage> (<seconds> s)" on stderr after each stage, when on.
class Progress {
 public:
  explicit Progress(bool on) : on_(on), last_(std::chrono::steady_clock::now()) {}
  void Done(const std::string& stage) {
    const auto now = std::chrono::steady_clock::now();
    if (on_)
      std::fprintf(stderr, "vsncal report: %s (%.2f s)\n", stage.c_str(),
                   std::chrono::duration<double>(now - last_).count());
    last_ = now;
  }
  void Restart() { last_ = std::chrono::steady_clock::now(); }

 private:
  bool on_;
  std::chrono::steady_clock::time_point last_;
};

}  // namespace

std::string RenderReportHtml(const ReportInputs& in, const ReportOptions& opt) {
  using namespace report_internal;
  Progress progress(opt.progress);
  Page p(in, opt);
  PrepareTruth(&p);
  if (in.has_dataset) {
    p.rec = ReconstructForReport(in.calibration, in.dataset, opt);
    p.has_rec = !p.rec.residuals.empty();
    progress.Done("re-triangulated " + std::to_string(p.rec.points.size()) + " wand markers in " +
                  std::to_string(p.rec.frames_with_points) + " frames");
  }
  const std::string title = opt.title.empty() ? "vsncal calibration report" : opt.title;
  char when[64] = "";
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  if (gmtime_r(&now, &tm)) std::strftime(when, sizeof when, "%Y-%m-%d %H:%M UTC", &tm);
  std::string& h = p.html;
  h += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
       "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>" +
       Esc(title) + "</title>\n<style>" + kCss + "</style>\n</head>\n<body>\n<header><h1>" +
       Esc(title) + "</h1><p>" + Esc(in.calibration_path) + " &#183; " +
       std::to_string(in.calibration.num_cameras) + " cameras &#183; generated " + when +
       " by vsncal report</p></header>\n"
       "<nav><a href=\"#summary\">summary</a><a href=\"#graph\">vision graph</a>"
       "<a href=\"#layout\">layout</a><a href=\"#cameras\">cameras</a><a href=\"#images\">images"
       "</a><a href=\"#histograms\">histograms</a><a href=\"#outliers\">outliers</a>" +
       std::string(HasHistory(p) ? "<a href=\"#history\">history</a>" : "") +
       std::string(opt.developer ? "<a href=\"#sweep\">noise sweep</a>" : "") + "</nav>\n<main>\n";
  Summary(&p);
  progress.Done("summary: verdict " + (p.cal.verdict.empty() ? "poor" : p.cal.verdict));
  VisionGraphSection(&p);
  progress.Done("vision graph");
  LayoutSection(&p);
  progress.Done("camera layout");
  CameraTable(&p);
  progress.Done("camera table");
  CameraImages(&p);
  progress.Done("camera images (" + std::to_string(in.calibration.num_cameras) + ")");
  HistogramSection(&p);
  progress.Done("histograms");
  OutlierSection(&p);
  progress.Done("outliers");
  if (HasHistory(p)) {
    HistorySection(&p);
    progress.Done("history (" + std::to_string(in.history.size()) + " generations)");
  }
  if (opt.developer) {
    BenchSection(&p);
    progress.Done("noise sweep");
  }
  h += "</main>\n</body>\n</html>\n";
  return h;
}

namespace {

std::string FindBenchJson() {
  const std::string dir = "build/bench";
  if (FileExists(dir + "/calibrate_noise.json")) return dir + "/calibrate_noise.json";
  std::vector<std::string> found;
  if (DIR* d = opendir(dir.c_str())) {
    while (const dirent* e = readdir(d)) {
      const std::string n = e->d_name;
      if (n.size() > 5 && n.compare(n.size() - 5, 5, ".json") == 0 &&
          n.find("noise") != std::string::npos)
        found.push_back(dir + "/" + n);
    }
    closedir(d);
  }
  std::sort(found.begin(), found.end());
  return found.empty() ? "" : found[0];
}

}  // namespace

bool WriteReport(const std::string& calibration_yaml, const std::string& dataset_dir,
                 const std::string& out_html, std::string* error, const ReportOptions& options) {
  Progress progress(options.progress);
  ReportInputs in;
  in.calibration_path = calibration_yaml;
  if (!ReadCalibrationForReport(calibration_yaml, &in.calibration, error)) return false;
  progress.Done("read " + calibration_yaml);
  if (!dataset_dir.empty()) {
    in.dataset_dir = dataset_dir;
    std::string why;
    if (ReadDataset(dataset_dir, &in.dataset, &why)) {
      if (!DatasetMatchesCalibration(in.calibration, in.dataset, dataset_dir, calibration_yaml,
                                     error))
        return false;
      in.has_dataset = true;
      ReadTruthForReport(dataset_dir + "/truth", in.calibration.num_cameras, &in.truth, &in.notes);
      progress.Done("read " + dataset_dir + " (" + std::to_string(in.dataset.blobs.size()) +
                    " blobs)");
    } else {
      in.notes.push_back("dataset not used: " + why);
    }
  }
  // vsncal track's generations: in --calib-dir, else beside the calibration.
  in.history_dir_given = !options.calib_dir.empty();
  if (in.history_dir_given) {
    in.history_dir = options.calib_dir;
  } else {
    const size_t slash = calibration_yaml.find_last_of('/');
    in.history_dir =
        slash == std::string::npos ? "." : calibration_yaml.substr(0, std::max<size_t>(slash, 1));
  }
  ReadCalibrationHistory(in.history_dir, &in.history, &in.notes);
  if (!in.history.empty())
    progress.Done("read " + std::to_string(in.history.size()) + " calibration-NNNN.yaml in " +
                  in.history_dir);
  if (options.developer)
    in.bench_path = options.bench_json.empty() ? FindBenchJson() : options.bench_json;
  if (!in.bench_path.empty()) {
    std::string why;
    if (!ReadWholeFile(in.bench_path, &in.bench_json, &why)) {
      in.notes.push_back("noise sweep not shown: " + why);
      in.bench_path.clear();
    }
  }
  const std::string html = RenderReportHtml(in, options);
  progress.Restart();
  if (!AtomicWriteFile(out_html, html, error)) return false;
  progress.Done("wrote " + out_html + " (" + std::to_string(html.size() / 1024) + " kB)");
  return true;
}

}  // namespace vsn
