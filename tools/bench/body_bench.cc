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
#include "vsn/rigid_body_t.hpp"
#include "proto/vsn_channels.h"

namespace {

using vsn::bench::Clock;
using vsn::bench::Percentile;
using vsn::bench::ThreadCpuUs;
using vsn::bench::Us;

constexpr const char* kName = "body_bench";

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
  std::vector<RigidBody> bodies;
  for (size_t b = 0; b < run.layouts.size(); ++b) {
    RigidBody body;
    body.name = "body" + std::to_string(b);
    body.markers = run.layouts[b];
    bodies.push_back(body);
  }
  const int kRuns = 5;
  // Pass 0: markers only (to vsn.markers3d_t); pass 1: with the bodies.
  std::vector<double> best_markers(kFrames, bench::kUntimed);
  std::vector<double> best(kFrames, bench::kUntimed), raw, cpu, decode;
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
      if (n > 0 &&
          lcm_publish(lcm, VSN_CHANNEL_MARKERS3D, buf.data(), static_cast<unsigned>(n)) == 0)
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
      if (n > 0 && lcm_publish(lcm, VSN_CHANNEL_BODIES, buf.data(), static_cast<unsigned>(n)) == 0)
        published++;
      if (rep == kRuns)
        for (const BodyPose& p : f.bodies) poses_out += p.measured;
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
  const std::vector<double> latency = bench::Timed(best),
                            latency_markers = bench::Timed(best_markers);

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
  bench::PrintRow("  markers only: -> markers3d_t (no bodies)", latency_markers);
  bench::PrintRow("  raw (all runs, with preemption)", raw);
  bench::PrintRow("  thread CPU time (all runs)", cpu);
  bench::PrintRow("baseline: validate + decode the 8 messages", decode);
  bench::PrintTargets(best, pass, latency.size(), kRuns, published);
  FILE* f = bench::OpenBenchJson(kName, "bodies.json");
  if (!f) return 1;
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
