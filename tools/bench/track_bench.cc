// Benchmark of `vsncal track`'s latency: from the last camera's blob message
// of a trigger to the published vsn.markers3d_t, in process (the same calls
// as the command: ParseBlobList validation+decode, FrameSync, Tracker,
// encode, lcm_publish on memq://), for 8 cameras x 20 markers at 100 Hz
// (paper8's fisheye cameras, 0.2 px noise, 0.2 spurious blobs per
// camera-frame). Baseline, same run: the validation+decode of the trigger's
// 8 messages alone. Targets (issue 10): median < 1 ms, 99th percentile < 5 ms.
// JSON in $VSN_BENCH_DIR/track.json.
#include <lcm/lcm.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "host/lib/track/track_stream.h"
#include "tools/bench/latency_bench.h"
#include "tools/vsnsim/rigid_body.h"
#include "tools/vsnsim/sim.h"
#include "vsn/markers3d_t.hpp"
#include "proto/vsn_channels.h"

namespace {

using vsn::bench::Clock;
using vsn::bench::Percentile;
using vsn::bench::ThreadCpuUs;
using vsn::bench::Us;

constexpr const char* kName = "track_bench";

// 20 markers spread over a 2 x 2 x 0.8 m volume, at least 0.3 m apart (a
// few bodies' worth; a 20-marker cluster of 30 cm would merge in the images).
std::vector<Eigen::Vector3d> SpreadMarkers(int n) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Eigen::Vector3d> m;
  while (static_cast<int>(m.size()) < n) {
    const Eigen::Vector3d p(u(rng), u(rng), 0.4 * u(rng));
    bool ok = true;
    for (const auto& q : m) ok = ok && (p - q).norm() > 0.3;
    if (ok) m.push_back(p);
  }
  return m;
}

}  // namespace

