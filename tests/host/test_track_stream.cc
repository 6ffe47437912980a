// vsncal track end to end: the true calibration written as calibration.yaml
// and read back (calibration_io), a rigid body's edges' messages as an
// lcm-logger log (vsnsim), LcmInput on the log -> TrackStream (FrameSync +
// Tracker) -> vsn.markers3d_t messages that pass their checker, against the
// truth; a camera dropping out mid-run.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "host/lib/io/calibration_io.h"
#include "host/lib/live/lcm_input.h"
#include "host/lib/track/track_stream.h"
#include "proto/vsn_check_markers3d.h"
#include "tools/vsnsim/rigid_body.h"
#include "tools/vsnsim/sim.h"
#include "vsn_markers3d_t.h"
#include "tests/cmocka_cxx.h"  // last

namespace {

std::string TempDir() {
  char tmpl[] = "/tmp/vsn_track_XXXXXX";
  const char* d = mkdtemp(tmpl);
  if (!d) fail_msg("mkdtemp failed");
  return d;
}

void test_log_to_markers(void**) {
  using namespace vsn;
  sim::Scene scene;
  std::string error;
  assert_true(sim::PresetScene("paper8", &scene, &error));
  const std::string dir = TempDir();
  const std::string calib_path = dir + "/calibration.yaml", log_path = dir + "/body.lcmlog";
  assert_true(sim::WriteTrueCalibration(calib_path, scene, &error));

  sim::RigidBodyOptions ro;
  ro.num_markers = 5;
  ro.num_frames = 500;
  ro.pixel_noise = 0.2;
  ro.spurious_rate = 0.5;
  ro.dropout_camera = 4;
  ro.dropout_begin = 200;
  ro.dropout_end = 320;
  sim::RigidBodyRun run;
  assert_true(sim::SimulateRigidBody(scene, ro, &run, &error));
  assert_true(sim::WriteRigidBodyLog(log_path, scene, run, &error));

  CalibrationResult calib;
  assert_true(ReadCalibration(calib_path, &calib, &error));
  assert_int_equal(calib.cameras.size(), scene.cameras.size());
  std::vector<Camera> cams;
  std::vector<Rigid3d> poses;
  std::vector<bool> usable;
  for (const auto& c : calib.cameras) {
    cams.push_back(c.camera);
    poses.push_back(c.cam_from_world);
    usable.push_back(c.calibrated);
  }
  // The file holds the truth (to its printed precision).
  for (size_t c = 0; c < cams.size(); ++c)
    assert_true((poses[c].Center() - scene.cameras[c].cam_from_world.Center()).norm() < 1e-6);

  TrackStream stream(cams, poses, usable, TrackStreamOptions());
  std::map<int64_t, std::vector<TrackedMarker>> out;
  std::map<int64_t, TrackFrameInfo> infos;
  std::vector<uint8_t> buf(2048);
  vsn::markers3d_t msg;
  int checked = 0;
  stream.on_frame = [&](const TrackFrame& f, const TrackFrameInfo& info) {
    out[f.trigger] = f.markers;
    infos[f.trigger] = info;
    ToMarkersMessage(f, info, &msg);
    const int n = msg.encode(buf.data(), 0, static_cast<int>(buf.size()));
    assert_true(n > 0 && n <= 1248);
    char err[128];
    vsn_markers3d_t d;
    assert_int_equal(vsn_markers3d_decode_checked(buf.data(), n, &d, err, sizeof err), 0);
    assert_int_equal(d.num_markers, static_cast<int>(f.markers.size()));
    assert_int_equal(d.trigger, f.trigger);
    vsn_markers3d_t_decode_cleanup(&d);
    checked++;
  };
  LcmInput input;
  input.on_frame = [&](const CameraFrame& f) { stream.Add(f); };
  LcmInputOptions lo;
  lo.url = LogUrl(log_path);
  assert_true(input.Open(lo, cams, &error));
  while (input.Poll(0) >= 0) {
  }
  stream.Flush();
  assert_true(input.Close(&error));
  assert_int_equal(input.stats().Bad(), 0);

  // Every trigger out once, with its board time; the truth's trigger k is k.
  assert_int_equal(out.size(), run.frames.size());
  assert_int_equal(checked, static_cast<int>(run.frames.size()));
  std::map<int, int> marker_of;
  double sum2 = 0;
  int64_t n = 0, swaps = 0, ghosts = 0, used_dropped = 0;
  for (const auto& f : run.frames) {
    const auto it = out.find(f.trigger);
    assert_true(it != out.end());
    const TrackFrameInfo& info = infos[f.trigger];
    assert_int_equal(
        info.t_realtime_us,
        scene.epoch_us + static_cast<int64_t>(std::llround(f.trigger * 1e6 / scene.fps)));
    assert_int_equal(info.cameras_missing, !f.present[4]);
    for (const TrackedMarker& m : it->second) {
      int best = -1;
      double bd = 1e9;
      for (size_t k = 0; k < f.markers.size(); ++k)
        if ((m.position - f.markers[k]).norm() < bd)
          bd = (m.position - f.markers[k]).norm(), best = static_cast<int>(k);
      if (bd > 0.03) {
        ghosts++;
        continue;
      }
      if (!marker_of.count(m.id)) marker_of[m.id] = best;
      swaps += marker_of[m.id] != best;
      if (!f.present[4])
        for (int c : m.cameras) used_dropped += c == 4;
      sum2 += bd * bd;
      n++;
    }
  }
  const double rms = std::sqrt(sum2 / std::max<int64_t>(1, n));
  std::printf("# %lld markers out of %zu frames, rms %.3f mm, ids %zu\n", static_cast<long long>(n),
              run.frames.size(), 1e3 * rms, marker_of.size());
  assert_int_equal(swaps, 0);
  assert_int_equal(ghosts, 0);
  assert_int_equal(used_dropped, 0);
  assert_true(marker_of.size() == 5);
  assert_true(n > 0.97 * 5 * (500 - 3));
  assert_true(rms < 0.003);
  unlink(calib_path.c_str());
  unlink(log_path.c_str());
  rmdir(dir.c_str());
}

// More confirmed markers than the message holds: the first 40 by id, the
// overflow flag, one datagram; the CSV has them all.
void test_message_cap_and_csv(void**) {
  using namespace vsn;
  TrackFrame f;
  f.trigger = 42;
  for (int i = 0; i < 45; ++i) {
    TrackedMarker m;
    m.id = i;
    m.position = Eigen::Vector3d(0.1 * i, -1.5, 2.25);
    m.rms_px = 0.25;
    m.cameras = {0, 3, 70};
    f.markers.push_back(m);
  }
  TrackFrameInfo info;
  info.t_realtime_us = 123;
  info.t_host_us = 456;
  info.num_cameras_present = 3;
  info.cameras_present_mask = 0x9;
  vsn::markers3d_t msg;
  ToMarkersMessage(f, info, &msg);
  assert_int_equal(msg.num_markers, 40);
  assert_true(msg.flags & vsn::markers3d_t::FLAG_MARKER_OVERFLOW);
  assert_false(msg.flags & vsn::markers3d_t::FLAG_CAMERAS_MISSING);
  assert_int_equal(msg.markers[39].id, 39);
  assert_int_equal(msg.markers[0].num_cameras, 3);
  assert_int_equal(msg.markers[0].camera_mask, 0x9);  // camera 70 counted, not in the mask
  assert_int_equal(msg.getEncodedSize(), 1248);
  std::vector<uint8_t> buf(msg.getEncodedSize());
  assert_int_equal(msg.encode(buf.data(), 0, static_cast<int>(buf.size())), 1248);
  assert_int_equal(vsn_markers3d_check(buf.data(), 1248, nullptr, 0), 0);
  const std::string csv = TrackCsvRows(f, info);
  assert_int_equal(std::count(csv.begin(), csv.end(), '\n'), 45);
  assert_true(csv.rfind("42,123,0,0.000000,-1.500000,2.250000,0.2500,3,0 3 70\n", 0) == 0);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_log_to_markers),
      cmocka_unit_test(test_message_cap_and_csv),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
