// Simulation of the wand capture and the floor-triangle capture.
#include "tools/vsnsim/sim.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include <Eigen/Geometry>

#include "tools/vsnsim/rng.h"

namespace vsn {
namespace sim {

namespace {

// Camera data precomputed once per simulation.
struct CamCache {
  const Camera* camera = nullptr;
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  Eigen::Vector3d center;
  double max_tan2 = 0;   // plumb_bob: largest (x^2+y^2)/z^2 of the monotonic range
  double max_theta = 0;  // fisheye: largest theta of the monotonic range
  double focal = 0;      // mean focal length, px
};

// Largest incidence angle (fisheye) or normalised radius (plumb_bob) up to
// which the distortion stays monotonic: beyond it a model folds back and
// would put points that are far off-axis into the image.
CamCache MakeCache(const SimCamera& sc) {
  CamCache c;
  c.camera = &sc.camera;
  c.R = sc.cam_from_world.R();
  c.t = sc.cam_from_world.translation;
  c.center = sc.cam_from_world.Center();
  c.focal = sc.camera.MeanFocal();
  const std::vector<double>& p = sc.camera.params;
  if (sc.camera.model == CameraModelId::kFisheye) {
    const double k1 = p[4], k2 = p[5], k3 = p[6], k4 = p[7];
    double theta = 0;
    const double step = 1e-4;
    for (; theta < M_PI / 2; theta += step) {
      const double t2 = theta * theta;
      const double df = 1 + t2 * (3 * k1 + t2 * (5 * k2 + t2 * (7 * k3 + t2 * 9 * k4)));
      if (!(df > 0)) break;
    }
    c.max_theta = std::min(theta, M_PI / 2 - 1e-6);
    c.max_tan2 = std::tan(c.max_theta) * std::tan(c.max_theta);
  } else {
    const double k1 = p[4], k2 = p[5], k3 = p[8];
    double r = 0;
    const double step = 1e-4;
    for (; r < 20; r += step) {
      const double r2 = r * r;
      const double d = 1 + r2 * (3 * k1 + r2 * (5 * k2 + r2 * 7 * k3));  // d(r radial)/dr
      if (!(d > 0)) break;
    }
    c.max_tan2 = r * r;
  }
  return c;
}

void SetCachePose(CamCache* c, const Rigid3d& cam_from_world) {
  c->R = cam_from_world.R();
  c->t = cam_from_world.translation;
  c->center = cam_from_world.Center();
}

bool ProjectCached(const Scene& scene, const CamCache& c, const Eigen::Vector3d& p_world,
                   Eigen::Vector2d* uv, double* distance) {
  const Eigen::Vector3d p = c.R * p_world + c.t;
  if (!(p.z() > 0)) return false;
  const double d = p.norm();
  if (d < scene.min_range_m) return false;
  if (scene.max_range_m > 0 && d > scene.max_range_m) return false;
  const double rho2 = p.x() * p.x() + p.y() * p.y();
  // Both models: tan(theta)^2 = rho^2 / z^2 below the monotonic limit.
  if (rho2 >= c.max_tan2 * p.z() * p.z()) return false;
  if (!c.camera->ImgFromCam(p, uv) || !c.camera->InImage(*uv)) return false;
  for (const Box& b : scene.occluders)
    if (SegmentHitsBox(p_world, c.center, b)) return false;
  if (distance) *distance = d;
  return true;
}

// A projected marker before imperfections.
struct Proj {
  int marker;
  Eigen::Vector2d uv_true;
  double radius_px;
};

// Merges projections closer than merge_px (transitively) into one blob at
// their mean, labelled -2.
void MergeClose(double merge_px, std::vector<Proj>* projs) {
  if (!(merge_px > 0) || projs->size() < 2) return;
  const int n = static_cast<int>(projs->size());
  std::vector<int> group(n);
  for (int i = 0; i < n; ++i) group[i] = i;
  auto root = [&](int i) {
    while (group[i] != i) i = group[i] = group[group[i]];
    return i;
  };
  bool any = false;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      if (((*projs)[i].uv_true - (*projs)[j].uv_true).norm() < merge_px) {
        group[root(j)] = root(i);
        any = true;
      }
  if (!any) return;
  std::vector<Proj> out;
  for (int i = 0; i < n; ++i) {
    if (root(i) != i) continue;
    Proj m{0, Eigen::Vector2d::Zero(), 0};
    int count = 0;
    for (int j = 0; j < n; ++j) {
      if (root(j) != i) continue;
      m.uv_true += (*projs)[j].uv_true;
      m.radius_px = std::max(m.radius_px, (*projs)[j].radius_px);
      m.marker = (*projs)[j].marker;
      ++count;
    }
    m.uv_true /= count;
    if (count > 1) m.marker = -2;
    out.push_back(m);
  }
  *projs = out;
}

// x rounded to the nearest float, as an edge's float32 message carries it.
// The float goes through memory: GCC 12's -O2 SLP vectorizer folded the
// round trip of the two coordinates away, so the release simulator wrote
// unrounded blobs (and its CSV differed from its own LCM log) while the -O1
// ASan build rounded.
double RoundToFloat(double x) {
  float f = static_cast<float>(x);
  __asm__ volatile("" : "+m"(f));
  return static_cast<double>(f);
}

// The seed of the pixel noise and drops (Imperfections::noise_seed).
uint64_t NoiseSeed(const Scene& scene) {
  return scene.imperfections.noise_seed ? scene.imperfections.noise_seed : scene.seed;
}

// Applies drops, noise, spurious blobs, float rounding, raster order and the
// blob cap to one camera-frame; appends to the dataset and truth lists.
// Returns true when the cap was hit.
bool EmitCameraFrame(const Scene& scene, int camera, int64_t frame, uint64_t key,
                     std::vector<Proj>* projs, std::vector<BlobObservation>* blobs,
                     std::vector<Truth::LabelledBlob>* labelled,
                     std::vector<Truth::LabelledBlob>* scratch) {
  const Imperfections& imp = scene.imperfections;
  const Camera& cam = scene.cameras[camera].camera;
  MergeClose(imp.merge_distance_px, projs);
  Rng rng(Hash(NoiseSeed(scene), kStreamNoise, key, static_cast<uint64_t>(camera)));
  // Misplacement has its own stream: it does not shift the noise draws.
  Rng mrng(Hash(scene.seed, kStreamMisplace, key, static_cast<uint64_t>(camera)));
  scratch->clear();
  for (const Proj& p : *projs) {
    Eigen::Vector2d moved = Eigen::Vector2d::Zero();
    bool misplaced = false;
    if (imp.misplaced_rate > 0 && p.marker >= 0 && p.marker <= 2 &&
        mrng.Uniform() < imp.misplaced_rate) {
      const double r = mrng.Uniform(5.0, 50.0), a = mrng.Uniform(0, 2 * M_PI);
      moved = Eigen::Vector2d(r * std::cos(a), r * std::sin(a));
      misplaced = true;
    }
    if (imp.drop_rate > 0 && rng.Uniform() < imp.drop_rate) continue;
    Truth::LabelledBlob b;
    b.frame = frame;
    b.camera = camera;
    b.marker = misplaced ? -3 : p.marker;
    b.uv_true = p.uv_true + moved;
    b.radius_px = p.radius_px;
    b.uv = b.uv_true;
    if (imp.pixel_noise > 0) {
      b.uv.x() += imp.pixel_noise * rng.Gaussian();
      b.uv.y() += imp.pixel_noise * rng.Gaussian();
    }
    b.uv = Eigen::Vector2d(RoundToFloat(b.uv.x()), RoundToFloat(b.uv.y()));
    if (!cam.InImage(b.uv)) continue;
    scratch->push_back(b);
  }
  if (imp.spurious_rate > 0) {
    Rng srng(Hash(scene.seed, kStreamSpurious, key, static_cast<uint64_t>(camera)));
    const int n = srng.Poisson(imp.spurious_rate);
    for (int i = 0; i < n; ++i) {
      Truth::LabelledBlob b;
      b.frame = frame;
      b.camera = camera;
      b.marker = -1;
      b.uv = Eigen::Vector2d(RoundToFloat(srng.Uniform(0, cam.width - 1)),
                             RoundToFloat(srng.Uniform(0, cam.height - 1)));
      b.uv_true = b.uv;
      b.radius_px = srng.Uniform(0.8, 3.0);
      scratch->push_back(b);
    }
  }
  // Raster order (as an edge detector reports them), then the cap.
  std::sort(scratch->begin(), scratch->end(), [](const auto& a, const auto& b) {
    return a.uv.y() != b.uv.y() ? a.uv.y() < b.uv.y() : a.uv.x() < b.uv.x();
  });
  bool overflow = false;
  if (static_cast<int>(scratch->size()) > scene.max_blobs) {
    scratch->resize(scene.max_blobs);
    overflow = true;
  }
  for (const auto& b : *scratch) {
    BlobObservation o;
    o.frame = frame;
    o.camera = camera;
    o.uv = b.uv;
    blobs->push_back(o);
    labelled->push_back(b);
  }
  return overflow;
}

struct Motion {
  double pos_w[3][2], pos_ph[3][2];
  double dir_w[3][2], dir_ph[3][2];
};

Motion MakeMotion(const Scene& scene) {
  Rng rng(Hash(scene.seed, kStreamMotion));
  Motion m;
  for (int a = 0; a < 3; ++a)
    for (int k = 0; k < 2; ++k) {
      m.pos_w[a][k] = scene.wand_speed * rng.Uniform(0.15, 0.45) * (k == 0 ? 1.0 : 1.7);
      m.pos_ph[a][k] = rng.Uniform(0, 2 * M_PI);
      m.dir_w[a][k] = scene.wand_speed * rng.Uniform(0.3, 0.9) * (k == 0 ? 1.0 : 1.9);
      m.dir_ph[a][k] = rng.Uniform(0, 2 * M_PI);
    }
  return m;
}

void WandAtTime(const Scene& scene, const Motion& m, double t, std::vector<Eigen::Vector3d>* out) {
  const double margin = 0.5 * scene.wand.Length() + scene.marker_radius_m;
  Eigen::Vector3d centre, dir;
  for (int a = 0; a < 3; ++a) {
    const double c = 0.5 * (scene.volume_min[a] + scene.volume_max[a]);
    const double h = std::max(0.0, 0.5 * (scene.volume_max[a] - scene.volume_min[a]) - margin);
    centre[a] = c + h * (0.65 * std::sin(m.pos_w[a][0] * t + m.pos_ph[a][0]) +
                         0.35 * std::sin(m.pos_w[a][1] * t + m.pos_ph[a][1]));
    dir[a] = std::sin(m.dir_w[a][0] * t + m.dir_ph[a][0]) +
             0.5 * std::sin(m.dir_w[a][1] * t + m.dir_ph[a][1]);
  }
  const double n = dir.norm();
  dir = n > 1e-9 ? Eigen::Vector3d(dir / n) : Eigen::Vector3d(1, 0, 0);
  const Eigen::Vector3d a = centre - 0.5 * scene.wand.Length() * dir;
  out->clear();
  for (double off : scene.wand.Offsets()) out->push_back(a + off * dir);
}

void WandAt(const Scene& scene, const Motion& m, int64_t frame, std::vector<Eigen::Vector3d>* out) {
  WandAtTime(scene, m, static_cast<double>(frame) / scene.fps, out);
}

// Unpaired background points: candidates uniform in the volume grown by 10 %
// on each side (half of them) or on the faces of the volume grown by 5 %
// (walls, floor, ceiling), observed with the scene's noise, visibility and
// drop rate, kept when >= 2 cameras see them, until num_points are kept (or
// 200 candidates per point were tried). Ids 0.. in order; rows by (point, camera).
void SimulatePoints(const Scene& scene, const std::vector<CamCache>& caches,
                    std::vector<UnpairedObservation>* obs, std::vector<Eigen::Vector3d>* points) {
  const int n = scene.num_points;
  if (n <= 0) return;
  const Imperfections& imp = scene.imperfections;
  const Eigen::Vector3d ext = scene.volume_max - scene.volume_min;
  const Eigen::Vector3d lo = scene.volume_min - 0.1 * ext, hi = scene.volume_max + 0.1 * ext;
  const Eigen::Vector3d flo = scene.volume_min - 0.05 * ext, fhi = scene.volume_max + 0.05 * ext;
  std::vector<UnpairedObservation> seen;
  for (int64_t k = 0; static_cast<int>(points->size()) < n && k < 200LL * n; ++k) {
    Rng rng(Hash(scene.seed, kStreamPoints, static_cast<uint64_t>(k)));
    Eigen::Vector3d p;
    if (rng.Uniform() < 0.5) {
      for (int a = 0; a < 3; ++a) p[a] = rng.Uniform(lo[a], hi[a]);
    } else {
      const int face = std::min(5, static_cast<int>(rng.Uniform() * 6));
      for (int a = 0; a < 3; ++a) p[a] = rng.Uniform(flo[a], fhi[a]);
      p[face / 2] = face % 2 ? fhi[face / 2] : flo[face / 2];
    }
    seen.clear();
    for (int c = 0; c < static_cast<int>(caches.size()); ++c) {
      Eigen::Vector2d uv;
      double dist = 0;
      if (!ProjectCached(scene, caches[c], p, &uv, &dist)) continue;
      Rng nrng(Hash(NoiseSeed(scene), kStreamPointNoise, static_cast<uint64_t>(k),
                    static_cast<uint64_t>(c)));
      if (imp.drop_rate > 0 && nrng.Uniform() < imp.drop_rate) continue;
      if (imp.pixel_noise > 0) {
        uv.x() += imp.pixel_noise * nrng.Gaussian();
        uv.y() += imp.pixel_noise * nrng.Gaussian();
      }
      uv = Eigen::Vector2d(RoundToFloat(uv.x()), RoundToFloat(uv.y()));
      if (!caches[c].camera->InImage(uv)) continue;
      UnpairedObservation o;
      o.point = static_cast<int64_t>(points->size());
      o.camera = c;
      o.uv = uv;
      seen.push_back(o);
    }
    if (seen.size() < 2) continue;
    obs->insert(obs->end(), seen.begin(), seen.end());
    points->push_back(p);
  }
}

}  // namespace

bool SegmentHitsBox(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Box& box) {
  // Slab test on the parametric segment a + s (b - a), s in [0, 1].
  double lo = 0.0, hi = 1.0;
  const Eigen::Vector3d d = b - a;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(d[i]) < 1e-15) {
      if (a[i] < box.min[i] || a[i] > box.max[i]) return false;
      continue;
    }
    double s0 = (box.min[i] - a[i]) / d[i];
    double s1 = (box.max[i] - a[i]) / d[i];
    if (s0 > s1) std::swap(s0, s1);
    lo = std::max(lo, s0);
    hi = std::min(hi, s1);
    if (lo > hi) return false;
  }
  return true;
}

