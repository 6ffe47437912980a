// What the latency benchmarks of `vsncal track` (track_bench.cc) and
// `vsncal track --bodies` (body_bench.cc) share: a simulated run's blob
// messages encoded as the edges send them, one trigger fed through the
// command's calls with the last camera's message timed, and the figures
// (best of several runs per trigger, percentiles, the printed rows).
#pragma once

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "host/lib/live/lcm_input.h"
#include "host/lib/track/track_stream.h"
#include "tools/vsnsim/rigid_body.h"
#include "tools/vsnsim/sim.h"
#include "vsn/blob_list_t.hpp"
#include "proto/vsn_channels.h"

namespace vsn {
namespace bench {

using Clock = std::chrono::steady_clock;

inline double Us(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::micro>(b - a).count();
}

inline double ThreadCpuUs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e6 + ts.tv_nsec * 1e-3;
}

// The nearest-rank percentile (p in (0, 1]; 0 for an empty v).
inline double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(std::ceil(p * v.size())) - 1);
  return v[i];
}

// "Not timed" in a vector of per-trigger bests.
constexpr double kUntimed = 1e30;

// The timed entries of per-trigger bests (those not kUntimed).
inline std::vector<double> Timed(const std::vector<double>& best) {
  std::vector<double> out;
  for (double x : best)
    if (x < 1e29) out.push_back(x);
  return out;
}

// The trigger with the largest timed best.
inline int Slowest(const std::vector<double>& best) {
  return static_cast<int>(
      std::max_element(best.begin(), best.end(),
                       [](double x, double y) { return (x < 1e29 ? x : 0) < (y < 1e29 ? y : 0); }) -
      best.begin());
}

// One row of the table: label, then the median, 99th percentile and maximum of v.
inline void PrintRow(const char* label, const std::vector<double>& v) {
  std::printf("%-52s %8.1f us %7.1f us %7.1f us\n", label, Percentile(v, 0.5), Percentile(v, 0.99),
              Percentile(v, 1.0));
}

// The scene's cameras and their poses, as `vsncal track` reads them.
inline void SceneCameras(const sim::Scene& scene, std::vector<Camera>* cams,
                         std::vector<Rigid3d>* poses) {
  for (const auto& c : scene.cameras) {
    cams->push_back(c.camera);
    poses->push_back(c.cam_from_world);
  }
}

// The table's last lines: the slowest trigger and whether the targets are met.
inline void PrintTargets(const std::vector<double>& best, bool pass, size_t timed, int runs,
                         int64_t published) {
  const int slowest = Slowest(best);
  std::printf("slowest trigger: %d (%.1f us)\n", slowest, best[slowest]);
  std::printf(
      "targets: median < 1000 us, p99 < 5000 us: %s (%zu triggers timed, best of %d runs, %lld "
      "published)\n",
      pass ? "met" : "NOT MET", timed, runs, static_cast<long long>(published));
}

// $VSN_BENCH_DIR/file (default build/bench/file) opened for writing; nullptr,
// with a line on stderr, when it cannot be.
inline FILE* OpenBenchJson(const char* bench, const char* file) {
  const char* dir = std::getenv("VSN_BENCH_DIR");
  const std::string path = std::string(dir ? dir : "build/bench") + "/" + file;
  FILE* f = std::fopen(path.c_str(), "w");
  if (!f) std::fprintf(stderr, "%s: cannot write %s\n", bench, path.c_str());
  return f;
}

// The edges' messages of a run: [trigger][camera] encoded vsn.blob_list_t
// (camera order within a trigger, 100 Hz); *blobs_total counts their blobs.
inline std::vector<std::vector<std::vector<uint8_t>>> EncodeBlobMessages(
    const sim::Scene& scene, const sim::RigidBodyRun& run, int frames, int64_t* blobs_total) {
  const int M = static_cast<int>(scene.cameras.size());
  std::vector<std::vector<std::vector<uint8_t>>> msgs(frames, std::vector<std::vector<uint8_t>>(M));
  *blobs_total = 0;
  for (int k = 0; k < frames; ++k)
    for (int c = 0; c < M; ++c) {
      vsn::blob_list_t m;
      m.camera_id = static_cast<int16_t>(c);
      m.sequence = k + 100 * c;
      m.t_mono_us = 1000000 + k * 10000;
      m.t_realtime_us = scene.epoch_us + k * 10000;
      m.exposure_us = 500;
      m.gain = 1;
      m.width = static_cast<int16_t>(scene.cameras[c].camera.width);
      m.height = static_cast<int16_t>(scene.cameras[c].camera.height);
      m.threshold = 40;
      m.flags = 0;
      m.frames_dropped = 0;
      for (const auto& p : run.frames[k].uv[c]) {
        vsn::blob_t b{};
        b.u = static_cast<float>(p.x());
        b.v = static_cast<float>(p.y());
        b.area = 10;
        m.blobs.push_back(b);
      }
      m.num_blobs = static_cast<int16_t>(m.blobs.size());
      *blobs_total += m.num_blobs;
      msgs[k][c].resize(m.getEncodedSize());
      m.encode(msgs[k][c].data(), 0, static_cast<int>(msgs[k][c].size()));
    }
  return msgs;
}

// One trigger through the command's calls (validation + decode, then the
// stream). The baseline: the validation and decode of its messages alone, us.
class TriggerFeeder {
 public:
  TriggerFeeder(const char* bench, const std::vector<Camera>& cams) : bench_(bench), cams_(cams) {
    for (size_t c = 0; c < cams.size(); ++c)
      channels_.push_back(VSN_CHANNEL_BLOBS_PREFIX + std::to_string(c));
  }
  double DecodeUs(const std::vector<std::vector<uint8_t>>& msgs, int64_t recv) {
    const auto d0 = Clock::now();
    for (size_t c = 0; c < msgs.size(); ++c)
      ParseBlobList(channels_[c], msgs[c].data(), static_cast<int>(msgs[c].size()),
                    recv + static_cast<int64_t>(c), cams_, &frame_, &reason_, &why_);
    return Us(d0, Clock::now());
  }
  // Cameras 0..M-2, then the last camera, its start in *t_last and *cpu_last;
  // *t_pub is reset before every message (the stream's callbacks set it).
  // False, with a line on stderr, on a bad message.
  bool Feed(TrackStream* stream, const std::vector<std::vector<uint8_t>>& msgs, int64_t recv,
            Clock::time_point* t_last, double* cpu_last, Clock::time_point* t_pub) {
    const size_t M = msgs.size();
    for (size_t c = 0; c < M; ++c) {
      if (c + 1 == M) {
        *t_last = Clock::now();
        *cpu_last = ThreadCpuUs();
      }
      *t_pub = Clock::time_point();
      if (!ParseBlobList(channels_[c], msgs[c].data(), static_cast<int>(msgs[c].size()),
                         recv + static_cast<int64_t>(c), cams_, &frame_, &reason_, &why_)) {
        std::fprintf(stderr, "%s: bad message: %s\n", bench_, why_.c_str());
        return false;
      }
      stream->Add(frame_);
    }
    return true;
  }

 private:
  const char* bench_;
  const std::vector<Camera>& cams_;
  std::vector<std::string> channels_;
  CameraFrame frame_;
  BadReason reason_;
  std::string why_;
};

}  // namespace bench
}  // namespace vsn
