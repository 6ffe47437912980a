// Pairwise stage benchmark (CalibrateAllPairs): wall time, pairs calibrated
// and ok, for the default options against a same-run baseline with every
// pair calibrated, k-means++ seeded on all common frames and the pairwise BA
// on the whole subset (the behaviour before the pre-sample, the partner
// limit and ba_max_frames). Wall and process CPU seconds (2 threads).
//   pairwise_bench DATASET_DIR [--no-baseline]   a vsnsim dataset
//   pairwise_bench                               built-in scenes (make bench)
// Writes $VSN_BENCH_DIR/pairwise.json (default build/bench).
#include <time.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "host/lib/calib/pairwise.h"
#include "host/lib/calib/wand_id.h"
#include "tools/vsnsim/sim.h"

namespace {

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double CpuNow() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

struct Run {
  double seconds = 0;      // wall
  double cpu_seconds = 0;  // process CPU (both threads)
  int tried = 0, ok = 0, skipped = 0;
};

Run Time(const vsn::Dataset& ds, const vsn::WandObservations& obs, const vsn::PairwiseOptions& o) {
  Run r;
  const double t0 = Now(), c0 = CpuNow();
  const auto pairs = vsn::CalibrateAllPairs(ds.cameras, obs, ds.wand, o);
  r.seconds = Now() - t0;
  r.cpu_seconds = CpuNow() - c0;
  for (const auto& p : pairs) {
    r.ok += p.ok;
    r.skipped += vsn::IsSkippedPair(p);
    if (!p.ok && !vsn::IsSkippedPair(p) && p.num_common_frames >= o.min_common_frames)
      std::fprintf(stderr, "  pair %d-%d not ok: %s\n", p.cam_a, p.cam_b, p.why.c_str());
  }
  r.tried = static_cast<int>(pairs.size()) - r.skipped;
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::pair<std::string, vsn::Dataset>> scenes;
  bool baseline = true;
  std::string err;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--no-baseline")) {
      baseline = false;
      continue;
    }
    vsn::Dataset ds;
    if (!vsn::ReadDataset(argv[i], &ds, &err)) {
      std::fprintf(stderr, "pairwise_bench: %s\n", err.c_str());
      return 1;
    }
    scenes.emplace_back(argv[i], std::move(ds));
  }
  if (scenes.empty()) {
    for (const char* spec : {"paper8:seed=1", "random:cameras=24,frames=20000,seed=3"}) {
      vsn::sim::Scene s;
      vsn::sim::SimResult r;
      if (!vsn::sim::PresetScene(spec, &s, &err) || !vsn::sim::Simulate(s, &r, &err)) {
        std::fprintf(stderr, "pairwise_bench: %s: %s\n", spec, err.c_str());
        return 1;
      }
      scenes.emplace_back(spec, std::move(r.dataset));
    }
  }
  std::string json = "{\n  \"benchmark\": \"CalibrateAllPairs, 2 threads\",\n  \"results\": [\n";
  std::printf("%-40s %6s %8s %8s %5s %5s %10s %10s %5s %5s\n", "scene", "pairs", "wall_s", "cpu_s",
              "tried", "ok", "base_wall", "base_cpu", "tried", "ok");
  for (size_t k = 0; k < scenes.size(); ++k) {
    const vsn::Dataset& ds = scenes[k].second;
    const vsn::WandObservations obs = vsn::IdentifyWand(ds, vsn::WandIdOptions(), nullptr);
    vsn::PairwiseOptions o;
    const Run now = Time(ds, obs, o);
    Run base;
    if (baseline) {
      o.max_partners_per_camera = 0;
      o.kmeans_candidates_per_k = 0;
      o.ba_max_frames = 0;
      base = Time(ds, obs, o);
    }
    const int m = static_cast<int>(ds.cameras.size());
    std::printf("%-40s %6d %8.3f %8.3f %5d %5d %10.3f %10.3f %5d %5d\n", scenes[k].first.c_str(),
                m * (m - 1) / 2, now.seconds, now.cpu_seconds, now.tried, now.ok, base.seconds,
                base.cpu_seconds, base.tried, base.ok);
    char buf[640];
    std::snprintf(
        buf, sizeof buf,
        "    {\"scene\": \"%s\", \"cameras\": %d, \"seconds\": %.4f, \"cpu_seconds\": %.4f, "
        "\"pairs_tried\": %d, \"pairs_ok\": %d, \"baseline_seconds\": %.4f, "
        "\"baseline_cpu_seconds\": %.4f, \"baseline_pairs_ok\": %d}%s\n",
        scenes[k].first.c_str(), m, now.seconds, now.cpu_seconds, now.tried, now.ok, base.seconds,
        base.cpu_seconds, base.ok, k + 1 < scenes.size() ? "," : "");
    json += buf;
  }
  json += "  ]\n}\n";
  const char* dir = std::getenv("VSN_BENCH_DIR");
  const std::string path = std::string(dir ? dir : "build/bench") + "/pairwise.json";
  if (FILE* f = std::fopen(path.c_str(), "w")) {
    std::fputs(json.c_str(), f);
    std::fclose(f);
  }
  return 0;
}