Rigid3d LookAt(const Eigen::Vector3d& position, const Eigen::Vector3d& target, double roll_rad) {
  const Eigen::Vector3d z = (target - position).normalized();
  Eigen::Vector3d up(0, 0, 1);
  if (std::abs(z.dot(up)) > 0.999) up = Eigen::Vector3d(0, 1, 0);
  Eigen::Vector3d x = z.cross(up).normalized();
  Eigen::Vector3d y = z.cross(x);
  // Roll about the optical axis.
  const double c = std::cos(roll_rad), s = std::sin(roll_rad);
  const Eigen::Vector3d xr = c * x + s * y;
  const Eigen::Vector3d yr = -s * x + c * y;
  Eigen::Matrix3d R;
  R.row(0) = xr.transpose();
  R.row(1) = yr.transpose();
  R.row(2) = z.transpose();
  return Rigid3d(R, -(R * position));
}

std::vector<Eigen::Vector3d> WandMarkersAt(const Scene& scene, int64_t frame) {
  if (!scene.wand_path.empty()) return scene.wand_path.at(static_cast<size_t>(frame));
  std::vector<Eigen::Vector3d> out;
  WandAt(scene, MakeMotion(scene), frame, &out);
  return out;
}

std::vector<Eigen::Vector3d> WandMarkersAtTime(const Scene& scene, double time_s) {
  std::vector<Eigen::Vector3d> out;
  WandAtTime(scene, MakeMotion(scene), time_s, &out);
  return out;
}

