// vsnsim: the headless virtual VSN platform (see README "## vsnsim (simulator)").
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "host/lib/dataset.h"
#include "host/lib/io_util.h"
#include "tools/vsnsim/check.h"
#include "tools/vsnsim/rigid_body.h"
#include "tools/vsnsim/sim.h"

namespace {

const char kUsage[] =
    "usage: vsnsim [--preset SPEC | --scene FILE] [options]\n"
    "Simulates a network of IR cameras watching a wand (and a floor triangle).\n"
    "\n"
    "scene:\n"
    "  --preset SPEC        paper8 (default), ring, chain, random, with options, e.g.\n"
    "                       ring:cameras=6,frames=2000 (see README for all options)\n"
    "  --scene FILE         a scene file (YAML or JSON)\n"
    "  --seed N             random seed (default: the scene's, 1 for presets)\n"
    "  --frames N           number of wand frames\n"
    "  --noise PX           pixel noise sigma\n"
    "outputs:\n"
    "  --out DIR            dataset folder (interchange format) with truth/\n"
    "  --log FILE           lcm-logger log of the edges' messages\n"
    "  --frames-dir DIR     rendered 8-bit PGM frames, DIR/cam<i>/frame_<N>.pgm\n"
    "  --render-first N     first frame to render (default 0)\n"
    "  --render-count N     frames to render (default 100, -1 = all)\n"
    "  --publish URL        publish the messages live to an LCM URL\n"
    "  --rate FPS           live publishing rate, frames per second (default: the scene's)\n"
    "  --write-scene FILE   write the scene (re-loadable with --scene)\n"
    "  --rigid-body N       instead of the wand: a rigid body of N markers (1..40) moving\n"
    "                       for --frames triggers; --log gets its messages, --out DIR\n"
    "                       calibration.yaml (the truth) and rigid_body.csv (for vsncal track)\n"
    "  --quiet              no coverage summary\n"
    "  --help               this text\n";

int Usage(const char* why) {
  std::fprintf(stderr, "vsnsim: %s\n%s", why, kUsage);
  return 2;
}

bool ParseInt(const char* s, long long lo, long long hi, long long* v) {
  char* end = nullptr;
  errno = 0;
  const long long x = std::strtoll(s, &end, 10);
  if (errno || *end || end == s || x < lo || x > hi) return false;
  *v = x;
  return true;
}

bool ParseDouble(const char* s, double* v) {
  char* end = nullptr;
  const double x = std::strtod(s, &end);
  if (*end || end == s || !std::isfinite(x)) return false;
  *v = x;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace vsn::sim;
  std::string preset, scene_file, out_dir, log_file, frames_dir, publish_url, write_scene;
  long long seed = -1, frames = -1, render_first = 0, render_count = 100;
  double noise = -1, rate = -1;
  bool quiet = false;
  long long rigid_body = 0;  // markers of a rigid body (tools/vsnsim/rigid_body.h), 0 = wand
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char** v) {
      if (i + 1 >= argc) return false;
      *v = argv[++i];
      return true;
    };
    const char* v = nullptr;
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (a == "--quiet") {
      quiet = true;
    } else if (a == "--preset" || a == "--scene" || a == "--out" || a == "--log" ||
               a == "--frames-dir" || a == "--publish" || a == "--write-scene") {
      if (!value(&v)) return Usage((a + " needs a value").c_str());
      if (a == "--preset") preset = v;
      if (a == "--scene") scene_file = v;
      if (a == "--out") out_dir = v;
      if (a == "--log") log_file = v;
      if (a == "--frames-dir") frames_dir = v;
      if (a == "--publish") publish_url = v;
      if (a == "--write-scene") write_scene = v;
    } else if (a == "--seed") {
      if (!value(&v) || !ParseInt(v, 0, (1LL << 53), &seed))
        return Usage("--seed needs an integer >= 0");
    } else if (a == "--frames") {
      if (!value(&v) || !ParseInt(v, 0, 10000000, &frames)) return Usage("--frames needs 0..10^7");
    } else if (a == "--render-first") {
      if (!value(&v) || !ParseInt(v, 0, 10000000, &render_first))
        return Usage("--render-first needs an integer >= 0");
    } else if (a == "--render-count") {
      if (!value(&v) || !ParseInt(v, -1, 10000000, &render_count))
        return Usage("--render-count needs an integer >= -1");
    } else if (a == "--noise") {
      if (!value(&v) || !ParseDouble(v, &noise) || noise < 0)
        return Usage("--noise needs a number >= 0");
    } else if (a == "--rate") {
      if (!value(&v) || !ParseDouble(v, &rate) || rate < 0)
        return Usage("--rate needs a number >= 0");
    } else if (a == "--rigid-body") {
      if (!value(&v) || !ParseInt(v, 1, 40, &rigid_body)) return Usage("--rigid-body needs 1..40");
    } else {
      return Usage(("unknown argument '" + a + "'").c_str());
    }
  }
  if (!preset.empty() && !scene_file.empty())
    return Usage("--preset and --scene exclude each other");
  if (out_dir.empty() && log_file.empty() && frames_dir.empty() && publish_url.empty() &&
      write_scene.empty())
    return Usage("nothing to do: give --out, --log, --frames-dir, --publish or --write-scene");

  Scene scene;
  std::string error;
  if (!scene_file.empty()) {
    if (!LoadScene(scene_file, &scene, &error)) {
      std::fprintf(stderr, "vsnsim: %s\n", error.c_str());
      return 1;
    }
    if (seed >= 0) scene.seed = static_cast<uint64_t>(seed);
  } else {
    std::string spec = preset.empty() ? "paper8" : preset;
    // The seed goes through the preset (it also places random rigs).
    if (seed >= 0)
      spec += std::string(spec.find(':') == std::string::npos ? ":" : ",") +
              "seed=" + std::to_string(seed);
    if (!PresetScene(spec, &scene, &error)) {
      std::fprintf(stderr, "vsnsim: %s\n", error.c_str());
      return 1;
    }
  }
  if (frames >= 0) scene.num_frames = static_cast<int>(frames);
  if (noise >= 0) scene.imperfections.pixel_noise = noise;
  if (rigid_body > 0) {
    if (!RunRigidBody(scene, static_cast<int>(rigid_body), log_file, out_dir, &error)) {
      std::fprintf(stderr, "vsnsim: %s\n", error.c_str());
      return 1;
    }
    return 0;
  }

  const auto t0 = std::chrono::steady_clock::now();
  SimResult result;
  if (!Simulate(scene, &result, &error)) {
    std::fprintf(stderr, "vsnsim: %s\n", error.c_str());
    return 1;
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!quiet) {
    std::printf("scene %s: %zu cameras, %d frames, %zu blobs, %zu triangle blobs, %.2f s\n",
                scene.name.c_str(), scene.cameras.size(), scene.num_frames,
                result.dataset.blobs.size(), result.dataset.triangle_blobs.size(), secs);
    if (scene.cameras.size() <= 32) {
      std::fputs(ComputeCoverage(scene, result).Summary(30).c_str(), stdout);
    } else {
      std::printf("pair graph (edges with >= 30 common frames): %s\n",
                  ComputeCoverage(scene, result).Connected(30) ? "connected" : "NOT connected");
    }
  }
  if (!write_scene.empty() && !WriteScene(write_scene, scene, &error)) {
    std::fprintf(stderr, "vsnsim: %s\n", error.c_str());
    return 1;
  }
  if (!out_dir.empty()) {
    // The folder as a whole: every file (dataset and truth) to its temporary
    // first, the renames last, so a full disk changes nothing.
    vsn::DeferredRenames whole;
    if (!vsn::WriteDataset(out_dir, result.dataset, &error) ||
        !WriteTruth(out_dir + "/truth", result.truth, scene, &error) || !whole.Publish(&error)) {
      std::fprintf(stderr, "vsnsim: %s\n", error.c_str());
      return 1;
    }
  }
  if (!log_file.empty() && !WriteLcmLog(log_file, scene, result, &error)) {
    std::fprintf(stderr, "vsnsim: %s\n", error.c_str());
    return 1;
  }
  if (!frames_dir.empty()) {
    RenderOptions ro;
    ro.first_frame = render_first;
    ro.num_frames = render_count;
    if (!RenderFrames(frames_dir, scene, result, ro, &error)) {
      std::fprintf(stderr, "vsnsim: %s\n", error.c_str());
      return 1;
    }
  }
  if (!publish_url.empty() &&
      !PublishLive(publish_url, scene, result, rate < 0 ? scene.fps : rate, &error)) {
    std::fprintf(stderr, "vsnsim: %s\n", error.c_str());
    return 1;
  }
  return 0;
}
