// Issue 16's smaller defects, each through the library function where it
// lived: outlier frame numbers >= 2^31 in calibration.yaml, a wall-clock step
// during live capture, the one atomic writer (planted symlinks, unique
// temporaries, a folder published as a whole), the checked event-log reader.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <dirent.h>
#include <sys/stat.h>
#include <unistd.h>

#include "host/lib/io/calibration_io.h"
#include "host/lib/io/event_log.h"
#include "host/lib/util/io_util.h"
#include "host/lib/live/lcm_input.h"
#include "host/lib/live/sync.h"
#include "tests/cmocka_cxx.h"  // last

namespace {

std::string MakeTempDir() {
  char tmpl[] = "/tmp/vsn_hard_XXXXXX";
  assert_non_null(mkdtemp(tmpl));
  return tmpl;
}

std::vector<std::string> Entries(const std::string& dir) {
  std::vector<std::string> out;
  DIR* d = opendir(dir.c_str());
  assert_non_null(d);
  while (const dirent* e = readdir(d))
    if (std::strcmp(e->d_name, ".") && std::strcmp(e->d_name, "..")) out.push_back(e->d_name);
  closedir(d);
  return out;
}

void RemoveDir(const std::string& dir) {
  assert_int_equal(std::system(("rm -rf '" + dir + "'").c_str()), 0);
}

vsn::CalibrationResult TwoCameras() {
  vsn::CalibrationResult r;
  r.num_cameras = 2;
  r.reference_camera = 0;
  r.world_frame = "reference_camera";
  r.cameras.resize(2);
  for (auto& cc : r.cameras) {
    cc.camera.model = vsn::CameraModelId::kPlumbBob;
    cc.camera.width = 640;
    cc.camera.height = 480;
    cc.camera.params = {500, 500, 320, 240, 0, 0, 0, 0, 0};
    cc.calibrated = true;
  }
  r.cameras[1].cam_from_world.translation = Eigen::Vector3d(1, 0, 0);
  return r;
}

// Item 7: frames >= 2^31 came back negative (an int matrix).
void test_outlier_frames_are_64_bit(void**) {
  vsn::CalibrationResult r = TwoCameras();
  r.outliers = {{3000000000LL, 1}, {(int64_t{1} << 40) + 7, 0}, {5, 1}};
  const std::string text = vsn::CalibrationToYaml(r);
  vsn::CalibrationResult back;
  std::string err;
  assert_true(vsn::ParseCalibration(text, "c.yaml", &back, &err));
  assert_int_equal(back.outliers.size(), 3);
  for (size_t i = 0; i < 3; ++i) {
    std::printf("  outlier %zu: frame %lld camera %d\n", i,
                static_cast<long long>(back.outliers[i].first), back.outliers[i].second);
    assert_true(back.outliers[i] == r.outliers[i]);
  }
}

// Item 2: the wall clock steps back an hour in the middle of a live capture.
// Receive times through LiveReceiveTime (the live, monotonic clock) keep
// every frame; the wall clock's own stamps would not.
void test_wall_clock_step_keeps_frames(void**) {
  const int cams = 3, frames = 600;
  const int64_t epoch = 1767225600000000, step = -3600000000LL;
  auto run = [&](bool live_clock) {
    vsn::SyncOptions opt;
    opt.num_cameras = cams;
    opt.frame_period_us = 10000;
    vsn::FrameSync sync(opt);
    std::vector<vsn::SyncedFrame> out;
    for (int k = 0; k < frames; ++k)
      for (int c = 0; c < cams; ++c) {
        const int64_t true_us = k * 10000 + 500 + 100 * c;  // since the start
        const int64_t wall = epoch + true_us + (k >= frames / 2 ? step : 0);
        vsn::CameraFrame f;
        f.camera = c;
        f.sequence = 100 + k;
        f.t_realtime_us = epoch + k * 10000;
        // Handled 1 ms after arrival; the live clock never steps.
        const int64_t live_now = epoch + true_us + 1000;
        f.recv_us = live_clock ? vsn::LiveReceiveTime(wall, wall + 1000, live_now) : wall;
        f.uv.push_back(Eigen::Vector2d(1, 1));
        sync.Add(f, &out);
      }
    sync.Flush(&out);
    return sync.stats().complete_frames;
  };
  const int64_t wall = run(false), live = run(true);
  std::printf(
      "  complete frames across a -1 h wall-clock step: wall clock %lld, live clock %lld of %d\n",
      static_cast<long long>(wall), static_cast<long long>(live), frames);
  assert_int_equal(live, frames);
  // A stamp older than 2 s or in the future (a step between arrival and
  // handling) gives the handling time.
  assert_int_equal(vsn::LiveReceiveTime(5000, 5000 + 3600000000LL, 777), 777);
  assert_int_equal(vsn::LiveReceiveTime(5000 + 3600000000LL, 5000, 777), 777);
  assert_int_equal(vsn::LiveReceiveTime(4000, 5000, 777), -223);
}

// Item 3: a symlink planted where a temporary could go is never followed;
// the temporaries are unique and recognisable.
void test_atomic_file_never_follows_symlinks(void**) {
  const std::string dir = MakeTempDir();
  const std::string victim = dir + "/victim";
  assert_true(vsn::AtomicWriteFile(victim, "precious\n", nullptr));
  // Every name an old writer used.
  for (const char* s : {"/out.csv.partial", "/out.csv.tmp", "/.out.csv.XXXXXX.partial"})
    assert_int_equal(symlink(victim.c_str(), (dir + s).c_str()), 0);
  vsn::AtomicFile a, b;
  std::string err;
  assert_true(a.Open(dir + "/out.csv", &err));
  assert_true(b.Open(dir + "/out.csv", &err));
  std::printf("  temporaries: %s, %s\n", a.temp_path().c_str(), b.temp_path().c_str());
  assert_true(a.temp_path() != b.temp_path());
  assert_non_null(std::strstr(a.temp_path().c_str(), "/.out.csv."));
  assert_true(a.temp_path().size() > 8 &&
              a.temp_path().compare(a.temp_path().size() - 8, 8, ".partial") == 0);
  std::fputs("a\n", a.file());
  std::fputs("b\n", b.file());
  assert_true(a.Commit(&err));
  assert_true(b.Commit(&err));
  std::string text;
  assert_true(vsn::ReadWholeFile(victim, &text, &err));
  assert_string_equal(text.c_str(), "precious\n");
  assert_true(vsn::ReadWholeFile(dir + "/out.csv", &text, &err));
  assert_string_equal(text.c_str(), "b\n");  // the last rename wins, whole
  struct stat st;
  assert_int_equal(lstat((dir + "/out.csv").c_str(), &st), 0);
  assert_true(S_ISREG(st.st_mode));
  assert_int_equal(Entries(dir).size(), 5);  // victim, out.csv, the three links
  RemoveDir(dir);
}

// Item 5: inside DeferredRenames nothing is renamed until Publish; without
// it, nothing at all.
void test_deferred_renames(void**) {
  const std::string dir = MakeTempDir();
  std::string err, text;
  assert_true(vsn::AtomicWriteFile(dir + "/a", "old a", &err));
  {
    vsn::DeferredRenames whole;
    assert_true(vsn::AtomicWriteFile(dir + "/a", "new a", &err));
    assert_true(vsn::AtomicWriteFile(dir + "/b", "new b", &err));
    assert_true(vsn::ReadWholeFile(dir + "/a", &text, &err));
    assert_string_equal(text.c_str(), "old a");
    assert_false(vsn::FileExists(dir + "/b"));
    // (no Publish: a write error further on)
  }
  assert_true(vsn::ReadWholeFile(dir + "/a", &text, &err));
  assert_string_equal(text.c_str(), "old a");
  assert_int_equal(Entries(dir).size(), 1);  // no temporaries left
  {
    vsn::DeferredRenames whole;
    {
      vsn::DeferredRenames inner;  // joins the outer scope
      assert_true(vsn::AtomicWriteFile(dir + "/b", "new b", &err));
      assert_true(inner.Publish(&err));
    }
    assert_false(vsn::FileExists(dir + "/b"));
    assert_true(vsn::AtomicWriteFile(dir + "/a", "new a", &err));
    assert_true(whole.Publish(&err));
  }
  assert_true(vsn::ReadWholeFile(dir + "/a", &text, &err));
  assert_string_equal(text.c_str(), "new a");
  assert_true(vsn::ReadWholeFile(dir + "/b", &text, &err));
  assert_string_equal(text.c_str(), "new b");
  assert_int_equal(Entries(dir).size(), 2);
  RemoveDir(dir);
}

// Item 1: the reader's accounting on a hand-made log: good events, a bad
// header (data length 0x7fffffff), garbage, a truncated tail.
void test_event_log_reader_resyncs(void**) {
  const std::string dir = MakeTempDir();
  const std::string path = dir + "/x.lcmlog";
  FILE* f = std::fopen(path.c_str(), "wb");
  assert_non_null(f);
  const std::string payload(100, 'p');
  for (int i = 0; i < 3; ++i)
    assert_true(vsn::WriteLogEvent(f, i, 1000 + i, "VSN_BLOBS_0", payload.data(), 100));
  // A header claiming 0x7fffffff bytes, then its (short) payload.
  const uint8_t bad[28] = {0xED, 0xA1, 0xDA, 0x01, 0, 0, 0, 0, 0, 0,  0,    3,    0,    0,
                           0,    0,    0,    0,    0, 9, 0, 0, 0, 11, 0x7f, 0xff, 0xff, 0xff};
  assert_int_equal(std::fwrite(bad, 1, 28, f), 28);
  assert_int_equal(std::fwrite("VSN_BLOBS_0", 1, 11, f), 11);
  assert_int_equal(std::fwrite(payload.data(), 1, 100, f), 100);
  for (int i = 4; i < 6; ++i)
    assert_true(vsn::WriteLogEvent(f, i, 1000 + i, "VSN_BLOBS_0", payload.data(), 100));
  assert_int_equal(std::fwrite("garbage!", 1, 8, f), 8);
  assert_true(vsn::WriteLogEvent(f, 6, 1006, "VSN_BLOBS_0", payload.data(), 100));
  assert_true(vsn::WriteLogEvent(f, 7, 1007, "VSN_BLOBS_0", payload.data(), 100));
  std::fclose(f);
  assert_int_equal(truncate(path.c_str(), 3 * 139 + 139 + 2 * 139 + 8 + 139 + 50), 0);
  vsn::EventLogReader r;
  std::string err;
  assert_true(r.Open(path, &err));
  vsn::LogEvent ev;
  std::vector<int64_t> nums;
  while (r.Next(&ev)) {
    assert_int_equal(ev.data.size(), 100);
    nums.push_back(ev.eventnum);
  }
  std::printf("  events read %zu, bad spans %lld, skipped bytes %lld\n", nums.size(),
              static_cast<long long>(r.stats().bad_spans),
              static_cast<long long>(r.stats().skipped_bytes));
  assert_true(r.error().empty());
  assert_true(nums == std::vector<int64_t>({0, 1, 2, 4, 5, 6}));
  assert_int_equal(r.stats().bad_spans, 3);                 // bad header, garbage, truncated tail
  assert_int_equal(r.stats().skipped_bytes, 139 + 8 + 50);  // exactly those bytes
  RemoveDir(dir);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_outlier_frames_are_64_bit),
      cmocka_unit_test(test_wall_clock_step_keeps_frames),
      cmocka_unit_test(test_atomic_file_never_follows_symlinks),
      cmocka_unit_test(test_deferred_renames),
      cmocka_unit_test(test_event_log_reader_resyncs),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