Rigid3d CameraPoseAt(const Scene& scene, int camera, int64_t trigger) {
  Rigid3d pose = scene.cameras.at(static_cast<size_t>(camera)).cam_from_world;
  for (size_t i = 0; i < scene.camera_motions.size(); ++i) {
    const CameraMotion& m = scene.camera_motions[i];
    if (m.camera != camera) continue;
    Rng rng(Hash(scene.seed, kStreamCameraMotion, static_cast<uint64_t>(camera), i));
    const double a = rng.Uniform(0, 2 * M_PI);
    const Eigen::Vector3d axis(std::cos(a), std::sin(a), 0);  // across the optical axis
    Eigen::Vector3d dir(rng.Gaussian(), rng.Gaussian(), rng.Gaussian());
    dir.normalize();
    double deg = 0, mm = 0;
    if (m.deg_per_min != 0) {
      deg = m.deg_per_min * static_cast<double>(trigger) / scene.fps / 60.0;
    } else if (trigger >= m.trigger) {
      deg = m.deg;
      mm = m.mm;
    }
    if (deg == 0 && mm == 0) continue;
    const Eigen::Quaterniond q(Eigen::AngleAxisd(deg * M_PI / 180, axis));
    pose = Rigid3d(q * pose.rotation, q * pose.translation + mm * 1e-3 * dir);
  }
  return pose;
}

