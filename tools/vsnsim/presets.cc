// Built-in scenes: paper8 (the paper's virtual platform) and generated rigs.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <sstream>

#include "tools/vsnsim/rng.h"
#include "tools/vsnsim/sim.h"

namespace vsn {
namespace sim {

namespace {

// The paper's intrinsics (k1, k2, mu, mv, u0, v0, k3, k4, k5), 640 x 480.
Camera PaperCamera() {
  Eigen::Matrix<double, 9, 1> p;
  p << 3.992, 1.530, 189.406, 189.345, 320.642, 240.745, -3.82091, 25.2191, -31.1443;
  const Eigen::Matrix<double, 8, 1> f = PaperToFisheye(p);
  Camera c;
  c.model = CameraModelId::kFisheye;
  c.width = 640;
  c.height = 480;
  c.params.assign(f.data(), f.data() + 8);
  return c;
}

// A plumb_bob camera of about the same field of view, for mixed rigs.
Camera PinholeCamera() {
  Camera c;
  c.model = CameraModelId::kPlumbBob;
  c.width = 640;
  c.height = 480;
  c.params = {760.0, 758.0, 319.5, 239.5, -0.12, 0.05, 0.0004, -0.0003, 0.0};
  return c;
}

Box Wall(double x0, double y0, double z0, double x1, double y1, double z1) {
  Box b;
  b.min = Eigen::Vector3d(x0, y0, z0);
  b.max = Eigen::Vector3d(x1, y1, z1);
  return b;
}

// The floor triangle at the centre of the volume's floor.
void DefaultTriangle(Scene* s) {
  const Eigen::Vector3d c(0.5 * (s->volume_min.x() + s->volume_max.x()),
                          0.5 * (s->volume_min.y() + s->volume_max.y()), s->volume_min.z());
  // E, F, G on a line (spacings 0.4 m and 0.6 m), D off it.
  s->has_triangle = true;
  s->triangle.markers.row(0) = (c + Eigen::Vector3d(-0.5, -0.3, 0)).transpose();
  s->triangle.markers.row(1) = (c + Eigen::Vector3d(-0.1, -0.3, 0)).transpose();
  s->triangle.markers.row(2) = (c + Eigen::Vector3d(0.5, -0.3, 0)).transpose();
  s->triangle.markers.row(3) = (c + Eigen::Vector3d(0.0, 0.5, 0)).transpose();
  s->triangle.names = {"E", "F", "G", "D"};
}

void DefaultWandAndTriangle(Scene* s) {
  s->wand.markers = 3;
  s->wand.L_AB = 0.2;
  s->wand.L_BC = 0.4;
  DefaultTriangle(s);
}

void Paper8(Scene* s) {
  s->name = "paper8";
  // The room: 10 x 10 x 2.5 m placed so that the paper's Cam1 (-0.32, -3.38,
  // 2.52) is on its east wall and Cam8 (-7.6, -5.22, 2.5) on its south wall.
  s->volume_min = Eigen::Vector3d(-10.32, -5.22, 0.0);
  s->volume_max = Eigen::Vector3d(-0.32, 4.78, 2.5);
  // Cam1 and Cam8 are the paper's (Table I); Cam2..Cam7 are ours, spaced
  // about 4.4 m apart along the walls from Cam1 round to Cam8.
  const Eigen::Vector3d centres[8] = {
      {-0.32, -3.38, 2.52}, {-0.32, 1.03, 2.48},  {-0.98, 4.78, 2.50},   {-5.39, 4.78, 2.51},
      {-9.80, 4.78, 2.47},  {-10.32, 0.89, 2.53}, {-10.32, -3.52, 2.49}, {-7.60, -5.22, 2.50}};
  const Eigen::Vector3d target(-5.32, -0.22, 1.0);
  for (int i = 0; i < 8; ++i) {
    SimCamera c;
    c.name = "Cam" + std::to_string(i + 1);
    c.camera = PaperCamera();
    c.cam_from_world = LookAt(centres[i], target, 0.0);
    s->cameras.push_back(c);
  }
  // Walls (paper Fig. 7): a full-height partition off the north wall that
  // hides the north-west of the room from Cam3, and a 2 m partition north of
  // Cam8 that hides the south-west part from it.
  s->occluders.push_back(Wall(-2.65, 3.3, 0.0, -2.55, 4.78, 2.5));
  s->occluders.push_back(Wall(-8.8, -2.6, 0.0, -6.7, -2.5, 2.0));
  s->num_frames = 6000;
  s->fps = 100;
  DefaultWandAndTriangle(s);
  Imperfections& imp = s->imperfections;
  imp.pixel_noise = 0.2;
  imp.spurious_rate = 0.02;
  imp.drop_rate = 0.005;
  imp.merge_distance_px = 3.0;
  imp.jitter_s = 20e-6;
  imp.frame_drop_rate = 0.002;
  Rng rng(Hash(s->seed, kStreamPreset, 8));
  imp.clock_offset_s.clear();
  for (int i = 0; i < 8; ++i) imp.clock_offset_s.push_back(rng.Uniform(-2e-3, 2e-3));
}

struct Options {
  std::map<std::string, std::string> kv;
  std::map<std::string, bool> used;
};

bool ParseOptions(const std::string& text, Options* o, std::string* error) {
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty()) continue;
    const size_t eq = item.find('=');
    if (eq == std::string::npos || eq == 0) {
      if (error) *error = "preset option '" + item + "' is not key=value";
      return false;
    }
    o->kv[item.substr(0, eq)] = item.substr(eq + 1);
  }
  return true;
}

bool GetDouble(Options* o, const std::string& key, double* v, std::string* error) {
  auto it = o->kv.find(key);
  if (it == o->kv.end()) return true;
  o->used[key] = true;
  char* end = nullptr;
  const double x = std::strtod(it->second.c_str(), &end);
  if (it->second.empty() || *end != '\0' || !std::isfinite(x)) {
    if (error) *error = "preset option " + key + "=" + it->second + ": not a number";
    return false;
  }
  *v = x;
  return true;
}

bool GetInt(Options* o, const std::string& key, int64_t lo, int64_t hi, int64_t* v,
            std::string* error) {
  auto it = o->kv.find(key);
  if (it == o->kv.end()) return true;
  o->used[key] = true;
  char* end = nullptr;
  const long long x = std::strtoll(it->second.c_str(), &end, 10);
  if (it->second.empty() || *end != '\0' || x < lo || x > hi) {
    if (error)
      *error = "preset option " + key + "=" + it->second + ": expected an integer in " +
               std::to_string(lo) + ".." + std::to_string(hi);
    return false;
  }
  *v = x;
  return true;
}

// M cameras on a circle of `radius` at `height`, looking at the volume's
// centre, alternately a little above and below.
void Ring(int m, double radius, Scene* s) {
  s->name = "ring";
  s->volume_min = Eigen::Vector3d(-3, -3, 0);
  s->volume_max = Eigen::Vector3d(3, 3, 2);
  const Eigen::Vector3d target(0, 0, 1.0);
  for (int i = 0; i < m; ++i) {
    const double a = 2 * M_PI * i / m;
    SimCamera c;
    c.name = "cam" + std::to_string(i);
    c.camera = PaperCamera();
    const Eigen::Vector3d pos(radius * std::cos(a), radius * std::sin(a), 2.5 + 0.1 * (i % 2));
    c.cam_from_world = LookAt(pos, target, 0.0);
    s->cameras.push_back(c);
  }
}

// A corridor along x: cameras every `spacing` metres on alternate sides, each
// looking across, so only neighbours share part of their view.
void Chain(int m, double spacing, Scene* s) {
  s->name = "chain";
  s->volume_min = Eigen::Vector3d(-1.0, -1.0, 0.3);
  s->volume_max = Eigen::Vector3d((m - 1) * spacing + 1.0, 1.0, 2.0);
  for (int i = 0; i < m; ++i) {
    const double side = (i % 2 == 0) ? -1.0 : 1.0;
    SimCamera c;
    c.name = "cam" + std::to_string(i);
    c.camera = PaperCamera();
    const Eigen::Vector3d pos(i * spacing, 2.2 * side, 2.4);
    const Eigen::Vector3d target(i * spacing, -0.8 * side, 0.9);
    c.cam_from_world = LookAt(pos, target, 0.0);
    s->cameras.push_back(c);
  }
}

// M cameras at random around the volume (radius 5..8 m, height 0.5..3.5 m),
// looking at random points of its central part, random roll, a mix of models.
void Random(int m, Scene* s) {
  s->name = "random";
  s->volume_min = Eigen::Vector3d(-3, -3, 0);
  s->volume_max = Eigen::Vector3d(3, 3, 2);
  Rng rng(Hash(s->seed, kStreamPreset, 1));
  for (int i = 0; i < m; ++i) {
    const double a = rng.Uniform(0, 2 * M_PI);
    const double r = rng.Uniform(5, 8);
    const Eigen::Vector3d pos(r * std::cos(a), r * std::sin(a), rng.Uniform(0.5, 3.5));
    const Eigen::Vector3d target(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(0.6, 1.4));
    SimCamera c;
    c.name = "cam" + std::to_string(i);
    c.camera = (i % 3 == 2) ? PinholeCamera() : PaperCamera();
    c.cam_from_world = LookAt(pos, target, rng.Uniform(-0.2, 0.2));
    s->cameras.push_back(c);
  }
}

// ---- sparse: an easyWand-like wind-tunnel recording ------------------------

// A 2560 x 1600 plumb_bob camera of focal f px with a small distortion.
Camera SparseCamera(double f, double dcx, double dcy, double k1) {
  Camera c;
  c.model = CameraModelId::kPlumbBob;
  c.width = 2560;
  c.height = 1600;
  c.params = {f, f * 1.0008, 1279.5 + dcx, 799.5 + dcy, k1, 0.4 * std::abs(k1), 2e-4, -1e-4, 0.0};
  return c;
}

// Four cameras around a 2.0 x 1.2 x 1.0 m test section (x along the flow),
// each 1.3-1.4 m from the section's axis and aimed at a different part of it
// (views about 1.0-1.3 m wide), so that a pair sees the whole wand together
// only where their views overlap.
void Sparse(Scene* s) {
  s->name = "sparse";
  s->volume_min = Eigen::Vector3d(-1.0, -0.6, -0.5);
  s->volume_max = Eigen::Vector3d(1.0, 0.6, 0.5);
  struct Spec {
    Eigen::Vector3d pos, target;
    double f, dcx, dcy, k1, roll;
  };
  const Spec specs[4] = {
      {{-0.6, -1.3, 0.1}, {-0.6, 0.0, 0.0}, 2650, 12, -7, -0.06, 0.02},
      {{0.6, -1.25, 0.3}, {0.55, 0.0, 0.0}, 3050, -9, 5, -0.04, -0.03},
      {{0.2, 1.35, 0.2}, {0.2, 0.0, 0.0}, 3350, 4, 11, -0.05, 0.01},
      {{-0.35, 0.25, 1.35}, {-0.2, 0.0, 0.0}, 2850, -6, -4, -0.03, 0.04},
  };
  for (int i = 0; i < 4; ++i) {
    SimCamera c;
    c.name = "cam" + std::to_string(i + 1);
    c.camera = SparseCamera(specs[i].f, specs[i].dcx, specs[i].dcy, specs[i].k1);
    c.cam_from_world = LookAt(specs[i].pos, specs[i].target, specs[i].roll);
    s->cameras.push_back(c);
  }
  s->wand.markers = 2;
  s->wand.L_AB = 0.2896;
  s->wand.L_BC = 0;
  s->has_triangle = false;
  s->num_frames = 100;
  s->min_range_m = 0.3;
  s->imperfections = Imperfections();
  s->imperfections.pixel_noise = 1.5;
  s->num_points = 300;
}

// What a camera sees of a wand pose: 0 markers, 1 (partial), all, or -1 when
// a marker is near the image border (noise could take it out: not used).
int SeenMarkers(const SceneProjector& proj, const Camera& cam, int c,
                const std::vector<Eigen::Vector3d>& markers) {
  const double margin = 20;  // px, > 10 sigma of the noise
  int n = 0;
  for (const Eigen::Vector3d& m : markers) {
    Eigen::Vector2d uv;
    if (!proj.Project(c, m, &uv)) continue;
    if (uv.x() < margin || uv.y() < margin || uv.x() > cam.width - 1 - margin ||
        uv.y() > cam.height - 1 - margin)
      return -1;
    ++n;
  }
  return n;
}

// The sparse preset's frames: wand poses drawn at random in the test section
// (centre uniform, direction uniform) and kept to fill quotas: per camera
// pair, frames that exactly these two cameras see whole (16, 12, 10, 6, 3, 1,
// the largest to the pair whose views overlap most), the rest seen whole by
// exactly one camera (in turn; every other one also partly, one marker, by
// another). Shuffled. False when the geometry cannot fill them.
bool SparsePath(Scene* s, std::string* error) {
  s->wand_path.clear();
  if (s->num_frames == 0) return true;  // points only
  const int m = static_cast<int>(s->cameras.size());
  const SceneProjector proj(*s);
  const double half = 0.5 * s->wand.Length();
  // The candidates and what each camera sees of them.
  struct Candidate {
    std::vector<Eigen::Vector3d> markers;
    int first = -1, second = -1;  // the cameras that see it whole (at most 2 kept)
    int whole = 0, partial = 0;
  };
  const int kPool = 60000;
  std::vector<Candidate> pool;
  std::vector<int> overlap(static_cast<size_t>(m) * m, 0);
  for (int64_t k = 0; k < kPool; ++k) {
    Rng rng(Hash(s->seed, kStreamPreset, 21, static_cast<uint64_t>(k)));
    Eigen::Vector3d centre, dir;
    for (int a = 0; a < 3; ++a)
      centre[a] = rng.Uniform(s->volume_min[a] + half, s->volume_max[a] - half);
    do {
      dir = Eigen::Vector3d(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
    } while (dir.norm() > 1 || dir.norm() < 0.1);
    dir.normalize();
    Candidate cand;
    for (double off : s->wand.Offsets()) cand.markers.push_back(centre + (off - half) * dir);
    bool ambiguous = false;
    for (int c = 0; c < m && !ambiguous; ++c) {
      const int n = SeenMarkers(proj, s->cameras[c].camera, c, cand.markers);
      if (n < 0) ambiguous = true;
      if (n == s->wand.markers) {
        (cand.first < 0 ? cand.first : cand.second) = c;
        ++cand.whole;
      } else if (n > 0) {
        ++cand.partial;
      }
      if (cand.whole > 2) break;
    }
    if (ambiguous || cand.whole < 1 || cand.whole > 2) continue;
    if (cand.whole == 2) ++overlap[cand.first * m + cand.second];
    pool.push_back(std::move(cand));
  }
  // Quotas: the largest to the pairs that overlap most.
  std::vector<std::pair<int, int>> pairs;  // (-overlap, a * m + b)
  for (int a = 0; a < m; ++a)
    for (int b = a + 1; b < m; ++b) pairs.emplace_back(-overlap[a * m + b], a * m + b);
  std::sort(pairs.begin(), pairs.end());
  const int kQuota[] = {16, 12, 10, 6, 3, 1};
  std::vector<int> pair_quota(static_cast<size_t>(m) * m, 0);
  int total_pairs = 0;
  for (size_t i = 0; i < pairs.size(); ++i) {
    pair_quota[pairs[i].second] = i < 6 ? kQuota[i] : 2;
    total_pairs += pair_quota[pairs[i].second];
  }
  const int singles = s->num_frames - total_pairs;
  if (singles < 0) {
    if (error)
      *error =
          "preset sparse needs frames >= " + std::to_string(total_pairs) + " (its pair quotas)";
    return false;
  }
  std::vector<int> single_quota(2 * m, 0);  // [camera * 2 + (partly seen by another)]
  for (int i = 0; i < singles; ++i) ++single_quota[2 * (i % m) + (i % 2)];
  int missing = s->num_frames;
  for (Candidate& cand : pool) {
    int* slot = cand.whole == 2 ? &pair_quota[cand.first * m + cand.second]
                                : &single_quota[2 * cand.first + (cand.partial > 0 ? 1 : 0)];
    if (*slot == 0) continue;
    --*slot;
    --missing;
    s->wand_path.push_back(std::move(cand.markers));
    if (missing == 0) break;
  }
  if (missing > 0) {
    std::string why;
    for (int a = 0; a < m; ++a) {
      for (int b = a + 1; b < m; ++b)
        if (pair_quota[a * m + b] > 0)
          why += " pair " + std::to_string(a) + "-" + std::to_string(b) + " " +
                 std::to_string(pair_quota[a * m + b]) + ";";
      for (int p = 0; p < 2; ++p)
        if (single_quota[2 * a + p] > 0)
          why += " camera " + std::to_string(a) + (p ? " with a partial view " : " alone ") +
                 std::to_string(single_quota[2 * a + p]) + ";";
    }
    if (error) *error = "preset sparse: the cameras' views leave frames unfilled:" + why;
    return false;
  }
  Rng order(Hash(s->seed, kStreamPreset, 20));
  for (int i = static_cast<int>(s->wand_path.size()) - 1; i > 0; --i)
    std::swap(s->wand_path[i], s->wand_path[static_cast<int>(order.Uniform() * (i + 1))]);
  return true;
}

// ---- annex: a ring of 12 plus a camera linked to one ring camera only ------

// The ring (12 cameras, radius 6 m) and, behind two walls at x = 6.5 and 11 m
// whose doors (|y| < 0.4 m) line up with ring camera 6 only, an annex room
// x in [11.5, 14], |y| < 1.2 with camera 12 in its corner. The wand spends
// alternate blocks of 500 frames in the ring's volume and in the annex.
void Annex(Scene* s) {
  Ring(12, 6.0, s);
  s->name = "annex";
  auto wall = [&](double x) {
    s->occluders.push_back(Wall(x, -8.0, 0.0, x + 0.1, -0.4, 4.0));
    s->occluders.push_back(Wall(x, 0.4, 0.0, x + 0.1, 8.0, 4.0));
  };
  wall(6.5);
  wall(11.0);
  SimCamera c;
  c.name = "annex";
  c.camera = PaperCamera();
  c.cam_from_world = LookAt(Eigen::Vector3d(15.5, 4.5, 2.4), Eigen::Vector3d(12.75, 0, 1.2), 0.0);
  s->cameras.push_back(c);
}

void AnnexPath(Scene* s) {
  Scene annex = *s;  // the annex's volume, another motion
  annex.volume_min = Eigen::Vector3d(11.5, -1.2, 0.3);
  annex.volume_max = Eigen::Vector3d(14.0, 1.2, 2.1);
  annex.seed = Hash(s->seed, kStreamPreset, 30);
  s->wand_path.clear();
  annex.wand_path.clear();
  std::vector<std::vector<Eigen::Vector3d>> path;
  for (int64_t f = 0; f < s->num_frames; ++f)
    path.push_back(WandMarkersAt((f / 500) % 2 ? annex : *s, f));
  s->wand_path = std::move(path);
}

}  // namespace

bool PresetScene(const std::string& spec, Scene* scene, std::string* error) {
  const size_t colon = spec.find(':');
  const std::string name = spec.substr(0, colon);
  Options o;
  if (colon != std::string::npos && !ParseOptions(spec.substr(colon + 1), &o, error)) return false;

  Scene s;
  int64_t seed = 1;
  if (!GetInt(&o, "seed", 0, INT64_MAX, &seed, error)) return false;
  s.seed = static_cast<uint64_t>(seed);
  int64_t cams = name == "chain" ? 6 : 8;
  if (!GetInt(&o, "cameras", 2, 1024, &cams, error)) return false;
  if (name == "paper8") {
    if (o.kv.count("cameras")) {
      if (error)
        *error = "preset paper8 has 8 cameras (option cameras= is for ring, chain, random)";
      return false;
    }
    Paper8(&s);
    int64_t walls = 1;
    if (!GetInt(&o, "walls", 0, 1, &walls, error)) return false;
    if (!walls) s.occluders.clear();
  } else if (name == "ring") {
    double radius = 6.0;
    if (!GetDouble(&o, "radius", &radius, error)) return false;
    Ring(static_cast<int>(cams), radius, &s);
  } else if (name == "chain") {
    double spacing = 1.2;
    if (!GetDouble(&o, "spacing", &spacing, error)) return false;
    Chain(static_cast<int>(cams), spacing, &s);
  } else if (name == "random") {
    Random(static_cast<int>(cams), &s);
  } else if (name == "sparse" || name == "annex") {
    if (o.kv.count("cameras")) {
      if (error) *error = "preset " + name + " has fixed cameras (no option cameras=)";
      return false;
    }
    if (name == "sparse") Sparse(&s);
    if (name == "annex") Annex(&s);
  } else {
    if (error)
      *error = "unknown preset '" + name + "' (paper8, ring, chain, random, sparse, annex)";
    return false;
  }
  if (name == "annex") {
    s.num_frames = 4000;
    DefaultWandAndTriangle(&s);
    s.imperfections.pixel_noise = 1.0;
    s.imperfections.merge_distance_px = 3.0;
  } else if (name != "paper8" && name != "sparse") {
    s.num_frames = name == "chain" ? 6000 : 2000;
    s.fps = 100;
    DefaultWandAndTriangle(&s);
    s.imperfections.pixel_noise = 0.2;
    s.imperfections.merge_distance_px = 3.0;
  }

  // Common options.
  int64_t frames = s.num_frames, triangle = s.has_triangle ? 1 : 0, clean = 0;
  int64_t points = s.num_points;
  if (!GetInt(&o, "frames", 0, 10000000, &frames, error)) return false;
  if (!GetInt(&o, "points", 0, 1000000, &points, error)) return false;
  s.num_points = static_cast<int>(points);
  if (!GetInt(&o, "triangle", 0, 1, &triangle, error)) return false;
  if (!GetInt(&o, "clean", 0, 1, &clean, error)) return false;
  int64_t unsync = 0, timestamps = 0;
  if (!GetInt(&o, "unsync", 0, 1, &unsync, error)) return false;
  if (!GetInt(&o, "timestamps", 0, 1, &timestamps, error)) return false;
  s.free_running = unsync != 0;
  s.write_time = timestamps != 0;
  s.num_frames = static_cast<int>(frames);
  if (triangle && !s.has_triangle) DefaultTriangle(&s);
  s.has_triangle = triangle != 0;
  Imperfections& imp = s.imperfections;
  if (clean) imp = Imperfections();
  double clock = -1, rate_ppm = -1;
  int64_t noise_seed = static_cast<int64_t>(imp.noise_seed);
  if (!GetInt(&o, "noise_seed", 0, INT64_MAX, &noise_seed, error)) return false;
  imp.noise_seed = static_cast<uint64_t>(noise_seed);
  if (!GetDouble(&o, "fps", &s.fps, error) || !GetDouble(&o, "noise", &imp.pixel_noise, error) ||
      !GetDouble(&o, "spurious", &imp.spurious_rate, error) ||
      !GetDouble(&o, "drop", &imp.drop_rate, error) ||
      !GetDouble(&o, "merge", &imp.merge_distance_px, error) ||
      !GetDouble(&o, "jitter", &imp.jitter_s, error) ||
      !GetDouble(&o, "frame_drop", &imp.frame_drop_rate, error) ||
      !GetDouble(&o, "duplicate", &imp.duplicate_rate, error) ||
      !GetDouble(&o, "reorder", &imp.reorder_rate, error) ||
      !GetDouble(&o, "misplaced", &imp.misplaced_rate, error) ||
      !GetDouble(&o, "intrinsics_error", &imp.intrinsics_error, error) ||
      !GetDouble(&o, "clock_offset", &clock, error) ||
      !GetDouble(&o, "rate_ppm", &rate_ppm, error) ||
      !GetDouble(&o, "speed", &s.wand_speed, error) ||
      !GetDouble(&o, "max_range", &s.max_range_m, error))
    return false;
  if (clock >= 0) {
    Rng rng(Hash(s.seed, kStreamPreset, 2));
    imp.clock_offset_s.clear();
    for (size_t i = 0; i < s.cameras.size(); ++i)
      imp.clock_offset_s.push_back(rng.Uniform(-clock, clock));
  }
  // Free-running cameras: phases uniform over one frame period, rate errors
  // uniform in +-rate_ppm (issue 22).
  if (s.free_running) {
    Rng rng(Hash(s.seed, kStreamPreset, 3));
    imp.phase_s.clear();
    for (size_t i = 0; i < s.cameras.size(); ++i)
      imp.phase_s.push_back(std::min(rng.Uniform(0, 1.0 / s.fps), std::nextafter(1.0 / s.fps, 0)));
  }
  if (rate_ppm >= 0) {
    if (!s.free_running) {
      if (error) *error = "preset option rate_ppm needs unsync=1";
      return false;
    }
    Rng rng(Hash(s.seed, kStreamPreset, 4));
    imp.rate_ppm.clear();
    for (size_t i = 0; i < s.cameras.size(); ++i)
      imp.rate_ppm.push_back(rng.Uniform(-rate_ppm, rate_ppm));
  }
  for (const auto& kv : o.kv) {
    if (!o.used.count(kv.first)) {
      if (error) *error = "unknown preset option '" + kv.first + "' for " + name;
      return false;
    }
  }
  // Explicit wand paths, once the frame count and the seed are known.
  if (name == "sparse" && !SparsePath(&s, error)) return false;
  if (name == "annex") AnnexPath(&s);
  if (!ValidateScene(s, error)) return false;
  *scene = std::move(s);
  return true;
}

}  // namespace sim
}  // namespace vsn
