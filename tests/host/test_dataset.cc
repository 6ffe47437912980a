// host/lib/dataset: the camera-frame order of a dataset's blobs and the one
// grouping of them. ParseBlobsCsv puts rows written in any order into
// (frame, camera) order, a camera-frame's rows kept in file order;
// SortByCameraFrame does the same in memory; ForEachCameraFrame calls its
// function once per camera-frame with exactly that camera-frame's rows, on
// blobs and on any other observation type with frame and camera.
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "host/lib/dataset/dataset.h"
#include "tests/cmocka_cxx.h"  // last

namespace {

std::vector<vsn::Camera> Cameras(int n) {
  std::vector<vsn::Camera> cams(n);
  for (auto& c : cams) {
    c.width = 640;
    c.height = 480;
  }
  return cams;
}

// Rows of camera-frames (frame, camera) written out of order: camera 1
// before camera 0, frame 7 before frame 3, one camera-frame split in two.
const char kShuffled[] =
    "frame,camera,u,v\n"
    "7,1,10,1\n"
    "7,0,11,2\n"
    "3,2,12,3\n"
    "7,1,13,4\n"
    "3,0,14,5\n"
    "3,2,15,6\n"
    "7,1,16,7\n";

void test_reader_sorts_stably(void**) {
  std::vector<vsn::BlobObservation> blobs;
  std::string error;
  assert_true(vsn::ParseBlobsCsv(kShuffled, "blobs.csv", Cameras(3), &blobs, &error));
  // (3,0) (3,2)x2 (7,0) (7,1)x3; v numbers the file rows.
  const int64_t frame[] = {3, 3, 3, 7, 7, 7, 7};
  const int camera[] = {0, 2, 2, 0, 1, 1, 1};
  const double v[] = {5, 3, 6, 2, 1, 4, 7};
  assert_int_equal(blobs.size(), 7);
  for (size_t i = 0; i < blobs.size(); ++i) {
    assert_int_equal(blobs[i].frame, frame[i]);
    assert_int_equal(blobs[i].camera, camera[i]);
    assert_true(blobs[i].uv.y() == v[i]);
  }
}

void test_sort_by_camera_frame(void**) {
  std::vector<vsn::BlobObservation> blobs;
  const int64_t frame[] = {7, 7, 3, 7, 3, 3, 7};
  const int camera[] = {1, 0, 2, 1, 0, 2, 1};
  for (int i = 0; i < 7; ++i) {
    vsn::BlobObservation b;
    b.frame = frame[i];
    b.camera = camera[i];
    b.uv = Eigen::Vector2d(10 + i, i + 1);
    blobs.push_back(b);
  }
  std::vector<vsn::BlobObservation> read;
  std::string error;
  assert_true(vsn::ParseBlobsCsv(kShuffled, "blobs.csv", Cameras(3), &read, &error));
  vsn::SortByCameraFrame(&blobs);
  assert_int_equal(blobs.size(), read.size());
  for (size_t i = 0; i < blobs.size(); ++i) {
    assert_int_equal(blobs[i].frame, read[i].frame);
    assert_int_equal(blobs[i].camera, read[i].camera);
    assert_true(blobs[i].uv == read[i].uv);
  }
}

void test_for_each_camera_frame(void**) {
  std::vector<vsn::BlobObservation> blobs;
  std::string error;
  assert_true(vsn::ParseBlobsCsv(kShuffled, "blobs.csv", Cameras(3), &blobs, &error));
  // Every row lands in exactly one call, the call's key is the row's, and
  // no key is called twice.
  std::map<std::pair<int64_t, int>, std::pair<size_t, size_t>> calls;
  std::vector<int> covered(blobs.size(), 0);
  size_t next = 0;
  vsn::ForEachCameraFrame(blobs, [&](int64_t frame, int camera, size_t first, size_t last) {
    assert_int_equal(first, next);  // in order, nothing skipped
    assert_true(last > first);
    next = last;
    assert_true(calls.emplace(std::make_pair(frame, camera), std::make_pair(first, last)).second);
    for (size_t k = first; k < last; ++k) {
      assert_int_equal(blobs[k].frame, frame);
      assert_int_equal(blobs[k].camera, camera);
      ++covered[k];
    }
  });
  assert_int_equal(next, blobs.size());
  for (int c : covered) assert_int_equal(c, 1);
  assert_int_equal(calls.size(), 4);
  assert_true((calls[{3, 2}] == std::pair<size_t, size_t>(1, 3)));
  assert_true((calls[{7, 1}] == std::pair<size_t, size_t>(4, 7)));

  // An empty list: no call.
  int n = 0;
  vsn::ForEachCameraFrame(std::vector<vsn::BlobObservation>{},
                          [&](int64_t, int, size_t, size_t) { ++n; });
  assert_int_equal(n, 0);

  // Any observation type with frame and camera (the labelled markers).
  struct Marker {
    int64_t frame;
    int camera;
    int marker;
  };
  const std::vector<Marker> markers = {{0, 0, 0}, {0, 0, 1}, {0, 1, 0}, {2, 0, 0}, {2, 0, 1}};
  std::vector<std::pair<size_t, size_t>> ranges;
  vsn::ForEachCameraFrame(
      markers, [&](int64_t, int, size_t first, size_t last) { ranges.emplace_back(first, last); });
  const std::vector<std::pair<size_t, size_t>> want = {{0, 2}, {2, 3}, {3, 5}};
  assert_true(ranges == want);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_reader_sorts_stably),
      cmocka_unit_test(test_sort_by_camera_frame),
      cmocka_unit_test(test_for_each_camera_frame),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