bool ParseCameraMotion(const std::string& text, bool drift, CameraMotion* out, std::string* error) {
  std::vector<double> v;
  size_t a = 0;
  while (a <= text.size()) {
    const size_t b = std::min(text.find(':', a), text.size());
    const std::string part = text.substr(a, b - a);
    char* end = nullptr;
    const double x = std::strtod(part.c_str(), &end);
    if (part.empty() || *end != 0 || !std::isfinite(x)) {
      *error = "'" + text + "': '" + part + "' is not a number";
      return false;
    }
    v.push_back(x);
    a = b + 1;
  }
  const size_t want = drift ? 2 : 4;
  if (v.size() != want) {
    *error = "'" + text + "': expected " +
             (drift ? std::string("CAM:DEG_PER_MIN") : std::string("CAM:TRIGGER:DEG:MM"));
    return false;
  }
  if (v[0] < 0 || v[0] > 4095 || v[0] != std::floor(v[0])) {
    *error = "'" + text + "': the camera must be an index 0..4095";
    return false;
  }
  CameraMotion m;
  m.camera = static_cast<int>(v[0]);
  if (drift) {
    if (!(std::abs(v[1]) <= 60)) {
      *error = "'" + text + "': the drift must be within +-60 degrees per minute";
      return false;
    }
    m.deg_per_min = v[1];
  } else {
    if (v[1] < 0 || v[1] != std::floor(v[1]) || !(std::abs(v[2]) <= 45) ||
        !(std::abs(v[3]) <= 1000)) {
      *error = "'" + text + "': TRIGGER >= 0 (an integer), |DEG| <= 45, |MM| <= 1000";
      return false;
    }
    m.trigger = static_cast<int64_t>(v[1]);
    m.deg = v[2];
    m.mm = v[3];
  }
  *out = m;
  return true;
}

