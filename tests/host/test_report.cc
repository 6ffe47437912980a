// vsncal report: the SVG writer's escaping, the tolerant calibration.yaml
// reader, the label-free re-triangulation behind the residuals (exact on
// noise-free data, sigma-sized on noisy data), the page with an uncalibrated
// camera, a calibration with only num_cameras, the noise-sweep panel, and bad
// inputs (nothing written).
//
// `test_report --write-sample DIR [PRESET]` writes the sample (a simulated ring dataset
// with truth, and a calibration.yaml made from the truth with cam3 failed) for
// tests/host/test_report_browser.sh; `test_report --png-colors FILE` prints
// the PNG's width, height and number of distinct colours (its screenshot check).
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <set>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "host/lib/io/calibration_io.h"
#include "host/lib/util/io_util.h"
#include "host/lib/calib/pairwise.h"
#include "host/lib/report/report.h"
#include "host/lib/report/svg.h"
#include "tools/vsnsim/sim.h"

#include "tests/cmocka_cxx.h"  // last

namespace {

// A temporary folder, removed when the test returns (a failing test's stays).
struct TempDir {
  std::string path;
  TempDir() {
    char tmpl[] = "/tmp/vsn_report_XXXXXX";
    const char* d = mkdtemp(tmpl);
    assert_non_null(d);
    path = d;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  operator const std::string&() const { return path; }
  std::string operator+(const char* s) const { return path + s; }
};

bool Contains(const std::string& s, const std::string& what) {
  return s.find(what) != std::string::npos;
}

// Writes a calibration.yaml from the simulator truth: every camera at its
// true pose (so world_frame = triangle), `failed` marked calibrated: 0, a
// vision graph with INF entries, Dijkstra parents and two rejected outliers.
void WriteCalibrationFromTruth(const std::string& path, const vsn::sim::SimResult& sim, int failed,
                               bool extras) {
  const int M = static_cast<int>(sim.dataset.cameras.size());
  cv::FileStorage fs(
      ".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  fs << "num_cameras" << M << "reference_camera" << 0 << "world_frame"
     << "triangle"
     << "reprojection_rms" << 0.7 << "wand_length_rms" << 0.0008;
  for (int i = 0; i < M; ++i) {
    const vsn::Camera& c = sim.dataset.cameras[i];
    fs << ("cam" + std::to_string(i)) << "{";
    fs << "image_width" << c.width << "image_height" << c.height << "distortion_model"
       << vsn::CameraModelName(c.model);
    cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
    K.at<double>(0, 0) = c.params[0];
    K.at<double>(1, 1) = c.params[1];
    K.at<double>(0, 2) = c.params[2];
    K.at<double>(1, 2) = c.params[3];
    fs << "camera_matrix" << K;
    cv::Mat d(static_cast<int>(c.params.size()) - 4, 1, CV_64F);
    for (int k = 0; k < d.rows; ++k) d.at<double>(k) = c.params[4 + k];
    fs << "distortion_coefficients" << d;
    if (i == failed) {
      fs << "calibrated" << 0 << "reason"
         << "not connected in the vision graph <&> (12 common frames, need 15)";
    } else {
      const vsn::Rigid3d& T = sim.truth.cam_from_world[i];
      cv::Mat R(3, 3, CV_64F), t(3, 1, CV_64F);
      const Eigen::Matrix3d Re = T.R();
      for (int r = 0; r < 3; ++r) {
        t.at<double>(r) = T.translation[r];
        for (int k = 0; k < 3; ++k) R.at<double>(r, k) = Re(r, k);
      }
      fs << "calibrated" << 1 << "R" << R << "t" << t;
      fs << "reprojection_rms" << 0.6 + 0.1 * i << "observations" << 1000 + 10 * i;
      cv::Mat s = (cv::Mat_<double>(3, 1) << 0.0004, 0.0005, 0.0009);
      fs << "position_std" << s;
      if (extras) fs << "parent" << (i == 0 ? -1 : (i == 1 ? 0 : i - 1 == failed ? 0 : i - 1));
    }
    fs << "}";
  }
  if (extras) {
    cv::Mat g(M, M, CV_64F, cv::Scalar(-1)), cf(M, M, CV_32S, cv::Scalar(0));
    for (int a = 0; a < M; ++a)
      for (int b = 0; b < M; ++b) {
        if (a == b || a == failed || b == failed) continue;
        if (std::abs(a - b) == 1 || std::abs(a - b) == M - 1 || (a + b) % 4 == 0) {
          g.at<double>(a, b) = 0.3 + 0.05 * (a + b);
          cf.at<int>(a, b) = 200 + a + b;
        }
      }
    fs << "vision_graph_rms" << g << "common_frames" << cf;
    cv::Mat out = (cv::Mat_<int>(3, 2) << 120, 2, 121, 2, 57, 1);
    fs << "rejected_outliers" << out;
  }
  std::string error;
  assert_true(vsn::AtomicWriteFile(path, fs.releaseAndGetString(), &error));
}

bool MakeSample(const std::string& dir, const std::string& spec, vsn::sim::SimResult* sim,
                int failed, bool extras) {
  vsn::sim::Scene scene;
  std::string error;
  if (!vsn::sim::PresetScene(spec, &scene, &error) || !vsn::sim::Simulate(scene, sim, &error) ||
      !vsn::WriteDataset(dir + "/dataset", sim->dataset, &error) ||
      !vsn::sim::WriteTruth(dir + "/dataset/truth", sim->truth, scene, &error)) {
    std::fprintf(stderr, "sample: %s\n", error.c_str());
    return false;
  }
  WriteCalibrationFromTruth(dir + "/calibration.yaml", *sim, failed, extras);
  return true;
}

void TestXmlEscape(void** state) {
  (void)state;
  assert_string_equal(vsn::XmlEscape("a<b>&\"c'").c_str(), "a&lt;b&gt;&amp;&quot;c&#39;");
  // Control characters dropped, tab and newline kept, valid UTF-8 kept, bad bytes '?'.
  assert_string_equal(vsn::XmlEscape(std::string("x\x01y\tz\n")).c_str(), "xy\tz\n");
  assert_string_equal(vsn::XmlEscape("\xc3\xa9").c_str(), "\xc3\xa9");
  assert_string_equal(vsn::XmlEscape("\xff\xc3").c_str(), "??");
  assert_string_equal(vsn::SvgNum(NAN).c_str(), "0");
  assert_string_equal(vsn::SvgNum(-0.0).c_str(), "0");
  assert_string_equal(vsn::SvgNum(12.5).c_str(), "12.5");
  assert_string_equal(vsn::SvgNum(3.0).c_str(), "3");
  vsn::Svg svg(10, 10);
  svg.Line(0, 0, NAN, 1, "");  // dropped
  svg.Text(1, 2, "<&>", vsn::Svg::Attr("fill", "a\"b"));
  const std::string s = svg.Str();
  assert_false(Contains(s, "<line"));
  assert_true(Contains(s, "&lt;&amp;&gt;"));
  assert_true(Contains(s, "fill=\"a&quot;b\""));
}

// Noise-free: the label-free triangulation finds the markers exactly.
void TestReconstructionExact(void** state) {
  (void)state;
  const TempDir dir;
  vsn::sim::SimResult sim;
  assert_true(MakeSample(dir, "ring:cameras=5,frames=150,seed=3,clean=1", &sim, -1, false));
  vsn::ReportCalibration cal;
  std::string error;
  assert_true(vsn::ReadCalibrationForReport(dir + "/calibration.yaml", &cal, &error));
  assert_int_equal(cal.num_cameras, 5);
  for (const auto& c : cal.cameras) assert_true(c.calibrated);
  const auto rec = vsn::ReconstructForReport(cal, sim.dataset, vsn::ReportOptions());
  assert_true(rec.residuals.size() > 0.9 * sim.dataset.blobs.size());
  double worst = 0;
  int bad = 0;
  for (const auto& r : rec.residuals) {
    worst = std::max(worst, r.residual.norm());
    bad += r.residual.norm() > 1e-3;
  }
  std::printf("exact ring: %zu residuals of %zu blobs, worst %.2g px, %d above 1e-3 px\n",
              rec.residuals.size(), sim.dataset.blobs.size(), worst, bad);
  assert_true(worst < 1e-3);  // float-rounded blobs
  assert_true(rec.wand_length_error.size() > 100);
  for (double e : rec.wand_length_error) assert_true(std::fabs(e) < 1e-4);
}

// Noisy: per-coordinate residual RMS below sigma (triangulated points absorb
// part of the noise) and not far below it.
void TestReconstructionNoisy(void** state) {
  (void)state;
  const TempDir dir;
  vsn::sim::SimResult sim;
  assert_true(
      MakeSample(dir, "ring:cameras=6,frames=150,seed=4,noise=0.5,spurious=0.02", &sim, -1, false));
  vsn::ReportCalibration cal;
  std::string error;
  assert_true(vsn::ReadCalibrationForReport(dir + "/calibration.yaml", &cal, &error));
  const auto rec = vsn::ReconstructForReport(cal, sim.dataset, vsn::ReportOptions());
  double s = 0;
  for (const auto& r : rec.residuals) s += r.residual.squaredNorm();
  const double per_coord = std::sqrt(s / (2.0 * rec.residuals.size()));
  std::printf("noisy ring: %zu residuals, per-coordinate RMS %.3f px (sigma 0.5)\n",
              rec.residuals.size(), per_coord);
  assert_true(per_coord < 0.5 && per_coord > 0.3);
}

void TestPageWithUncalibratedCamera(void** state) {
  (void)state;
  const TempDir dir;
  vsn::sim::SimResult sim;
  assert_true(MakeSample(dir, "ring:cameras=6,frames=200,seed=5,noise=0.3", &sim, 3, true));
  std::string error;
  vsn::ReportOptions opt;
  opt.bench_json = dir + "/missing.json";  // not there: noted, not fatal
  const std::string out = dir + "/report.html";
  assert_true(vsn::WriteReport(dir + "/calibration.yaml", dir + "/dataset", out, &error, opt));
  std::string html;
  assert_true(vsn::ReadWholeFile(out, &html, &error));
  assert_true(Contains(html, "<!DOCTYPE html>"));
  assert_true(Contains(html, "cam3 &#8212; NOT CALIBRATED"));
  assert_true(Contains(html, "not connected in the vision graph &lt;&amp;&gt;"));
  assert_true(Contains(html, "5 of 6 calibrated"));
  assert_true(Contains(html, "<td class=\"inf\">INF</td>"));
  assert_true(Contains(html, "error vs truth (mm)"));
  assert_true(Contains(html, "re-triangulated here"));
  assert_true(Contains(html, "Wand length error"));
  assert_true(Contains(html, "occluders") || Contains(html, "no occluders"));
  assert_true(Contains(html, "121"));  // an outlier frame
  // Self-contained: no scripts, nothing fetched.
  assert_false(Contains(html, "<script"));
  assert_false(Contains(html, "https://"));
  assert_false(Contains(html, "<link"));
  assert_false(Contains(html, "url("));
  size_t pos = 0;
  while ((pos = html.find("http://", pos)) != std::string::npos) {
    assert_true(html.compare(pos, 26, "http://www.w3.org/2000/svg") == 0);
    ++pos;
  }
  // The calibrated cameras' positions equal the truth: errors ~0 in the table.
  assert_true(Contains(html, "0.000</td>"));
}

void TestMinimalCalibration(void** state) {
  (void)state;
  const TempDir dir;
  std::string error;
  assert_true(vsn::AtomicWriteFile(dir + "/c.yaml", "%YAML:1.0\n---\nnum_cameras: 2\n", &error));
  vsn::ReportCalibration cal;
  assert_true(vsn::ReadCalibrationForReport(dir + "/c.yaml", &cal, &error));
  assert_int_equal(cal.num_cameras, 2);
  assert_false(cal.cameras[0].calibrated);
  assert_true(cal.notes.size() >= 4);
  // A dataset folder that does not exist is a note, not a failure.
  assert_true(vsn::WriteReport(dir + "/c.yaml", dir + "/nope", dir + "/r.html", &error));
  std::string html;
  assert_true(vsn::ReadWholeFile(dir + "/r.html", &html, &error));
  assert_true(Contains(html, "0 of 2 calibrated"));
  assert_true(Contains(html, "dataset not used"));
  assert_true(Contains(html, "no calibrated camera to draw"));
  assert_false(Contains(html, "Noise sweep"));  // developer material: only with --developer
}

void TestBadInput(void** state) {
  (void)state;
  const TempDir dir;
  std::string error;
  assert_false(vsn::WriteReport(dir + "/none.yaml", "", dir + "/r.html", &error));
  assert_true(Contains(error, "none.yaml"));
  assert_false(vsn::FileExists(dir + "/r.html"));
  assert_true(
      vsn::AtomicWriteFile(dir + "/bad.yaml", "%YAML:1.0\n---\nnum_cameras: [1,\n", &error));
  assert_false(vsn::WriteReport(dir + "/bad.yaml", "", dir + "/r.html", &error));
  assert_true(Contains(error, "bad.yaml"));
  assert_false(vsn::FileExists(dir + "/r.html"));
  assert_true(vsn::AtomicWriteFile(dir + "/nocams.yaml", "%YAML:1.0\n---\nfoo: 1\n", &error));
  assert_false(vsn::WriteReport(dir + "/nocams.yaml", "", dir + "/r.html", &error));
  assert_true(Contains(error, "num_cameras"));
  assert_false(vsn::FileExists(dir + "/r.html"));
  // Unwritable output.
  assert_true(vsn::AtomicWriteFile(dir + "/ok.yaml", "%YAML:1.0\n---\nnum_cameras: 1\n", &error));
  assert_false(vsn::WriteReport(dir + "/ok.yaml", "", dir + "/no/such/dir/r.html", &error));
}

void TestBenchSweep(void** state) {
  (void)state;
  const TempDir dir;
  std::string error;
  assert_true(vsn::AtomicWriteFile(dir + "/c.yaml", "%YAML:1.0\n---\nnum_cameras: 1\n", &error));
  assert_true(vsn::AtomicWriteFile(
      dir + "/noise.json",
      "{\"bench\": \"calibrate_noise\", \"sweep\": [\n"
      " {\"sigma_px\": 0.5, \"reprojection_rms_px\": 0.69, \"center_error_mm\": 0.8},\n"
      " {\"sigma_px\": 1.0, \"reprojection_rms_px\": 1.39, \"center_error_mm\": 1.6},\n"
      " {\"sigma_px\": 2.0, \"reprojection_rms_px\": 2.80, \"center_error_mm\": 3.3}]}\n",
      &error));
  vsn::ReportOptions opt;
  opt.bench_json = dir + "/noise.json";
  opt.developer = true;
  assert_true(vsn::WriteReport(dir + "/c.yaml", "", dir + "/r.html", &error, opt));
  std::string html;
  assert_true(vsn::ReadWholeFile(dir + "/r.html", &html, &error));
  assert_true(Contains(html, "reprojection_rms_px"));
  assert_true(Contains(html, "center_error_mm"));
  assert_true(Contains(html, "2.8000"));
  assert_true(Contains(html, "Table II"));
  // A broken JSON is a note.
  assert_true(vsn::AtomicWriteFile(dir + "/noise.json", "{\"sweep\": [", &error));
  assert_true(vsn::WriteReport(dir + "/c.yaml", "", dir + "/r.html", &error, opt));
  assert_true(vsn::ReadWholeFile(dir + "/r.html", &html, &error));
  assert_true(Contains(html, "no sweep found"));
}

// Pairs the partner limit skipped: written by calibration.yaml's writer in
// vision_graph.skipped_pairs and shown as skipped (grey), not as a red INF;
// a pair without an edge for another reason stays INF.
void TestSkippedPairsShownAsSkipped(void** state) {
  (void)state;
  const TempDir dir;
  const int m = 3;
  vsn::CalibrationResult r;
  r.num_cameras = m;
  r.cameras.resize(m);
  for (auto& c : r.cameras) {
    c.camera.model = vsn::CameraModelId::kPlumbBob;
    c.camera.width = 640;
    c.camera.height = 480;
    c.camera.params = {500, 500, 320, 240, 0, 0, 0, 0, 0};
    c.calibrated = true;
  }
  r.pairwise_rms = Eigen::MatrixXd::Constant(m, m, -1.0);
  r.pairwise_rms(0, 1) = r.pairwise_rms(1, 0) = 0.21;
  r.common_frames = Eigen::MatrixXi::Constant(m, m, 300);
  r.pair_why.assign(m * m, "");
  r.pair_why[0 * m + 2] = r.pair_why[2 * m + 0] =
      std::string(vsn::kSkippedPairWhy) + "not among the 12 pairs with most common frames";
  r.pair_why[1 * m + 2] = r.pair_why[2 * m + 1] = "pairwise RMS 9 px (limit 5)";
  std::string error;
  assert_true(vsn::WriteCalibration(dir + "/c.yaml", r, &error));
  std::string yaml;
  assert_true(vsn::ReadWholeFile(dir + "/c.yaml", &yaml, &error));
  assert_true(Contains(yaml, "skipped_pairs"));
  vsn::ReportCalibration cal;
  assert_true(vsn::ReadCalibrationForReport(dir + "/c.yaml", &cal, &error));
  assert_int_equal(cal.pair_skipped.rows(), m);
  assert_int_equal(cal.pair_skipped(0, 2), 1);
  assert_int_equal(cal.pair_skipped(2, 0), 1);
  assert_int_equal(cal.pair_skipped(1, 2), 0);
  assert_true(vsn::WriteReport(dir + "/c.yaml", "", dir + "/r.html", &error));
  std::string html;
  assert_true(vsn::ReadWholeFile(dir + "/r.html", &html, &error));
  const std::string skip = "<td class=\"skip\">skipped</td>", inf = "<td class=\"inf\">INF</td>";
  size_t n_skip = 0, n_inf = 0;
  for (size_t pos = 0; (pos = html.find(skip, pos)) != std::string::npos; ++pos) ++n_skip;
  for (size_t pos = 0; (pos = html.find(inf, pos)) != std::string::npos; ++pos) ++n_inf;
  std::printf("adjacency matrix: %zu skipped cells, %zu INF cells\n", n_skip, n_inf);
  assert_int_equal(n_skip, 2);  // (0,2) and (2,0)
  assert_int_equal(n_inf, 2);   // (1,2) and (2,1)
  assert_true(Contains(html, "not calibrated by design (1 pairs"));
}

// Developer material only on request: no noise sweep, no k-means++ rings by
// default, even with a bench JSON in the default place.
void TestDeveloperPanelsOnRequest(void** state) {
  (void)state;
  const TempDir dir;
  vsn::sim::SimResult sim;
  assert_true(MakeSample(dir, "ring:cameras=4,frames=150,seed=6,noise=0.3", &sim, -1, true));
  std::string error, html;
  const std::string out = dir + "/report.html";
  assert_true(vsn::WriteReport(dir + "/calibration.yaml", dir + "/dataset", out, &error));
  assert_true(vsn::ReadWholeFile(out, &html, &error));
  assert_false(Contains(html, "id=\"sweep\""));
  assert_false(Contains(html, "k-means++"));
  assert_true(Contains(html, "of them wand markers in"));
  vsn::ReportOptions opt;
  opt.developer = true;
  assert_true(vsn::WriteReport(dir + "/calibration.yaml", dir + "/dataset", out, &error, opt));
  assert_true(vsn::ReadWholeFile(out, &html, &error));
  assert_true(Contains(html, "id=\"sweep\""));
  assert_true(Contains(html, "k-means++"));
}

}  // namespace

int main(int argc, char** argv) {
  if ((argc == 3 || argc == 4) && !std::strcmp(argv[1], "--write-sample")) {
    vsn::sim::SimResult sim;
    const std::string dir = argv[2];
    std::string error;
    if (!vsn::MakeDirs(dir, &error)) {
      std::fprintf(stderr, "%s\n", error.c_str());
      return 1;
    }
    const std::string spec = argc == 4 ? argv[3] : "paper8:frames=600,noise=0.5,spurious=0.01";
    return MakeSample(dir, spec, &sim, 7, true) ? 0 : 1;
  }
  if (argc == 3 && !std::strcmp(argv[1], "--png-colors")) {
    const cv::Mat img = cv::imread(argv[2], cv::IMREAD_COLOR);
    if (img.empty()) {
      std::fprintf(stderr, "%s: cannot read as an image\n", argv[2]);
      return 1;
    }
    std::set<uint32_t> colors;
    for (int y = 0; y < img.rows; ++y)
      for (int x = 0; x < img.cols; ++x) {
        const cv::Vec3b p = img.at<cv::Vec3b>(y, x);
        colors.insert(p[0] | p[1] << 8 | p[2] << 16);
      }
    std::printf("%d %d %zu\n", img.cols, img.rows, colors.size());
    return 0;
  }
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(TestXmlEscape),
      cmocka_unit_test(TestReconstructionExact),
      cmocka_unit_test(TestReconstructionNoisy),
      cmocka_unit_test(TestPageWithUncalibratedCamera),
      cmocka_unit_test(TestMinimalCalibration),
      cmocka_unit_test(TestBadInput),
      cmocka_unit_test(TestBenchSweep),
      cmocka_unit_test(TestSkippedPairsShownAsSkipped),
      cmocka_unit_test(TestDeveloperPanelsOnRequest),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
