// Global bundle adjustment benchmark: host/lib/optim/bundle_lm.h (the
// pipeline's back end with fixed intrinsics) against Ceres on the same
// problems from the same start, with the linear solvers Ceres offers for
// it: SPARSE_SCHUR (`calibrate --ceres-ba`), DENSE_SCHUR and
// ITERATIVE_SCHUR + SCHUR_JACOBI. Each problem is a scene calibrated by
// `vsncal calibrate`'s pipeline (wand frames, partly seen wands included),
// then every camera turned by 2 mrad and moved by 5 mm and every frame moved
// by 2 mm (one seed): the squared loss, tolerances 1e-10, at most 100
// iterations, 2 threads, and bundle_lm's camera-step stop off, so that every
// solver runs to the same tolerances. Per solver: wall seconds (best of
// --repeat), iterations, final cost, the largest camera-centre difference
// from bundle_lm's solution.
//   bundle_bench [--quick] [--repeat N]
// Writes $VSN_BENCH_DIR/bundle.json (default build/bench).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "host/lib/calib/calibrate.h"
#include "host/lib/optim/bundle.h"
#include "host/lib/optim/bundle_lm.h"
#include "tools/vsnsim/sim.h"

namespace {

struct Solver {
  const char* name;
  bool ceres;
  vsn::CeresLinearSolver linear;
};
const Solver kSolvers[] = {
    {"bundle_lm", false, vsn::CeresLinearSolver::kSparseSchur},
    {"ceres_sparse_schur", true, vsn::CeresLinearSolver::kSparseSchur},
    {"ceres_dense_schur", true, vsn::CeresLinearSolver::kDenseSchur},
    {"ceres_iterative_schur_jacobi", true, vsn::CeresLinearSolver::kIterativeSchurJacobi},
};

void Perturb(vsn::BundleState* st, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01;
  for (size_t c = 0; c < st->cameras.size(); ++c) {
    if (st->PoseFixed(static_cast<int>(c))) continue;
    const Eigen::Vector3d w(n01(rng), n01(rng), n01(rng));
    st->cam_from_ref[c].rotation =
        (Eigen::Quaterniond(Eigen::AngleAxisd(2e-3, w.normalized())) * st->cam_from_ref[c].rotation)
            .normalized();
    st->cam_from_ref[c].translation += 5e-3 * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
  }
  for (auto& f : st->frames) {
    f.point += 2e-3 * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    if (!f.is_point)
      f.dir = (f.dir + 2e-3 * Eigen::Vector3d(n01(rng), n01(rng), n01(rng))).normalized();
  }
}

double MaxCentreDifference(const vsn::BundleState& a, const vsn::BundleState& b) {
  double d = 0;
  for (size_t c = 0; c < a.cameras.size(); ++c)
    d = std::max(d, (a.cam_from_ref[c].Center() - b.cam_from_ref[c].Center()).norm());
  return d;
}

}  // namespace

int main(int argc, char** argv) {
  bool quick =
      std::getenv("VSN_BENCH_QUICK") && std::strcmp(std::getenv("VSN_BENCH_QUICK"), "1") == 0;
  int repeat = 3;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--quick")) {
      quick = true;
    } else if (!std::strcmp(argv[i], "--repeat") && i + 1 < argc) {
      char* end = nullptr;
      const long n = std::strtol(argv[++i], &end, 10);
      if (*end != '\0' || n < 1 || n > 100) {
        std::fprintf(stderr, "bundle_bench: --repeat takes 1..100\n");
        return 2;
      }
      repeat = static_cast<int>(n);
    } else {
      std::fprintf(stderr, "usage: bundle_bench [--quick] [--repeat N]\n");
      return 2;
    }
  }
  std::vector<std::string> specs = {"paper8:seed=1"};
  if (!quick) specs.push_back("random:cameras=24,frames=10000,seed=3");
  std::string json = "{\n  \"benchmark\": \"global BA, bundle_lm against Ceres, 2 threads\",\n";
  json += "  \"repeat\": " + std::to_string(repeat) + ",\n  \"results\": [\n";
  std::printf("%-40s %-30s %8s %5s %16s %12s\n", "scene (cameras, frames, observations)", "solver",
              "wall_s", "iter", "final cost", "centre diff");
  bool first_row = true;
  for (const std::string& spec : specs) {
    vsn::sim::Scene scene;
    vsn::sim::SimResult sim;
    std::string err;
    if (!vsn::sim::PresetScene(spec, &scene, &err) || !vsn::sim::Simulate(scene, &sim, &err)) {
      std::fprintf(stderr, "bundle_bench: %s: %s\n", spec.c_str(), err.c_str());
      return 1;
    }
    vsn::CalibrateOptions copt;
    copt.compute_covariance = false;
    vsn::CalibrationResult r;
    if (!vsn::Calibrate(sim.dataset, copt, &r, &err)) {
      std::fprintf(stderr, "bundle_bench: %s: calibration failed: %s\n", spec.c_str(), err.c_str());
      return 1;
    }
    vsn::BundleState start = r.state;
    Perturb(&start, 7);
    int used = 0;
    for (const auto& o : start.obs) used += start.Used(o);
    const int m = static_cast<int>(start.cameras.size());
    const std::string what = spec + " (" + std::to_string(m) + ", " +
                             std::to_string(start.NumActiveFrames()) + ", " + std::to_string(used) +
                             ")";
    vsn::BundleState reference;
    for (const Solver& s : kSolvers) {
      vsn::BundleOptions o;
      o.loss = vsn::LossKind::kSquared;
      o.max_iterations = 100;
      o.function_tolerance = o.gradient_tolerance = o.parameter_tolerance = 1e-10;
      o.step_sigmas = 0;
      o.num_threads = 2;
      o.use_ceres = s.ceres;
      o.ceres_solver = s.linear;
      double best = HUGE_VAL;
      vsn::BundleState out;
      vsn::BundleSummary sum;
      bool ok = true;
      for (int k = 0; k < repeat; ++k) {
        out = start;
        const auto t0 = std::chrono::steady_clock::now();
        ok = vsn::SolveBundle(o, &out, &sum) && ok;
        best = std::min(
            best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      }
      if (!s.ceres) reference = out;
      const double diff = MaxCentreDifference(out, reference);
      std::printf("%-40s %-30s %8.3f %5d %16.10e %12.3g%s\n", what.c_str(), s.name, best,
                  sum.iterations, sum.final_cost, diff, ok ? "" : " FAILED");
      char buf[512];
      std::snprintf(buf, sizeof buf,
                    "%s    {\"scene\": \"%s\", \"cameras\": %d, \"frames\": %d, \"observations\": "
                    "%d, \"solver\": \"%s\", \"seconds\": %.4f, \"iterations\": %d, "
                    "\"final_cost\": %.10e, \"max_centre_diff_m\": %.3g, \"ok\": %s}",
                    first_row ? "" : ",\n", spec.c_str(), m, start.NumActiveFrames(), used, s.name,
                    best, sum.iterations, sum.final_cost, diff, ok ? "true" : "false");
      json += buf;
      first_row = false;
    }
  }
  json += "\n  ]\n}\n";
  const char* dir = std::getenv("VSN_BENCH_DIR");
  const std::string path = std::string(dir ? dir : "build/bench") + "/bundle.json";
  const std::string tmp = path + ".partial";
  FILE* f = std::fopen(tmp.c_str(), "w");
  if (!f || std::fputs(json.c_str(), f) < 0 || std::fclose(f) != 0 ||
      std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::fprintf(stderr, "bundle_bench: cannot write %s\n", path.c_str());
    return 1;
  }
  return 0;
}