bool ProjectVisibleAt(const Scene& scene, int camera, int64_t trigger,
                      const Eigen::Vector3d& p_world, Eigen::Vector2d* uv) {
  if (scene.camera_motions.empty()) return ProjectVisible(scene, camera, p_world, uv);
  if (camera < 0 || camera >= static_cast<int>(scene.cameras.size())) return false;
  SimCamera sc = scene.cameras[camera];
  sc.cam_from_world = CameraPoseAt(scene, camera, trigger);
  return ProjectCached(scene, MakeCache(sc), p_world, uv, nullptr);
}

bool ProjectVisible(const Scene& scene, int camera, const Eigen::Vector3d& p_world,
                    Eigen::Vector2d* uv) {
  if (camera < 0 || camera >= static_cast<int>(scene.cameras.size())) return false;
  return ProjectCached(scene, MakeCache(scene.cameras[camera]), p_world, uv, nullptr);
}

struct SceneProjector::Impl {
  const Scene* scene = nullptr;
  std::vector<CamCache> caches;
};

SceneProjector::SceneProjector(const Scene& scene) : impl_(std::make_unique<Impl>()) {
  impl_->scene = &scene;
  for (const SimCamera& c : scene.cameras) impl_->caches.push_back(MakeCache(c));
}

SceneProjector::~SceneProjector() = default;

bool SceneProjector::Project(int camera, const Eigen::Vector3d& p_world,
                             Eigen::Vector2d* uv) const {
  if (camera < 0 || camera >= static_cast<int>(impl_->caches.size())) return false;
  return ProjectCached(*impl_->scene, impl_->caches[camera], p_world, uv, nullptr);
}

bool SceneProjector::ProjectAt(int camera, int64_t trigger, const Eigen::Vector3d& p_world,
                               Eigen::Vector2d* uv) const {
  if (camera < 0 || camera >= static_cast<int>(impl_->caches.size())) return false;
  if (impl_->scene->camera_motions.empty())
    return ProjectCached(*impl_->scene, impl_->caches[camera], p_world, uv, nullptr);
  CamCache c = impl_->caches[camera];
  SetCachePose(&c, CameraPoseAt(*impl_->scene, camera, trigger));
  return ProjectCached(*impl_->scene, c, p_world, uv, nullptr);
}

