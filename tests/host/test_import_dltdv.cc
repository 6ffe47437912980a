// vsncal import dltdv's conversions on a hand-written DLTdv/easyWand recording
// with known values: every blob and point against the value worked out by
// hand for both --origin conventions (1-based pixels, bottom-left y flip),
// the profile's principal point and t1, the dataset folder written and read
// back, and bad inputs refused with the file and line.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <unistd.h>

#include "host/lib/dataset/dataset.h"
#include "host/lib/io/interop_dltdv.h"
#include "host/lib/util/io_util.h"
#include "tests/cmocka_cxx.h"  // last

namespace {

using vsn::DltdvOrigin;

const char* kProfile =
    "1 500 640 480 320.5 240.5 1 -0.1 0.01 0.001 0.002 0.0001\n"
    "2, 600, 800, 600, 400, 300, 1, 0, 0, 0, 0, 0\n";

const char* kWand =
    "pt1_cam1_X,pt1_cam1_Y,pt1_cam2_X,pt1_cam2_Y,pt2_cam1_X,pt2_cam1_Y,pt2_cam2_X,pt2_cam2_Y\n"
    "1,1,NaN,NaN,640,480,100.25,200.75\n"
    "NaN,NaN,NaN,NaN,NaN,NaN,NaN,NaN\n"
    "10.5,20.5,800,1,,,1.5,600\n";

const char* kBackground =
    "pt1_cam1_X,pt1_cam1_Y,pt1_cam2_X,pt1_cam2_Y,pt2_cam1_X,pt2_cam1_Y,pt2_cam2_X,pt2_cam2_Y\n"
    "5,6,7,8,NaN,NaN,9,10\n"
    "11,12,13,14,15,16,17,18\n";

struct Files {
  std::string dir;
  Files() {
    char tmpl[] = "/tmp/vsn_import_XXXXXX";
    assert_non_null(mkdtemp(tmpl));
    dir = tmpl;
  }
  ~Files() { std::system(("rm -rf '" + dir + "'").c_str()); }
  std::string Put(const std::string& name, const std::string& text) const {
    const std::string path = dir + "/" + name;
    FILE* f = std::fopen(path.c_str(), "w");
    assert_non_null(f);
    std::fputs(text.c_str(), f);
    std::fclose(f);
    return path;
  }
};

void ExpectNear(const Eigen::Vector2d& got, double u, double v) {
  if (std::abs(got.x() - u) > 1e-12 || std::abs(got.y() - v) > 1e-12) {
    std::printf("got (%.12g, %.12g), expected (%.12g, %.12g)\n", got.x(), got.y(), u, v);
    fail();
  }
}

struct Expected {
  int64_t frame;
  int camera;
  double u, v;
};

void CheckImport(DltdvOrigin origin, const std::vector<Expected>& blobs,
                 const std::vector<Expected>& points, double cy0, double cy1, double p1) {
  Files f;
  vsn::DltdvImportOptions o;
  o.wand_length = 0.2896;
  o.origin = origin;
  vsn::Dataset d;
  vsn::DltdvImportSummary s;
  std::string error;
  const bool ok = vsn::ImportDltdv(f.Put("w.csv", kWand), f.Put("p.txt", kProfile),
                                   f.Put("b.csv", kBackground), o, &d, &s, &error);
  if (!ok) std::printf("%s\n", error.c_str());
  assert_true(ok);
  assert_int_equal(d.cameras.size(), 2);
  // Profile: fx = fy = focal, principal point converted like the points.
  const auto& c0 = d.cameras[0].params;
  assert_true(d.cameras[0].model == vsn::CameraModelId::kPlumbBob);
  assert_true(c0[0] == 500 && c0[1] == 500 && c0[2] == 319.5 && c0[3] == cy0);
  assert_true(c0[4] == -0.1 && c0[5] == 0.01 && c0[6] == p1 && c0[7] == 0.002 && c0[8] == 0.0001);
  assert_true(d.cameras[1].width == 800 && d.cameras[1].height == 600);
  assert_true(d.cameras[1].params[2] == 399 && d.cameras[1].params[3] == cy1);
  assert_int_equal(d.blobs.size(), blobs.size());
  for (size_t i = 0; i < blobs.size(); ++i) {
    assert_int_equal(d.blobs[i].frame, blobs[i].frame);
    assert_int_equal(d.blobs[i].camera, blobs[i].camera);
    ExpectNear(d.blobs[i].uv, blobs[i].u, blobs[i].v);
  }
  assert_int_equal(d.points.size(), points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    assert_int_equal(d.points[i].point, points[i].frame);
    assert_int_equal(d.points[i].camera, points[i].camera);
    ExpectNear(d.points[i].uv, points[i].u, points[i].v);
  }
  assert_int_equal(s.frames, 3);
  assert_int_equal(s.full_views, 2);  // frame 0 cam 0, frame 2 cam 1
  assert_int_equal(s.points, 3);
  assert_int_equal(s.single_view_points, 1);
  assert_true(d.wand.markers == 2 && d.wand.L_AB == 0.2896);

  // The folder the CLI writes reads back as the same dataset.
  assert_true(vsn::WriteDataset(f.dir + "/ds", d, &error));
  vsn::Dataset back;
  if (!vsn::ReadDataset(f.dir + "/ds", &back, &error)) std::printf("%s\n", error.c_str());
  assert_true(back.blobs.size() == d.blobs.size() && back.points.size() == d.points.size());
  assert_true(back.wand.markers == 2 && std::abs(back.wand.L_AB - 0.2896) < 1e-15);
  for (size_t i = 0; i < d.blobs.size(); ++i)
    assert_true((back.blobs[i].uv - d.blobs[i].uv).norm() < 1e-6);
}

void test_top_left(void**) {
  // u = x - 1, v = y - 1.
  CheckImport(
      DltdvOrigin::kTopLeft,
      {{0, 0, 0, 0},
       {0, 0, 639, 479},
       {0, 1, 99.25, 199.75},
       {2, 0, 9.5, 19.5},
       {2, 1, 799, 0},
       {2, 1, 0.5, 599}},
      {{0, 0, 4, 5}, {0, 1, 6, 7}, {1, 0, 10, 11}, {1, 1, 12, 13}, {2, 0, 14, 15}, {2, 1, 16, 17}},
      239.5, 299, 0.001);
}

void test_bottom_left(void**) {
  // u = x - 1, v = height - y; t1 (p1) changes sign with the mirrored y axis.
  CheckImport(DltdvOrigin::kBottomLeft,
              {{0, 0, 0, 479},
               {0, 0, 639, 0},
               {0, 1, 99.25, 399.25},
               {2, 0, 9.5, 459.5},
               {2, 1, 799, 599},
               {2, 1, 0.5, 0}},
              {{0, 0, 4, 474},
               {0, 1, 6, 592},
               {1, 0, 10, 468},
               {1, 1, 12, 586},
               {2, 0, 14, 464},
               {2, 1, 16, 582}},
              239.5, 300, -0.001);
}

void test_pixel_round_trip(void**) {
  for (auto o : {DltdvOrigin::kTopLeft, DltdvOrigin::kBottomLeft}) {
    const Eigen::Vector2d uv(12.25, 401.5);
    const Eigen::Vector2d xy = vsn::OpenCVToDltdv(uv, 480, o);
    ExpectNear(vsn::DltdvToOpenCV(xy, 480, o), uv.x(), uv.y());
  }
  // The centre of the bottom-left pixel of a 480-row image: row 480 from the
  // top, shown at y = 1 from the bottom.
  ExpectNear(vsn::DltdvToOpenCV({1, 1}, 480, DltdvOrigin::kBottomLeft), 0, 479);
}

void test_no_header_takes_the_profile_cameras(void**) {
  vsn::XyptsTable t;
  std::string error;
  assert_true(
      vsn::ParseXypts("1,2,3,4,5,6,7,8\nNaN,NaN,NaN,NaN,1,1,2,2\n", "x.csv", 2, &t, &error));
  assert_false(t.has_header);
  assert_int_equal(t.num_points, 2);
  assert_int_equal(t.num_cameras, 2);
  assert_true(t.Get(0, 1, 0, 1) == 6 && std::isnan(t.Get(1, 0, 1, 0)));
}

// Runs the import on (wand, profile[, background]) and expects an error
// starting with `want`.
void ExpectError(const std::string& wand, const std::string& profile, const std::string& want,
                 const std::string& background = "") {
  Files f;
  vsn::DltdvImportOptions o;
  o.wand_length = 0.5;
  vsn::Dataset d;
  std::string error;
  const std::string bg = background.empty() ? "" : f.Put("b.csv", background);
  const bool ok =
      vsn::ImportDltdv(f.Put("w.csv", wand), f.Put("p.txt", profile), bg, o, &d, nullptr, &error);
  const std::string full_want = f.dir + "/" + want;
  if (ok || error.compare(0, full_want.size(), full_want) != 0 ||
      error.find('\n') != std::string::npos) {
    std::printf("error '%s'\nwanted it to start with '%s'\n", error.c_str(), full_want.c_str());
    fail();
  }
  std::printf("ok: %s\n", error.c_str());
}

void test_bad_inputs(void**) {
  const std::string header =
      "pt1_cam1_X,pt1_cam1_Y,pt1_cam2_X,pt1_cam2_Y,pt2_cam1_X,pt2_cam1_Y,pt2_cam2_X,pt2_cam2_Y\n";
  ExpectError(header + "1,1,2,2,3,3,4,4\n5,5,6,6,7,7\n", kProfile,
              "w.csv:3: 6 columns, expected 8");
  ExpectError(header + "1,1,2,2,3,3,4,4\n", "1 500 640 480 320 240 1 0 0 0 0 0\n",
              "p.txt:1: 1 camera, but");
  ExpectError(header + "NaN,NaN,NaN,NaN,NaN,NaN,NaN,NaN\n,,,,,,,\n", kProfile,
              "w.csv:3: no wand point in any of the 2 rows");
  ExpectError(header + "1,1,abc,2,3,3,4,4\n", kProfile,
              "w.csv:2: column 3: 'abc' is not a number or NaN");
  ExpectError(header + "1,1,2,NaN,3,3,4,4\n", kProfile, "w.csv:2: columns 3-4: one of X and Y");
  ExpectError(
      "pt1_cam1_X,pt1_cam1_Y,pt1_cam2_Y,pt1_cam2_X,pt2_cam1_X,pt2_cam1_Y,pt2_cam2_X,"
      "pt2_cam2_Y\n",
      kProfile, "w.csv:1: header column 3 is 'pt1_cam2_Y'");
  ExpectError("pt1_cam1_X,pt1_cam1_Y,pt1_cam2_X,pt1_cam2_Y\n1,1,2,2\n", kProfile,
              "w.csv:1: 1 points; a wand file has 2");
  ExpectError(header + "1,1,2,2,641,3,4,4\n", kProfile,
              "w.csv:2: pt2_cam1 (641, 3) is outside camera 1's 640x480 image");
  ExpectError(header + "1,1,2,2,3,3,4,4\n", "1 500 640 480 320 240 1 0 0 0 0\n",
              "p.txt:1: 11 values; a profile line is");
  ExpectError(header + "1,1,2,2,3,3,4,4\n", "1 500 640 480 320 240 7 0 0 0 0 0\n",
              "p.txt:1: model '7'");
  ExpectError(header + "1,1,2,2,3,3,4,4\n",
              "1 500 640 480 320 240 1 0 0 0 0 0\n3 500 640 480 320 240 1 0 0 0 0 0\n",
              "p.txt:2: camera 2 is missing");
  ExpectError(header + "1,1,2,2,3,3,4,4\n", kProfile, "b.csv:2: 2 columns, expected 8",
              header + "1,2\n");
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_top_left),
      cmocka_unit_test(test_bottom_left),
      cmocka_unit_test(test_pixel_round_trip),
      cmocka_unit_test(test_no_header_takes_the_profile_cameras),
      cmocka_unit_test(test_bad_inputs),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