int main() {
  using namespace vsn;
  sim::Scene scene;
  std::string error;
  if (!sim::PresetScene("paper8", &scene, &error)) {
    std::fprintf(stderr, "track_bench: %s\n", error.c_str());
    return 1;
  }
  const int M = static_cast<int>(scene.cameras.size());
  const int kMarkers = 20, kFrames = 3000;
  sim::RigidBodyOptions ro;
  ro.markers_in_body = SpreadMarkers(kMarkers);
  ro.num_frames = kFrames;
  ro.pixel_noise = 0.2;
  ro.spurious_rate = 0.2;
  ro.speed = 0.6;
  sim::RigidBodyRun run;
  if (!sim::SimulateRigidBody(scene, ro, &run, &error)) {
    std::fprintf(stderr, "track_bench: %s\n", error.c_str());
    return 1;
  }
  // The edges' messages, encoded as they arrive (camera order within a trigger).
  int64_t blobs_total = 0;
  const auto msgs = bench::EncodeBlobMessages(scene, run, kFrames, &blobs_total);

  std::vector<Camera> cams;
  std::vector<Rigid3d> poses;
  bench::SceneCameras(scene, &cams, &poses);
  // The machine is shared: every trigger sequence is replayed kRuns times
  // through a fresh pipeline (deterministic: the same work each time) and
  // each trigger's latency is its smallest over the runs, which removes
  // preemption by other processes but keeps every frame's own cost. The raw
  // figures over all runs and the thread CPU time are printed too.
  // The calibration monitor (host/lib/track/calib_monitor.h) runs after the frame
  // is published: with it on, the publish latency and the time until the
  // last message's processing is done (monitor included) are timed too. The
  // monitored runs refine continuously too (a window solved every 2 s of the
  // 30 s in a worker thread, joined on the frame path 2 s later).
  vsn::CalibrationResult calib;
  calib.num_cameras = M;
  calib.usable = true;
  calib.sigma_px = 0.2;
  for (int c = 0; c < M; ++c) {
    vsn::CameraCalibration cc;
    cc.calibrated = true;
    cc.camera = cams[c];
    cc.cam_from_world = poses[c];
    calib.cameras.push_back(cc);
  }
  const int kRuns = 5;
  std::vector<double> best(kFrames, bench::kUntimed), raw, cpu, decode;
  std::vector<double> best_mon(kFrames, bench::kUntimed), done_off(kFrames, bench::kUntimed),
      done_mon(kFrames, bench::kUntimed);
  size_t alarms = 0;
  int64_t markers_out = 0, published = 0;
  for (int rep = 0; rep < 2 * kRuns; ++rep) {
    const bool mon = rep >= kRuns;
    TrackStreamOptions opt;
    opt.sync.frame_period_us = 10000;
    TrackStream stream(cams, poses, std::vector<bool>(M, true), opt);
    vsn::CalibMonitorOptions mo;
    mo.refine_continuously = true;  // monitoring on: with --refine-continuously's worker thread
    if (mon) stream.EnableMonitor(calib, mo);
    lcm_t* lcm = lcm_create("memq://");
    if (!lcm) {
      std::fprintf(stderr, "track_bench: cannot create memq:// LCM\n");
      return 1;
    }
    std::vector<uint8_t> buf(4096);
    vsn::markers3d_t out;
    Clock::time_point t_last, t_pub;
    double cpu_pub = 0;
    stream.on_frame = [&](const TrackFrame& f, const TrackFrameInfo& info) {
      ToMarkersMessage(f, info, &out);
      const int n = out.encode(buf.data(), 0, static_cast<int>(buf.size()));
      if (n > 0 &&
          lcm_publish(lcm, VSN_CHANNEL_MARKERS3D, buf.data(), static_cast<unsigned>(n)) == 0)
        published++;
      if (rep == 0) markers_out += static_cast<int64_t>(f.markers.size());
      t_pub = Clock::now();
      cpu_pub = ThreadCpuUs();
    };
    bench::TriggerFeeder feeder(kName, cams);
    for (int k = 0; k < kFrames; ++k) {
      const int64_t recv = scene.epoch_us + k * 10000 + 2000;
      // baseline: validation + decode of the trigger's 8 messages
      if (rep == 0) decode.push_back(feeder.DecodeUs(msgs[k], recv));
      // The pipeline: cameras 0..M-2, then the timed last camera.
      double cpu_last = 0;
      if (!feeder.Feed(&stream, msgs[k], recv, &t_last, &cpu_last, &t_pub)) return 1;
      const Clock::time_point t_done = Clock::now();
      if (t_pub == Clock::time_point()) continue;  // not handed out at the last message
      const double us = Us(t_last, t_pub);
      std::vector<double>& done = mon ? done_mon : done_off;
      done[k] = std::min(done[k], Us(t_last, t_done));
      if (mon) {
        best_mon[k] = std::min(best_mon[k], us);
        continue;
      }
      best[k] = std::min(best[k], us);
      raw.push_back(us);
      cpu.push_back(cpu_pub - cpu_last);
    }
    if (mon && stream.monitor()) alarms += stream.monitor()->history().size();
    stream.Flush();
    lcm_destroy(lcm);
  }
  const std::vector<double> latency = bench::Timed(best);

  const std::vector<double> lat_mon = bench::Timed(best_mon), d_off = bench::Timed(done_off),
                            d_mon = bench::Timed(done_mon);
  const double med = Percentile(latency, 0.5), p99 = Percentile(latency, 0.99),
               mx = Percentile(latency, 1.0), dec = Percentile(decode, 0.5);
  const double med_mon = Percentile(d_mon, 0.5), p99_mon = Percentile(d_mon, 0.99);
  const bool pass = latency.size() > kFrames * 0.9 && med < 1000 && p99 < 5000 && med_mon < 1000 &&
                    p99_mon < 5000 && alarms == 0;
  std::printf(
      "track_bench: %d cameras x %d markers, %d triggers at 100 Hz, %.1f blobs per message, %.2f "
      "markers out per frame\n",
      M, kMarkers, kFrames, static_cast<double>(blobs_total) / (kFrames * M),
      static_cast<double>(markers_out) / kFrames);
  std::printf("%-52s %10s %10s %10s\n", "", "median", "p99", "max");
  std::printf("%-52s %8.1f us %7.1f us %7.1f us\n",
              "latency: last camera's message -> published frame", med, p99, mx);
  bench::PrintRow("  raw (all runs, with preemption)", raw);
  bench::PrintRow("  thread CPU time (all runs)", cpu);
  bench::PrintRow("monitoring off: last message -> processing done", d_off);
  bench::PrintRow("monitoring on: last message -> published frame", lat_mon);
  bench::PrintRow("monitoring on: last message -> processing done", d_mon);
  std::printf("monitoring: %zu state changes over %d runs (no camera moved: 0 expected)\n", alarms,
              kRuns);
  bench::PrintRow("baseline: validate + decode the 8 messages", decode);
  bench::PrintTargets(best, pass, latency.size(), kRuns, published);
  FILE* f = bench::OpenBenchJson(kName, "track.json");
  if (!f) return 1;
  std::fprintf(f,
               "{\n  \"benchmark\": \"track\",\n  \"cameras\": %d,\n  \"markers\": %d,\n"
               "  \"frames_timed\": %zu,\n  \"markers_out_per_frame\": %.3f,\n"
               "  \"latency_median_us\": %.2f,\n  \"latency_p99_us\": %.2f,\n"
               "  \"latency_max_us\": %.2f,\n  \"raw_latency_median_us\": %.2f,\n"
               "  \"raw_latency_p99_us\": %.2f,\n  \"cpu_latency_p99_us\": %.2f,\n"
               "  \"runs\": %d,\n  \"baseline_decode_median_us\": %.2f,\n"
               "  \"monitor_done_median_us\": %.2f,\n  \"monitor_done_p99_us\": %.2f,\n"
               "  \"monitor_state_changes\": %zu,\n"
               "  \"target_median_us\": 1000,\n  \"target_p99_us\": 5000,\n  \"met\": %s\n}\n",
               M, kMarkers, latency.size(), static_cast<double>(markers_out) / kFrames, med, p99,
               mx, Percentile(raw, 0.5), Percentile(raw, 0.99), Percentile(cpu, 0.99), kRuns, dec,
               med_mon, p99_mon, alarms, pass ? "true" : "false");
  std::fclose(f);
  return pass ? 0 : 1;
}