FrameTiming TimingOf(const Scene& scene, int camera, int64_t frame) {
  const Imperfections& imp = scene.imperfections;
  const uint64_t cam = static_cast<uint64_t>(camera);
  const uint64_t f = static_cast<uint64_t>(frame);
  FrameTiming t;
  t.sequence = frame;
  if (imp.frame_drop_rate > 0) {
    Rng r(Hash(scene.seed, kStreamFrameDrop, f, cam));
    t.dropped = r.Uniform() < imp.frame_drop_rate;
  }
  const double period = 1.0 / scene.fps;
  // Free-running cameras: frame j at true time phase + j P / (1 + rate), the
  // board clock (1 + rate) * time + offset (as the dataset's t column).
  const double phase =
      scene.free_running && camera < static_cast<int>(imp.phase_s.size()) ? imp.phase_s[camera] : 0;
  const double rate = scene.free_running && camera < static_cast<int>(imp.rate_ppm.size())
                          ? imp.rate_ppm[camera] * 1e-6
                          : 0;
  const double t_true = phase + static_cast<double>(frame) * period / (1.0 + rate);
  double jitter = 0;
  if (imp.jitter_s > 0) {
    Rng r(Hash(scene.seed, kStreamJitter, f, cam));
    jitter = imp.jitter_s * r.Gaussian();
  }
  const double offset =
      camera < static_cast<int>(imp.clock_offset_s.size()) ? imp.clock_offset_s[camera] : 0.0;
  // Each board booted at a different time: its monotonic clock starts
  // somewhere between 100 s and 10 000 s before trigger 0.
  Rng boot(Hash(scene.seed, kStreamClock, cam));
  const int64_t boot_us = static_cast<int64_t>(boot.Uniform(100.0, 10000.0) * 1e6);
  t.t_mono_us = boot_us + static_cast<int64_t>(std::llround((t_true + jitter) * 1e6));
  t.t_realtime_us =
      scene.epoch_us +
      static_cast<int64_t>(std::llround(((1.0 + rate) * t_true + offset + jitter) * 1e6));
  // Network and processing latency: 0.3 to 2 ms, below 40 % of a frame
  // period so that the messages of consecutive triggers never interleave.
  Rng lat(Hash(scene.seed, kStreamLatency, f, cam));
  const double max_latency = std::min(2e-3, 0.4 * period);
  const double latency = lat.Uniform(0.15, 1.0) * max_latency;
  t.t_receive_us = scene.epoch_us + static_cast<int64_t>(std::llround((t_true + latency) * 1e6));
  return t;
}

bool ValidateScene(const Scene& s, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = "scene '" + s.name + "': " + why;
    return false;
  };
  if (s.cameras.empty()) return fail("no cameras");
  if (s.cameras.size() > 32767) return fail("more than 32767 cameras");
  for (size_t i = 0; i < s.cameras.size(); ++i) {
    const Camera& c = s.cameras[i].camera;
    if (c.width <= 0 || c.height <= 0 || c.width > 32767 || c.height > 32767)
      return fail("camera " + std::to_string(i) + ": bad image size");
    if (static_cast<int>(c.params.size()) != CameraModelNumParams(c.model))
      return fail("camera " + std::to_string(i) + ": wrong number of parameters");
    for (double p : c.params)
      if (!std::isfinite(p)) return fail("camera " + std::to_string(i) + ": parameter not finite");
    if (!(c.params[0] > 0) || !(c.params[1] > 0))
      return fail("camera " + std::to_string(i) + ": focal lengths must be positive");
  }
  if (s.wand.markers != 2 && s.wand.markers != 3) return fail("wand markers must be 2 or 3");
  if (!(s.wand.L_AB > 1e-3) || (s.wand.markers == 3 && !(s.wand.L_BC > 1e-3)))
    return fail("wand lengths must be > 1 mm");
  for (int a = 0; a < 3; ++a)
    if (!(s.volume_max[a] >= s.volume_min[a])) return fail("volume max below min");
  if (s.num_frames < 0 || s.num_frames > 10000000) return fail("frames must be in 0..10^7");
  if (!(s.fps > 0) || s.fps > 10000) return fail("fps must be in (0, 10000]");
  if (s.max_blobs < 1 || s.max_blobs > 40) return fail("max_blobs must be in 1..40");
  if (s.has_triangle && (s.triangle_frames < 0 || s.triangle_frames > 100000))
    return fail("triangle_frames must be in 0..100000");
  const Imperfections& imp = s.imperfections;
  if (!(imp.pixel_noise >= 0) || !(imp.spurious_rate >= 0) || imp.spurious_rate > 100 ||
      !(imp.drop_rate >= 0) || imp.drop_rate > 1 || !(imp.merge_distance_px >= 0) ||
      !(imp.jitter_s >= 0) || !(imp.frame_drop_rate >= 0) || imp.frame_drop_rate > 1 ||
      !(imp.duplicate_rate >= 0) || imp.duplicate_rate > 1 || !(imp.reorder_rate >= 0) ||
      imp.reorder_rate > 1 || !(imp.misplaced_rate >= 0) || imp.misplaced_rate > 1 ||
      !(imp.intrinsics_error >= 0) || imp.intrinsics_error > 0.5)
    return fail(
        "imperfections out of range (rates in [0,1], sigmas >= 0, intrinsics_error <= 0.5)");
  if (s.num_points < 0 || s.num_points > 1000000) return fail("points must be in 0..10^6");
  if (!s.wand_path.empty()) {
    if (static_cast<int>(s.wand_path.size()) != s.num_frames)
      return fail("wand_path needs one entry per frame");
    for (const auto& mk : s.wand_path)
      if (static_cast<int>(mk.size()) != s.wand.markers || !mk.front().allFinite() ||
          !mk.back().allFinite())
        return fail("wand_path entries need the wand's markers, finite");
  }
  if (!imp.clock_offset_s.empty() && imp.clock_offset_s.size() != s.cameras.size())
    return fail("clock_offset_s needs one value per camera");
  if (!imp.phase_s.empty() && imp.phase_s.size() != s.cameras.size())
    return fail("phase_s needs one value per camera");
  if (!imp.rate_ppm.empty() && imp.rate_ppm.size() != s.cameras.size())
    return fail("rate_ppm needs one value per camera");
  for (double ph : imp.phase_s)
    if (!(ph >= 0) || !(ph < 1.0 / s.fps)) return fail("phase_s must be in [0, 1/fps)");
  for (double r : imp.rate_ppm)
    if (!(std::abs(r) <= 1000)) return fail("rate_ppm must be within +-1000");
  for (double o : imp.clock_offset_s)
    if (!(std::abs(o) <= 1e6)) return fail("clock_offset_s must be within +-1e6 s");
  if (s.free_running && !s.wand_path.empty())
    return fail("free-running cameras need the wand motion, not a wand_path");
  for (const Box& b : s.occluders)
    for (int a = 0; a < 3; ++a)
      if (!(b.max[a] >= b.min[a])) return fail("occluder with max below min");
  return true;
}

