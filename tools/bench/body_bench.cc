// Benchmark of `vsncal track --bodies`'s latency: from the last camera's blob
// message of a trigger to the published vsn.rigid_body_t, in process (the
// same calls as the command: ParseBlobList validation+decode, FrameSync,
// Tracker, vsn.markers3d_t encode+publish, BodyTracker, vsn.rigid_body_t
// encode+publish, lcm_publish on memq://), for 8 cameras and 4 bodies of 5
// markers (vsnsim --bodies 4: crossing, 2.5 rad/s spin) at 100 Hz, 0.2 px
// noise, 0.2 spurious blobs per camera-frame. Beside it, the same sequence
// without bodies (to the published vsn.markers3d_t). Targets (issue 19):
// median < 1 ms, 99th percentile < 5 ms. JSON in $VSN_BENCH_DIR/bodies.json.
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
#include "vsn/rigid_body_t.hpp"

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

}  // namespace

int main() {
  using namespace vsn;
  sim::Scene scene;
  std::string error;
  if (!sim::PresetScene("paper8", &scene, &error)) {
    std::fprintf(stderr, "body_bench: %s\n", error.c_str());
    return 1;
  }
  const int M = static_cast<int>(scene.cameras.size());
  const int kBodies = 4, kMarkers = 5, kFrames = 3000;
  sim::BodiesOptions bo;
  bo.num_bodies = kBodies;
  bo.markers_per_body = kMarkers;
  bo.base.num_frames = kFrames;
  bo.base.pixel_noise = 0.2;
  bo.base.spurious_rate = 0.2;
  sim::RigidBodyRun run;
  if (!sim::SimulateBodies(scene, bo, &run, &error)) {
    std::fprintf(stderr, "body_bench: %s\n", error.c_str());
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
  std::vector<RigidBody> bodies;
  for (size_t b = 0; b < run.layouts.size(); ++b) {
    RigidBody body;
    body.name = "body" + std::to_string(b);
    body.markers = run.layouts[b];
    bodies.push_back(body);
  }
  const int kRuns = 5;
  // Pass 0: markers only (to vsn.markers3d_t); pass 1: with the bodies.
  std::vector<double> best_markers(kFrames, 1e30);
  std::vector<double> best(kFrames, 1e30), raw, cpu, decode;
  int64_t markers_out = 0, published = 0, poses_out = 0;
  for (int rep = 0; rep < 2 * kRuns; ++rep) {
    const bool with_bodies = rep >= kRuns;
    TrackStreamOptions opt;
    opt.sync.frame_period_us = 10000;
    TrackStream stream(cams, poses, std::vector<bool>(M, true), opt);
    if (with_bodies) stream.SetBodies(bodies, BodyTrackerOptions());
    vsn::rigid_body_t body_msg;
    lcm_t* lcm = lcm_create("memq://");
    if (!lcm) {
      std::fprintf(stderr, "body_bench: cannot create memq:// LCM\n");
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
      if (!with_bodies) {
        t_pub = Clock::now();
        cpu_pub = ThreadCpuUs();
      }
    };
    stream.on_bodies = [&](const BodyFrame& f, const TrackFrameInfo& info) {
      ToBodiesMessage(f, bodies, info, &body_msg);
      const int n = body_msg.encode(buf.data(), 0, static_cast<int>(buf.size()));
      if (n > 0 && lcm_publish(lcm, "VSN_BODIES", buf.data(), static_cast<unsigned>(n)) == 0)
        published++;
      if (rep == kRuns)
        for (const BodyPose& p : f.bodies) poses_out += p.measured;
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
          std::fprintf(stderr, "body_bench: bad message: %s\n", why.c_str());
          return 1;
        }
        stream.Add(frame);
      }
      if (t_pub == Clock::time_point()) continue;  // not handed out at the last message
      const double us = Us(t_last, t_pub);
      if (!with_bodies) {
        best_markers[k] = std::min(best_markers[k], us);
        continue;
      }
      best[k] = std::min(best[k], us);
      raw.push_back(us);
      cpu.push_back(cpu_pub - cpu_last);
    }
    stream.Flush();
    lcm_destroy(lcm);
  }
  std::vector<double> latency, latency_markers;
  for (double v : best)
    if (v < 1e29) latency.push_back(v);
  for (double v : best_markers)
    if (v < 1e29) latency_markers.push_back(v);
  const int slowest = static_cast<int>(
      std::max_element(best.begin(), best.end(),
                       [](double x, double y) { return (x < 1e29 ? x : 0) < (y < 1e29 ? y : 0); }) -
      best.begin());

  const double med = Percentile(latency, 0.5), p99 = Percentile(latency, 0.99),
               mx = Percentile(latency, 1.0), dec = Percentile(decode, 0.5);
  const bool pass = latency.size() > kFrames * 0.9 && med < 1000 && p99 < 5000;
  std::printf(
      "body_bench: %d cameras, %d bodies x %d markers, %d triggers at 100 Hz, %.1f blobs per "
      "message, %.2f markers and %.2f body poses out per frame\n",
      M, kBodies, kMarkers, kFrames, static_cast<double>(blobs_total) / (kFrames * M),
      static_cast<double>(markers_out) / kFrames, static_cast<double>(poses_out) / kFrames);
  std::printf("%-52s %10s %10s %10s\n", "", "median", "p99", "max");
  std::printf("%-52s %8.1f us %7.1f us %7.1f us\n",
              "latency: last camera's message -> rigid_body_t", med, p99, mx);
  std::printf("%-52s %8.1f us %7.1f us %7.1f us\n", "  markers only: -> markers3d_t (no bodies)",
              Percentile(latency_markers, 0.5), Percentile(latency_markers, 0.99),
              Percentile(latency_markers, 1.0));
  std::printf("%-52s %8.1f us %7.1f us %7.1f us\n", "  raw (all runs, with preemption)",
              Percentile(raw, 0.5), Percentile(raw, 0.99), Percentile(raw, 1.0));
  std::printf("%-52s %8.1f us %7.1f us %7.1f us\n", "  thread CPU time (all runs)",
              Percentile(cpu, 0.5), Percentile(cpu, 0.99), Percentile(cpu, 1.0));
  std::printf("%-52s %8.1f us %7.1f us %7.1f us\n", "baseline: validate + decode the 8 messages",
              dec, Percentile(decode, 0.99), Percentile(decode, 1.0));
  std::printf("slowest trigger: %d (%.1f us)\n", slowest, best[slowest]);
  std::printf(
      "targets: median < 1000 us, p99 < 5000 us: %s (%zu triggers timed, best of %d runs, %lld "
      "published)\n",
      pass ? "met" : "NOT MET", latency.size(), kRuns, static_cast<long long>(published));
  const char* dir = std::getenv("VSN_BENCH_DIR");
  const std::string path = std::string(dir ? dir : "build/bench") + "/bodies.json";
  FILE* f = std::fopen(path.c_str(), "w");
  if (!f) {
    std::fprintf(stderr, "body_bench: cannot write %s\n", path.c_str());
    return 1;
  }
  std::fprintf(f,
               "{\n  \"benchmark\": \"bodies\",\n  \"cameras\": %d,\n  \"bodies\": %d,\n"
               "  \"markers_per_body\": %d,\n  \"markers_only_latency_median_us\": %.2f,\n"
               "  \"markers_only_latency_p99_us\": %.2f,\n"
               "  \"frames_timed\": %zu,\n  \"markers_out_per_frame\": %.3f,\n"
               "  \"latency_median_us\": %.2f,\n  \"latency_p99_us\": %.2f,\n"
               "  \"latency_max_us\": %.2f,\n  \"raw_latency_median_us\": %.2f,\n"
               "  \"raw_latency_p99_us\": %.2f,\n  \"cpu_latency_p99_us\": %.2f,\n"
               "  \"runs\": %d,\n  \"baseline_decode_median_us\": %.2f,\n"
               "  \"target_median_us\": 1000,\n  \"target_p99_us\": 5000,\n  \"met\": %s\n}\n",
               M, kBodies, kMarkers, Percentile(latency_markers, 0.5),
               Percentile(latency_markers, 0.99), latency.size(),
               static_cast<double>(markers_out) / kFrames, med, p99, mx, Percentile(raw, 0.5),
               Percentile(raw, 0.99), Percentile(cpu, 0.99), kRuns, dec, pass ? "true" : "false");
  std::fclose(f);
  return pass ? 0 : 1;
}
