// Benchmark of `vsncal track`'s latency: from the last camera's blob message
// of a trigger to the published vsn.markers3d_t, in process (the same calls
// as the command: ParseBlobList validation+decode, FrameSync, Tracker,
// encode, lcm_publish on memq://), for 8 cameras x 20 markers at 100 Hz
// (paper8's fisheye cameras, 0.2 px noise, 0.2 spurious blobs per
// camera-frame). Baseline, same run: the validation+decode of the trigger's
// 8 messages alone. Targets (issue 10): median < 1 ms, 99th percentile < 5 ms.
// JSON in $VSN_BENCH_DIR/track.json.
#include <lcm/lcm.h>

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "host/lib/lcm_input.h"
#include "host/lib/track_stream.h"
#include "tools/vsnsim/rigid_body.h"
#include "tools/vsnsim/sim.h"
#include "vsn/blob_list_t.hpp"
#include "vsn/markers3d_t.hpp"

namespace {

using Clock = std::chrono::steady_clock;

double Us(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::micro>(b - a).count();
}

double ThreadCpuUs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e6 + ts.tv_nsec * 1e-3;
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(std::ceil(p * v.size())) - 1);
  return v[i];
}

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
  std::vector<std::vector<std::vector<uint8_t>>> msgs(kFrames,
                                                      std::vector<std::vector<uint8_t>>(M));
  std::vector<std::string> channels;
  for (int c = 0; c < M; ++c) channels.push_back("VSN_BLOBS_" + std::to_string(c));
  int64_t blobs_total = 0;
  for (int k = 0; k < kFrames; ++k)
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
      blobs_total += m.num_blobs;
      msgs[k][c].resize(m.getEncodedSize());
      m.encode(msgs[k][c].data(), 0, static_cast<int>(msgs[k][c].size()));
    }

  std::vector<Camera> cams;
  std::vector<Rigid3d> poses;
  for (const auto& c : scene.cameras) {
    cams.push_back(c.camera);
    poses.push_back(c.cam_from_world);
  }
  // The machine is shared: every trigger sequence is replayed kRuns times
  // through a fresh pipeline (deterministic: the same work each time) and
  // each trigger's latency is its smallest over the runs, which removes
  // preemption by other processes but keeps every frame's own cost. The raw
  // figures over all runs and the thread CPU time are printed too.
  // The calibration monitor (host/lib/calib_monitor.h) runs after the frame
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
  std::vector<double> best(kFrames, 1e30), raw, cpu, decode;
  std::vector<double> best_mon(kFrames, 1e30), done_off(kFrames, 1e30), done_mon(kFrames, 1e30);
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
      if (n > 0 && lcm_publish(lcm, "VSN_MARKERS3D", buf.data(), static_cast<unsigned>(n)) == 0)
        published++;
      if (rep == 0) markers_out += static_cast<int64_t>(f.markers.size());
      t_pub = Clock::now();
      cpu_pub = ThreadCpuUs();
    };
    CameraFrame frame;
    BadReason reason;
    std::string why;
    for (int k = 0; k < kFrames; ++k) {
      const int64_t recv = scene.epoch_us + k * 10000 + 2000;
      if (rep == 0) {  // baseline: validation + decode of the trigger's 8 messages
        const auto d0 = Clock::now();
        for (int c = 0; c < M; ++c)
          ParseBlobList(channels[c], msgs[k][c].data(), static_cast<int>(msgs[k][c].size()),
                        recv + c, cams, &frame, &reason, &why);
        decode.push_back(Us(d0, Clock::now()));
      }
      // The pipeline: cameras 0..M-2, then the timed last camera.
      double cpu_last = 0;
      for (int c = 0; c < M; ++c) {
        if (c == M - 1) {
          t_last = Clock::now();
          cpu_last = ThreadCpuUs();
        }
        t_pub = Clock::time_point();
        if (!ParseBlobList(channels[c], msgs[k][c].data(), static_cast<int>(msgs[k][c].size()),
                           recv + c, cams, &frame, &reason, &why)) {
          std::fprintf(stderr, "track_bench: bad message: %s\n", why.c_str());
          return 1;
        }
        stream.Add(frame);
      }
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
  std::vector<double> latency;
  for (double v : best)
    if (v < 1e29) latency.push_back(v);
  const int slowest = static_cast<int>(
      std::max_element(best.begin(), best.end(),
                       [](double x, double y) { return (x < 1e29 ? x : 0) < (y < 1e29 ? y : 0); }) -
      best.begin());

  const auto timed = [](const std::vector<double>& v) {
    std::vector<double> out;
    for (double x : v)
      if (x < 1e29) out.push_back(x);
    return out;
  };
  const std::vector<double> lat_mon = timed(best_mon), d_off = timed(done_off),
                            d_mon = timed(done_mon);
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
  std::printf("%-52s %8.1f us %7.1f us %7.1f us\n", "  raw (all runs, with preemption)",
              Percentile(raw, 0.5), Percentile(raw, 0.99), Percentile(raw, 1.0));
  std::printf("%-52s %8.1f us %7.1f us %7.1f us\n", "  thread CPU time (all runs)",
              Percentile(cpu, 0.5), Percentile(cpu, 0.99), Percentile(cpu, 1.0));
  std::printf("%-52s %8.1f us %7.1f us %7.1f us\n",
              "monitoring off: last message -> processing done", Percentile(d_off, 0.5),
              Percentile(d_off, 0.99), Percentile(d_off, 1.0));
  std::printf("%-52s %8.1f us %7.1f us %7.1f us\n",
              "monitoring on: last message -> published frame", Percentile(lat_mon, 0.5),
              Percentile(lat_mon, 0.99), Percentile(lat_mon, 1.0));
  std::printf("%-52s %8.1f us %7.1f us %7.1f us\n",
              "monitoring on: last message -> processing done", med_mon, p99_mon,
              Percentile(d_mon, 1.0));
  std::printf("monitoring: %zu state changes over %d runs (no camera moved: 0 expected)\n", alarms,
              kRuns);
  std::printf("%-52s %8.1f us %7.1f us %7.1f us\n", "baseline: validate + decode the 8 messages",
              dec, Percentile(decode, 0.99), Percentile(decode, 1.0));
  std::printf("slowest trigger: %d (%.1f us)\n", slowest, best[slowest]);
  std::printf(
      "targets: median < 1000 us, p99 < 5000 us: %s (%zu triggers timed, best of %d runs, %lld "
      "published)\n",
      pass ? "met" : "NOT MET", latency.size(), kRuns, static_cast<long long>(published));
  const char* dir = std::getenv("VSN_BENCH_DIR");
  const std::string path = std::string(dir ? dir : "build/bench") + "/track.json";
  FILE* f = std::fopen(path.c_str(), "w");
  if (!f) {
    std::fprintf(stderr, "track_bench: cannot write %s\n", path.c_str());
    return 1;
  }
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