bool Simulate(const Scene& scene, SimResult* out, std::string* error) {
  if (!ValidateScene(scene, error)) return false;
  const int M = static_cast<int>(scene.cameras.size());
  std::vector<CamCache> caches;
  caches.reserve(M);
  for (const SimCamera& c : scene.cameras) caches.push_back(MakeCache(c));

  SimResult r;
  Dataset& d = r.dataset;
  Truth& truth = r.truth;
  for (int c = 0; c < M; ++c) {
    const SimCamera& sc = scene.cameras[c];
    truth.cameras.push_back(sc.camera);
    truth.cam_from_world.push_back(sc.cam_from_world);
    Camera given = sc.camera;
    const double e = scene.imperfections.intrinsics_error;
    if (e > 0) {
      Rng rng(Hash(scene.seed, kStreamIntrinsics, static_cast<uint64_t>(c)));
      const double factor = rng.Uniform() < 0.5 ? 1.0 - e : 1.0 + e;
      given.params[0] *= factor;  // fx, fy: both models' first two parameters
      given.params[1] *= factor;
    }
    d.cameras.push_back(given);
  }
  d.wand = scene.wand;

  const Motion motion = MakeMotion(scene);
  std::vector<Proj> projs;
  std::vector<Truth::LabelledBlob> scratch;
  std::vector<Eigen::Vector3d> markers;
  truth.wand_frames.reserve(scene.num_frames);
  // Room for every marker seen by every camera (virtual memory: pages are
  // touched only as blobs arrive), capped; saves the copies of growing.
  const size_t bound = std::min<size_t>(
      static_cast<size_t>(scene.num_frames) * M * (scene.wand.markers + 1), size_t{64} << 20);
  d.blobs.reserve(bound);
  truth.blobs.reserve(bound);
  truth.wand_markers.reserve(scene.num_frames);
  // Per camera its clock (free-running or time-stamped scenes).
  const Imperfections& imp = scene.imperfections;
  const bool timed = scene.free_running || scene.write_time;
  const double period = 1.0 / scene.fps;
  if (timed) {
    for (int c = 0; c < M; ++c) {
      Truth::Clock k;
      k.offset_s = c < static_cast<int>(imp.clock_offset_s.size()) ? imp.clock_offset_s[c] : 0.0;
      if (scene.free_running) {
        k.rate = c < static_cast<int>(imp.rate_ppm.size()) ? imp.rate_ppm[c] * 1e-6 : 0.0;
        k.phase_s = c < static_cast<int>(imp.phase_s.size()) ? imp.phase_s[c] : 0.0;
      }
      truth.clocks.push_back(k);
    }
    d.has_time = true;
  }
  // True time of camera c's frame j, and the board time it is stamped with.
  auto true_time = [&](int c, int64_t j) {
    if (!scene.free_running) return static_cast<double>(j) * period;
    return truth.clocks[c].phase_s + static_cast<double>(j) * period / (1.0 + truth.clocks[c].rate);
  };
  auto board_time = [&](int c, int64_t j) {
    double jitter = 0;
    if (imp.jitter_s > 0) {
      Rng jr(Hash(scene.seed, kStreamJitter, static_cast<uint64_t>(j), static_cast<uint64_t>(c)));
      jitter = imp.jitter_s * jr.Gaussian();
    }
    const Truth::Clock& k = truth.clocks[c];
    return (1.0 + k.rate) * true_time(c, j) + k.offset_s + jitter;
  };
  // One camera-frame: the markers projected and emitted (blobs, labels).
  auto emit = [&](int c, int64_t f, const std::vector<Eigen::Vector3d>& mk) {
    if (!scene.camera_motions.empty()) SetCachePose(&caches[c], CameraPoseAt(scene, c, f));
    if (scene.imperfections.frame_drop_rate > 0 && TimingOf(scene, c, f).dropped) {
      truth.dropped_frames.push_back({f, c});
      return;
    }
    projs.clear();
    for (int k = 0; k < static_cast<int>(mk.size()); ++k) {
      Eigen::Vector2d uv;
      double dist = 0;
      if (ProjectCached(scene, caches[c], mk[k], &uv, &dist))
        projs.push_back({k, uv, caches[c].focal * scene.marker_radius_m / dist});
    }
    if (projs.empty() && !(scene.imperfections.spurious_rate > 0)) return;
    const size_t first = d.blobs.size();
    if (EmitCameraFrame(scene, c, f, static_cast<uint64_t>(f), &projs, &d.blobs, &truth.blobs,
                        &scratch))
      truth.overflow_frames.push_back({f, c});
    if (timed) {
      const double t = board_time(c, f);
      for (size_t i = first; i < d.blobs.size(); ++i) d.blobs[i].t = t;
    }
  };
  for (int64_t f = 0; f < scene.num_frames; ++f) {
    if (scene.wand_path.empty())
      WandAt(scene, motion, f, &markers);
    else
      markers = scene.wand_path[static_cast<size_t>(f)];
    truth.wand_frames.push_back(f);
    truth.wand_markers.push_back(markers);
    if (scene.free_running) continue;
    for (int c = 0; c < M; ++c) emit(c, f, markers);
  }
  // Free-running: each camera's own frames j = 0, 1, ... while its true time
  // is inside the capture (rows in (frame, camera) order as the dataset's).
  const double duration = static_cast<double>(scene.num_frames) * period;
  for (int64_t j = 0; scene.free_running; ++j) {
    bool any = false;
    for (int c = 0; c < M; ++c) {
      const double tt = true_time(c, j);
      if (!(tt < duration)) continue;
      any = true;
      WandAtTime(scene, motion, tt, &markers);
      emit(c, j, markers);
    }
    if (!any) break;
  }

  if (!scene.camera_motions.empty())  // the triangle is captured before the motions
    for (int c = 0; c < M; ++c) SetCachePose(&caches[c], scene.cameras[c].cam_from_world);
  if (scene.has_triangle) {
    d.has_triangle = true;
    d.triangle = scene.triangle;
    for (int64_t f = 0; f < scene.triangle_frames; ++f) {
      // Keys of the triangle capture are disjoint from the wand capture's.
      const uint64_t key = (1ULL << 62) | static_cast<uint64_t>(f);
      for (int c = 0; c < M; ++c) {
        projs.clear();
        for (int k = 0; k < 4; ++k) {
          Eigen::Vector2d uv;
          double dist = 0;
          const Eigen::Vector3d p = scene.triangle.markers.row(k).transpose();
          if (ProjectCached(scene, caches[c], p, &uv, &dist))
            projs.push_back({100 + k, uv, caches[c].focal * scene.marker_radius_m / dist});
        }
        EmitCameraFrame(scene, c, f, key, &projs, &d.triangle_blobs, &truth.triangle_blobs,
                        &scratch);
      }
    }
  }
  SimulatePoints(scene, caches, &d.points, &truth.points);
  *out = std::move(r);
  return true;
}

}  // namespace sim
}  // namespace vsn
