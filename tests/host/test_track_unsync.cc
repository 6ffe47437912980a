// Tracking with free-running cameras (issue 22, `vsncal track
// --unsynchronized`): vsnsim's ring of 4 cameras (4 m radius), the wand's
// 3 markers at up to 2.7 m/s (0.2 px noise, seeds 5 and 3), phases uniform over a frame, rates
// within +-50 ppm, clock offsets within +-2 s; the edges' messages (ForEachLcmEvent) through
// TrackStream with the true calibration and the true clocks. The 3-D error
// against the truth at each output's common time must be within 1.3x the
// error of the same cameras triggered (same scene and seed, FrameSync); the
// naive figure (frames grouped by time, no shift of the rays) is printed
// beside it and must be clearly worse (> 1.4x the triggered error).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "host/lib/track/track_stream.h"
#include "tools/vsnsim/sim.h"
#include "vsn/blob_list_t.hpp"
#include "tests/cmocka_cxx.h"  // last

namespace {

using namespace vsn;

struct Run {
  double rms_mm = 0;
  int markers = 0;
  int frames = 0;
};

// The scene's edges' messages into a TrackStream; the error of every output
// marker against the nearest true marker at the frame's time.
Run Track(const sim::Scene& scene, bool unsynchronized, bool shift) {
  sim::SimResult result;
  std::string error;
  assert_true(sim::Simulate(scene, &result, &error));
  std::vector<Camera> cams;
  std::vector<Rigid3d> poses;
  std::vector<bool> usable;
  for (const sim::SimCamera& c : scene.cameras) {
    cams.push_back(c.camera);
    poses.push_back(c.cam_from_world);
    usable.push_back(true);
  }
  TrackStreamOptions opt;
  opt.unsynchronized = unsynchronized;
  opt.tracker.time_shift = shift;
  // The calibration's clocks from the truth: board_c = e + (1 + k_c) tau +
  // O_c; camera 0 the reference.
  const auto& clk = result.truth.clocks;
  if (unsynchronized) {
    assert_int_equal(clk.size(), scene.cameras.size());
    for (size_t c = 0; c < clk.size(); ++c) {
      const double rate = (1 + clk[0].rate) / (1 + clk[c].rate) - 1;
      opt.clocks.push_back({clk[0].offset_s - (1 + rate) * clk[c].offset_s, rate});
    }
  }
  TrackStream stream(cams, poses, usable, opt);
  Run run;
  double se = 0;
  stream.on_frame = [&](const TrackFrame& f, const TrackFrameInfo& info) {
    run.frames++;
    const double tau = unsynchronized
                           ? ((static_cast<double>(info.t_realtime_us - scene.epoch_us) * 1e-6) -
                              clk[0].offset_s) /
                                 (1 + clk[0].rate)
                           : static_cast<double>(f.trigger) / scene.fps;
    if (tau < 0 || tau > scene.num_frames / scene.fps) return;
    const std::vector<Eigen::Vector3d> truth = sim::WandMarkersAtTime(scene, tau);
    for (const TrackedMarker& m : f.markers) {
      double best = 1e9;
      for (const Eigen::Vector3d& p : truth) best = std::min(best, (m.position - p).norm());
      se += best * best;
      run.markers++;
    }
  };
  vsn::blob_list_t msg;
  assert_true(sim::ForEachLcmEvent(
      scene, result,
      [&](const sim::LcmEvent& e) {
        if (e.channel.rfind("VSN_BLOBS_", 0) != 0) return true;
        assert_true(msg.decode(e.data.data(), 0, static_cast<int>(e.data.size())) > 0);
        CameraFrame f;
        f.camera = msg.camera_id;
        f.sequence = msg.sequence;
        f.t_realtime_us = msg.t_realtime_us;
        f.t_mono_us = msg.t_mono_us;
        f.recv_us = e.timestamp_us;
        for (const vsn::blob_t& b : msg.blobs) f.uv.emplace_back(b.u, b.v);
        stream.Add(f);
        return true;
      },
      &error));
  stream.Flush();
  run.rms_mm = run.markers ? 1e3 * std::sqrt(se / run.markers) : 1e9;
  return run;
}

sim::Scene Scene(const std::string& spec) {
  sim::Scene s;
  std::string error;
  if (!sim::PresetScene(spec, &s, &error)) fail_msg("%s", error.c_str());
  return s;
}

void test_unsynchronized_tracking_matches_triggered(void**) {
  for (const int seed : {5, 3}) {
    const std::string common =
        "ring:cameras=4,radius=4,frames=300,speed=2,noise=0.2,seed=" + std::to_string(seed);
    const sim::Scene trig = Scene(common);
    const sim::Scene free = Scene(common + ",unsync=1,rate_ppm=50,clock_offset=2");
    double vmax = 0;
    for (double t = 0; t + 1e-3 < trig.num_frames / trig.fps; t += 1e-3) {
      const auto a = sim::WandMarkersAtTime(trig, t), b = sim::WandMarkersAtTime(trig, t + 1e-3);
      for (size_t k = 0; k < a.size(); ++k) vmax = std::max(vmax, (b[k] - a[k]).norm() / 1e-3);
    }
    const Run t = Track(trig, false, true);
    const Run u = Track(free, true, true);
    const Run n = Track(free, true, false);
    std::printf(
        "# seed %d, ring of 4, 300 frames, 0.2 px, markers up to %.2f m/s: triggered %.3f mm (%d "
        "markers), free-running with the rays moved %.3f mm (%d, %.3fx), naive nearest frame "
        "%.3f mm (%d, %.2fx)\n",
        seed, vmax, t.rms_mm, t.markers, u.rms_mm, u.markers, u.rms_mm / t.rms_mm, n.rms_mm,
        n.markers, n.rms_mm / t.rms_mm);
    assert_true(vmax > 2.0);
    assert_true(t.markers > 600);
    assert_true(u.markers >= 0.97 * t.markers);
    assert_true(u.rms_mm < 1.3 * t.rms_mm);
    assert_true(n.rms_mm > 1.4 * t.rms_mm);
  }
}

// TimeSync alone: two cameras 0.3 periods apart, camera 1's clock 2 s off
// (its calibration offset -2 s): every frame in its nearest slot with its dt,
// the slot stamped with camera 0's time; a late frame dropped; the period
// from the board clocks.
void test_time_sync_slots(void**) {
  using namespace vsn;
  TimeSyncOptions o;
  o.num_cameras = 2;
  o.clocks = {{0.0, 0.0}, {-2.0, 0.0}};
  TimeSync sync(o);
  std::vector<TimedFrame> out;
  const int64_t e = 1767225600000000;
  auto frame = [&](int c, int64_t seq, double t_s, int64_t recv_us) {
    CameraFrame f;
    f.camera = c;
    f.sequence = seq;
    f.t_realtime_us = e + std::llround(t_s * 1e6) + (c == 1 ? 2000000 : 0);
    f.recv_us = recv_us;
    f.uv.emplace_back(c, seq);
    return f;
  };
  for (int j = 0; j < 20; ++j) {
    sync.Add(frame(0, j, j * 0.01, e + j * 10000 + 500), &out);
    sync.Add(frame(1, 100 + j, j * 0.01 + 0.003, e + j * 10000 + 3500), &out);
  }
  sync.Add(frame(1, 99, -0.007, e + 300000), &out);  // a frame for a slot handed out
  sync.Flush(&out);
  assert_int_equal(out.size(), 20);
  assert_true(std::abs(sync.stats().frame_period_us - 10000) < 1e-6);
  assert_int_equal(sync.stats().late, 1);
  for (size_t k = 0; k < out.size(); ++k) {
    const TimedFrame& t = out[k];
    assert_int_equal(t.frame.trigger, static_cast<int64_t>(k));
    assert_true(t.frame.present[0] && t.frame.present[1]);
    assert_true(std::abs(t.dt[0]) < 1e-9);
    assert_true(std::abs(t.dt[1] - 0.3) < 1e-6);
    assert_int_equal(t.t_common_us, e + static_cast<int64_t>(k) * 10000);
    assert_true(t.frame.uv[1][0].y() == 100 + static_cast<double>(k));
  }
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_time_sync_slots),
      cmocka_unit_test(test_unsynchronized_tracking_matches_triggered),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
