// Capture benchmark: how fast `vsncal capture --log` (and so a live capture)
// gets through the edges' messages, against a same-run baseline that does
// only what every receiver must do (read the log, vsn_blob_list_check,
// decode). Stages: + field validation (ParseBlobList), + synchronization
// (FrameSync), + the whole pipeline with wand identification
// (DatasetFromLog). Scenes: paper8 (8 cameras, 6000 frames) and a 32-camera
// ring. Prints messages per second and the real-time factor at the scene's
// frame rate; JSON in $VSN_BENCH_DIR/capture.json.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <lcm/eventlog.h>

#include "host/lib/live/capture.h"
#include "host/lib/live/lcm_input.h"
#include "host/lib/live/sync.h"
#include "proto/vsn_check.h"
#include "tools/vsnsim/sim.h"
#include "vsn/blob_list_t.hpp"

namespace {

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

struct Row {
  std::string scene;
  int64_t messages = 0;
  double fps = 100;
  int64_t frames = 0;
  double t_decode = 0, t_parse = 0, t_sync = 0, t_full = 0;  // seconds
};

// Reads the log; for each event calls fn(channel, data, len, timestamp).
template <typename Fn>
int64_t ForEachEvent(const std::string& path, Fn&& fn) {
  lcm_eventlog_t* log = lcm_eventlog_create(path.c_str(), "r");
  if (!log) return -1;
  int64_t n = 0;
  while (lcm_eventlog_event_t* ev = lcm_eventlog_read_next_event(log)) {
    fn(std::string(ev->channel, static_cast<size_t>(ev->channellen)), ev->data, ev->datalen,
       ev->timestamp);
    lcm_eventlog_free_event(ev);
    ++n;
  }
  lcm_eventlog_destroy(log);
  return n;
}

bool Bench(const std::string& spec, Row* row) {
  vsn::sim::Scene scene;
  vsn::sim::SimResult res;
  std::string error;
  if (!vsn::sim::PresetScene(spec, &scene, &error) || !vsn::sim::Simulate(scene, &res, &error)) {
    std::fprintf(stderr, "capture_bench: %s\n", error.c_str());
    return false;
  }
  char tmpl[] = "/tmp/vsn_capture_bench_XXXXXX";
  const int fd = mkstemp(tmpl);
  if (fd < 0) return false;
  close(fd);
  const std::string path = tmpl;
  if (!vsn::sim::WriteLcmLog(path, scene, res, &error)) {
    std::fprintf(stderr, "capture_bench: %s\n", error.c_str());
    unlink(path.c_str());
    return false;
  }
  row->scene = spec;
  row->fps = scene.fps;
  row->frames = scene.num_frames;
  const auto& cams = res.dataset.cameras;
  // Baseline: read, check, decode.
  double t0 = Now();
  int64_t decoded = 0;
  row->messages = ForEachEvent(path, [&](const std::string&, const void* d, int n, int64_t) {
    vsn::blob_list_t m;
    if (vsn_blob_list_check(d, n, nullptr, 0) == 0 && m.decode(d, 0, n) == n) ++decoded;
  });
  row->t_decode = Now() - t0;
  // + validation of every field.
  t0 = Now();
  int64_t valid = 0;
  ForEachEvent(path, [&](const std::string& ch, const void* d, int n, int64_t t) {
    vsn::CameraFrame f;
    vsn::BadReason r;
    std::string why;
    if (vsn::ParseBlobList(ch, d, n, t, cams, &f, &r, &why)) ++valid;
  });
  row->t_parse = Now() - t0;
  // + synchronization.
  t0 = Now();
  vsn::SyncOptions so;
  so.num_cameras = static_cast<int>(cams.size());
  vsn::FrameSync sync(so);
  std::vector<vsn::SyncedFrame> out;
  int64_t synced = 0;
  ForEachEvent(path, [&](const std::string& ch, const void* d, int n, int64_t t) {
    vsn::CameraFrame f;
    vsn::BadReason r;
    std::string why;
    if (!vsn::ParseBlobList(ch, d, n, t, cams, &f, &r, &why)) return;
    sync.Add(f, &out);
    synced += static_cast<int64_t>(out.size());
    out.clear();
  });
  sync.Flush(&out);
  synced += static_cast<int64_t>(out.size());
  row->t_sync = Now() - t0;
  // The whole pipeline (wand identification and coverage, dataset).
  t0 = Now();
  vsn::Dataset ds;
  vsn::CaptureStats stats;
  const bool ok = vsn::DatasetFromLog(path, cams, scene.wand, &ds, &stats, &error);
  row->t_full = Now() - t0;
  unlink(path.c_str());
  if (!ok || synced != scene.num_frames || valid != decoded) {
    std::fprintf(stderr, "capture_bench: %s: %s (synced %lld of %d frames)\n", spec.c_str(),
                 error.c_str(), static_cast<long long>(synced), scene.num_frames);
    return false;
  }
  return true;
}

}  // namespace

int main() {
  const std::vector<std::string> specs = {"paper8", "ring:cameras=32,frames=1000"};
  std::vector<Row> rows;
  for (const auto& s : specs) {
    Row r;
    if (!Bench(s, &r)) return 1;
    rows.push_back(r);
  }
  std::printf("%-30s %9s %14s %14s %14s %14s %10s\n", "scene", "messages", "decode (base)",
              "+validate", "+sync", "full capture", "x realtime");
  for (const auto& r : rows) {
    auto rate = [&](double t) { return t > 0 ? r.messages / t : 0.0; };
    std::printf("%-30s %9lld %11.0f/s %11.0f/s %11.0f/s %11.0f/s %9.1fx\n", r.scene.c_str(),
                static_cast<long long>(r.messages), rate(r.t_decode), rate(r.t_parse),
                rate(r.t_sync), rate(r.t_full), (r.frames / r.fps) / r.t_full);
  }
  const char* dir = std::getenv("VSN_BENCH_DIR");
  const std::string path = std::string(dir ? dir : "build/bench") + "/capture.json";
  FILE* f = std::fopen(path.c_str(), "w");
  if (!f) {
    std::fprintf(stderr, "capture_bench: cannot write %s\n", path.c_str());
    return 1;
  }
  std::fprintf(
      f, "{\n  \"benchmark\": \"capture\",\n  \"unit\": \"messages per second\",\n  \"rows\": [\n");
  for (size_t i = 0; i < rows.size(); ++i) {
    const Row& r = rows[i];
    std::fprintf(f,
                 "    {\"scene\": \"%s\", \"messages\": %lld, \"baseline_decode\": %.0f, "
                 "\"validate\": %.0f, \"sync\": %.0f, \"full_capture\": %.0f, "
                 "\"realtime_factor\": %.2f}%s\n",
                 r.scene.c_str(), static_cast<long long>(r.messages), r.messages / r.t_decode,
                 r.messages / r.t_parse, r.messages / r.t_sync, r.messages / r.t_full,
                 (r.frames / r.fps) / r.t_full, i + 1 < rows.size() ? "," : "");
  }
  std::fprintf(f, "  ]\n}\n");
  std::fclose(f);
  return 0;
}
