// FrameSync on synthetic streams with known triggers: large board clock
// offsets and drift, timestamp and latency jitter, dropped frames, duplicate
// and reordered messages, a camera that starts late and one that stops early,
// a sequence reset, a clock jump, and a flood of garbage (bounded memory).
// Every message carries its true trigger in its one blob (u = trigger mod
// 1000, v = camera), so a wrong grouping is seen directly.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <random>
#include <vector>

#include "host/lib/live/sync.h"

#include "tests/cmocka_cxx.h"  // last

using vsn::CameraFrame;
using vsn::FrameSync;
using vsn::SyncedFrame;
using vsn::SyncOptions;

namespace {

constexpr double kT = 10000.0;  // 100 Hz, µs
constexpr int64_t kEpoch = 1767225600000000;

struct StreamSpec {
  int cameras = 4;
  int64_t frames = 2000;
  double jitter_us = 300;    // board timestamp jitter (sigma)
  double drop = 0.05;        // frame drop probability
  double dup = 0.02;         // duplicate probability
  double reorder_us = 4000;  // extra random arrival delay (uniform 0..reorder_us)
  std::vector<double> offset_us = {0, 1.7e6, -0.4e6, 12345.0};  // board clock offsets
  std::vector<double> drift_ppm = {0, 40, -25, 10};
  int64_t late_start_cam = -1, late_start_frame = 0;    // camera that starts at a frame
  int64_t early_stop_cam = -1, early_stop_frame = 0;    // camera that stops at a frame
  int64_t reset_cam = -1, reset_frame = 0;              // sequence restarts at 0 there
  int64_t jump_cam = -1, jump_frame = 0;                // board clock jumps +3.7 s there
  std::vector<double> extra_latency_us = {0, 0, 0, 0};  // per camera, on top of 0.3..1.8 ms
  int64_t big_seq_cam = -1, big_seq_base = 0;           // camera whose sequence starts there
  unsigned seed = 1;
};

struct Sent {
  CameraFrame msg;
  int64_t trigger;
};

// Messages in arrival order; *published counts (camera, trigger) published.
std::vector<CameraFrame> MakeStream(const StreamSpec& s,
                                    std::map<std::pair<int, int64_t>, int>* published) {
  std::mt19937 rng(s.seed);
  std::normal_distribution<double> jit(0.0, s.jitter_us);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::vector<std::pair<double, CameraFrame>> out;
  for (int64_t k = 0; k < s.frames; ++k) {
    for (int c = 0; c < s.cameras; ++c) {
      if (c == s.late_start_cam && k < s.late_start_frame) continue;
      if (c == s.early_stop_cam && k >= s.early_stop_frame) continue;
      if (uni(rng) < s.drop) continue;
      CameraFrame f;
      f.camera = c;
      int64_t seq = 5000 + 777 * c + k;
      if (c == s.reset_cam && k >= s.reset_frame) seq = k - s.reset_frame;
      if (c == s.big_seq_cam) seq = s.big_seq_base + k;
      f.sequence = seq;
      const double t_true = k * kT;
      double t_rt = t_true * (1 + s.drift_ppm[c] * 1e-6) + s.offset_us[c] + jit(rng);
      if (c == s.jump_cam && k >= s.jump_frame) t_rt += 3.7e6;
      f.t_realtime_us = kEpoch + static_cast<int64_t>(std::llround(t_rt));
      f.t_mono_us = f.t_realtime_us - kEpoch + 123456789;
      const double recv =
          t_true + 300 + 1500 * uni(rng) + s.reorder_us * uni(rng) +
          (c < static_cast<int>(s.extra_latency_us.size()) ? s.extra_latency_us[c] : 0.0);
      f.recv_us = kEpoch + static_cast<int64_t>(recv);
      f.uv.push_back(Eigen::Vector2d(static_cast<double>(k % 1000) + 0.25, c));
      (*published)[{c, k}] = 1;
      out.emplace_back(recv, f);
      if (uni(rng) < s.dup) {
        CameraFrame d = f;
        d.recv_us += 2000;
        out.emplace_back(recv + 2000, d);
      }
    }
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<CameraFrame> msgs;
  for (auto& p : out) msgs.push_back(std::move(p.second));
  return msgs;
}

struct Result {
  std::vector<SyncedFrame> frames;
  int64_t wrong = 0;      // blobs in a frame whose trigger is not theirs
  int64_t recovered = 0;  // (camera, trigger) delivered in the right frame
  int64_t offset = 0;     // synced trigger - true trigger
};

Result RunSync(const std::vector<CameraFrame>& msgs, int cameras, SyncOptions opt = {}) {
  opt.num_cameras = cameras;
  FrameSync sync(opt);
  Result r;
  for (const auto& m : msgs) sync.Add(m, &r.frames);
  sync.Flush(&r.frames);
  // The offset between synced and true triggers: from the first frame.
  bool have = false;
  int64_t last = INT64_MIN;
  for (const auto& f : r.frames) {
    assert_true(f.trigger > last);  // increasing, each trigger once
    last = f.trigger;
    for (int c = 0; c < cameras; ++c) {
      if (!f.present[c]) continue;
      assert_int_equal(f.uv[c].size(), 1);
      const int64_t k_mod = static_cast<int64_t>(f.uv[c][0].x());
      if (!have) {
        r.offset = ((f.trigger - k_mod) % 1000 + 1000) % 1000;
        have = true;
      }
      if (((f.trigger - r.offset) % 1000 + 1000) % 1000 == k_mod && f.uv[c][0].y() == c)
        ++r.recovered;
      else {
        if (r.wrong < 5)
          std::fprintf(stderr, "wrong: trigger %lld cam %d k_mod %lld\n",
                       static_cast<long long>(f.trigger), c, static_cast<long long>(k_mod));
        ++r.wrong;
      }
    }
  }
  return r;
}

void test_offsets_drift_drops_dups_reorder(void** state) {
  (void)state;
  StreamSpec s;
  std::map<std::pair<int, int64_t>, int> pub;
  const auto msgs = MakeStream(s, &pub);
  SyncOptions opt;
  opt.num_cameras = s.cameras;
  FrameSync sync(opt);
  std::vector<SyncedFrame> frames;
  for (const auto& m : msgs) sync.Add(m, &frames);
  sync.Flush(&frames);
  Result r = RunSync(msgs, s.cameras);
  assert_int_equal(r.wrong, 0);
  assert_int_equal(r.recovered, static_cast<int64_t>(pub.size()));
  // Period measured from the board clock; offsets and drifts estimated.
  assert_true(std::fabs(sync.stats().frame_period_us - kT) < 5);
  const auto cams = sync.Cameras();
  const int ref = sync.stats().reference_camera;
  assert_true(ref >= 0);
  for (int c = 0; c < s.cameras; ++c) {
    assert_true(cams[c].clock_fit);
    const double expect_off = (s.offset_us[c] - s.offset_us[ref]) +
                              (s.drift_ppm[c] - s.drift_ppm[ref]) * 1e-6 * (s.frames / 2) * kT;
    assert_true(std::fabs(cams[c].clock_offset_us - expect_off) < 100);
    assert_true(std::fabs(cams[c].drift_ppm - (s.drift_ppm[c] - s.drift_ppm[ref])) < 3);
    assert_true(cams[c].duplicates > 0);
    assert_true(cams[c].dropped > 0);
    assert_int_equal(cams[c].late, 0);
  }
}

void test_late_start_early_stop(void** state) {
  (void)state;
  StreamSpec s;
  s.late_start_cam = 1;
  s.late_start_frame = 700;
  s.early_stop_cam = 2;
  s.early_stop_frame = 1200;
  std::map<std::pair<int, int64_t>, int> pub;
  const auto msgs = MakeStream(s, &pub);
  Result r = RunSync(msgs, s.cameras);
  assert_int_equal(r.wrong, 0);
  assert_int_equal(r.recovered, static_cast<int64_t>(pub.size()));
}

void test_sequence_reset_and_clock_jump(void** state) {
  (void)state;
  StreamSpec s;
  s.reset_cam = 1;
  s.reset_frame = 800;
  s.jump_cam = 3;
  s.jump_frame = 1300;
  s.dup = 0;
  std::map<std::pair<int, int64_t>, int> pub;
  const auto msgs = MakeStream(s, &pub);
  SyncOptions opt;
  opt.num_cameras = s.cameras;
  FrameSync sync(opt);
  std::vector<SyncedFrame> frames;
  for (const auto& m : msgs) sync.Add(m, &frames);
  sync.Flush(&frames);
  const auto cams = sync.Cameras();
  assert_true(cams[1].reanchors >= 1);
  assert_true(cams[3].reanchors >= 1);
  Result r = RunSync(msgs, s.cameras);
  assert_int_equal(r.wrong, 0);
  // Only the messages that revealed the jump (reanchor_after of them, and
  // what came after them within the window) may be lost.
  assert_true(r.recovered >= static_cast<int64_t>(pub.size()) - 10);
}

void test_tight_clocks_no_reorder_is_exact(void** state) {
  (void)state;
  StreamSpec s;
  s.cameras = 8;
  s.drop = 0;
  s.dup = 0;
  s.reorder_us = 0;
  s.offset_us.assign(8, 0.0);
  s.drift_ppm.assign(8, 0.0);
  std::map<std::pair<int, int64_t>, int> pub;
  const auto msgs = MakeStream(s, &pub);
  SyncOptions opt;
  opt.num_cameras = 8;
  FrameSync sync(opt);
  std::vector<SyncedFrame> frames;
  for (const auto& m : msgs) sync.Add(m, &frames);
  sync.Flush(&frames);
  assert_int_equal(sync.stats().frames, s.frames);
  assert_int_equal(sync.stats().complete_frames, s.frames);
  // Complete frames leave at once: few are held at any time.
  assert_true(sync.stats().held_max < 40);
}

// One camera (the reference, frame period estimated) with sequence numbers
// near INT64_MAX (a board that never reset, or
// a hostile one): the sequence arithmetic is integer, so every camera's
// frames are still grouped exactly (in doubles, seq * T and seq - (t - h) / T
// lose the units digit and more: every message looked inconsistent).
void test_sequence_near_int64_max(void** state) {
  (void)state;
  StreamSpec s;
  s.cameras = 4;
  s.frames = 1000;
  s.drop = 0;
  s.dup = 0;
  s.reorder_us = 0;
  s.offset_us.assign(4, 0.0);
  s.drift_ppm.assign(4, 0.0);
  s.big_seq_cam = 0;
  s.big_seq_base = INT64_MAX - 5000;
  std::map<std::pair<int, int64_t>, int> pub;
  const auto msgs = MakeStream(s, &pub);
  const Result r = RunSync(msgs, 4);
  std::printf("  seq near INT64_MAX: %zu frames, %lld recovered of %zu, %lld wrong\n",
              r.frames.size(), static_cast<long long>(r.recovered), pub.size(),
              static_cast<long long>(r.wrong));
  assert_int_equal(r.wrong, 0);
  assert_int_equal(r.recovered, static_cast<int64_t>(pub.size()));
}

// Boards synchronized (offsets 0.2 ms) but one with 7 ms more latency than
// the others (T = 10 ms): receive-time anchoring groups its frames one
// trigger off and says its alignment is marginal; board-clock anchoring is
// exact.
void test_board_clock_anchoring(void** state) {
  (void)state;
  StreamSpec s;
  s.offset_us = {0, 150, -200, 90};
  s.drift_ppm = {0, 1, -1, 0.5};
  s.jitter_us = 50;
  s.reorder_us = 0;
  s.extra_latency_us = {0, 0, 7000, 0};
  std::map<std::pair<int, int64_t>, int> pub;
  const auto msgs = MakeStream(s, &pub);
  SyncOptions opt;
  opt.num_cameras = s.cameras;
  {
    FrameSync sync(opt);
    std::vector<SyncedFrame> frames;
    for (const auto& m : msgs) sync.Add(m, &frames);
    sync.Flush(&frames);
    const auto cams = sync.Cameras();
    assert_true(std::fabs(cams[2].anchor_residual) > 0.15);
  }
  opt.anchor_clock = vsn::AnchorClock::kBoard;
  Result r = RunSync(msgs, s.cameras, opt);
  assert_int_equal(r.wrong, 0);
  assert_int_equal(r.recovered, static_cast<int64_t>(pub.size()));
}

void test_garbage_flood_bounded(void** state) {
  (void)state;
  SyncOptions opt;
  opt.num_cameras = 3;
  opt.max_pending_frames = 256;
  FrameSync sync(opt);
  std::mt19937_64 rng(7);
  std::vector<SyncedFrame> frames;
  int64_t held_max = 0;
  for (int i = 0; i < 60000; ++i) {
    CameraFrame f;
    f.camera = static_cast<int>(rng() % 3);
    f.sequence = static_cast<int64_t>(rng() >> 20);
    f.t_realtime_us = kEpoch + static_cast<int64_t>(rng() >> 16);
    f.recv_us = kEpoch + i * 100 + static_cast<int64_t>(rng() % 5000000);
    f.uv.assign(rng() % 40, Eigen::Vector2d(1, 2));
    sync.Add(f, &frames);
    held_max = std::max<int64_t>(held_max, sync.frames_held());
    frames.clear();
  }
  sync.Flush(&frames);
  assert_true(held_max <= 257);
  assert_true(sync.stats().held_max <= 257);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_offsets_drift_drops_dups_reorder),
      cmocka_unit_test(test_late_start_early_stop),
      cmocka_unit_test(test_sequence_reset_and_clock_jump),
      cmocka_unit_test(test_tight_clocks_no_reorder_is_exact),
      cmocka_unit_test(test_board_clock_anchoring),
      cmocka_unit_test(test_sequence_near_int64_max),
      cmocka_unit_test(test_garbage_flood_bounded),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
