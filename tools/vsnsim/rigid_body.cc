// A moving rigid body of markers; see rigid_body.h.
#include "tools/vsnsim/rigid_body.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include <Eigen/Geometry>

#include "host/lib/io/calibration_io.h"
#include "host/lib/io/event_log.h"
#include "host/lib/util/io_util.h"
#include "host/lib/track/rigid_body.h"
#include "vsn/blob_list_t.hpp"
#include "proto/vsn_channels.h"

namespace vsn {
namespace sim {

namespace {

// The random source of a run (the distributions keep state between draws).
struct Rng {
  explicit Rng(uint64_t seed) : engine(seed * 0x9E3779B97F4A7C15ULL + 12345) {}
  std::mt19937_64 engine;
  std::normal_distribution<double> gauss{0.0, 1.0};
  std::uniform_real_distribution<double> unif{0.0, 1.0};
};

// A frame's blobs from its markers' world positions (f->markers): per camera
// the visible, not hidden, not lost markers, merged when too close, with
// noise; spurious blobs; shuffled and capped like an edge's list.
void RenderMarkers(const Scene& scene, const SceneProjector& proj, const RigidBodyOptions& options,
                   const std::vector<uint8_t>& hidden, Rng* r, RigidBodyFrame* fp) {
  std::mt19937_64& rng = r->engine;
  std::normal_distribution<double>& gauss = r->gauss;
  std::uniform_real_distribution<double>& unif = r->unif;
  RigidBodyFrame& f = *fp;
  const int k = static_cast<int>(f.trigger);
  const int M = static_cast<int>(scene.cameras.size());
  const int cap = std::min(40, scene.max_blobs);
  f.present.assign(M, 1);
  f.uv.assign(M, {});
  f.label.assign(M, {});
  for (int c = 0; c < M; ++c) {
    if (c == options.dropout_camera && k >= options.dropout_begin && k < options.dropout_end) {
      f.present[c] = 0;
      continue;
    }
    std::vector<Eigen::Vector2d> uv;
    std::vector<int> label;
    for (size_t m = 0; m < f.markers.size(); ++m) {
      if (m < hidden.size() && hidden[m]) continue;
      Eigen::Vector2d p;
      if (!proj.ProjectAt(c, f.trigger, f.markers[m], &p)) continue;
      if (options.drop_rate > 0 && unif(rng) < options.drop_rate) continue;
      uv.push_back(p);
      label.push_back(static_cast<int>(m));
    }
    // Merge markers that project too close together (one blob at their mean).
    if (options.merge_distance_px > 0) {
      for (size_t i = 0; i < uv.size(); ++i)
        for (size_t j = i + 1; j < uv.size();) {
          if ((uv[i] - uv[j]).norm() < options.merge_distance_px) {
            uv[i] = 0.5 * (uv[i] + uv[j]);
            label[i] = -2;
            uv.erase(uv.begin() + static_cast<long>(j));
            label.erase(label.begin() + static_cast<long>(j));
          } else {
            ++j;
          }
        }
    }
    const Camera& cam = scene.cameras[c].camera;
    for (Eigen::Vector2d& p : uv) {
      p += options.pixel_noise * Eigen::Vector2d(gauss(rng), gauss(rng));
      p.x() = std::clamp(p.x(), 0.0, cam.width - 1.0);
      p.y() = std::clamp(p.y(), 0.0, cam.height - 1.0);
    }
    if (options.spurious_rate > 0) {
      std::poisson_distribution<int> poisson(options.spurious_rate);
      const int n = poisson(rng);
      for (int s = 0; s < n; ++s) {
        uv.emplace_back(unif(rng) * (cam.width - 1), unif(rng) * (cam.height - 1));
        label.push_back(-1);
      }
    }
    // Shuffle: an edge reports blobs in raster order, not by marker.
    std::vector<size_t> order(uv.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::shuffle(order.begin(), order.end(), rng);
    for (size_t i = 0; i < order.size() && static_cast<int>(i) < cap; ++i) {
      f.uv[c].push_back(uv[order[i]]);
      f.label[c].push_back(label[order[i]]);
    }
  }
}

}  // namespace

std::vector<Eigen::Vector3d> DefaultRigidBody(int num_markers) {
  static const double kFirst[5][3] = {{0.00, 0.00, 0.00},
                                      {0.21, 0.00, 0.01},
                                      {0.04, 0.16, 0.00},
                                      {-0.11, 0.07, 0.06},
                                      {0.09, -0.13, 0.10}};
  std::vector<Eigen::Vector3d> m;
  for (int i = 0; i < num_markers; ++i) {
    if (i < 5) {
      m.emplace_back(kFirst[i][0], kFirst[i][1], kFirst[i][2]);
    } else {
      const double a = 2.39996 * i, r = 0.18 + 0.006 * i;  // golden-angle spiral
      m.emplace_back(r * std::cos(a), r * std::sin(a), 0.02 * (i % 7) - 0.06);
    }
  }
  return m;
}

Rigid3d RigidBodyPoseAt(const Scene& scene, const RigidBodyOptions& options, int64_t trigger) {
  const double t = static_cast<double>(trigger) / scene.fps * options.speed;
  Eigen::Vector3d mid = 0.5 * (scene.volume_min + scene.volume_max);
  const Eigen::Vector3d half = 0.5 * (scene.volume_max - scene.volume_min);
  mid.z() = scene.volume_min.z() + 0.5 * (scene.volume_max.z() - scene.volume_min.z());
  // Amplitudes: 30 % of the half-extent horizontally, 25 % vertically.
  const Eigen::Vector3d c = mid + Eigen::Vector3d(0.3 * half.x() * std::sin(0.5 * t),
                                                  0.3 * half.y() * std::sin(0.37 * t + 1.0),
                                                  0.25 * half.z() * std::sin(0.61 * t + 2.0));
  const double yaw = 0.9 * t, pitch = 0.35 * std::sin(0.6 * t), roll = 0.25 * std::sin(0.8 * t);
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  return Rigid3d(R, c);
}

bool SimulateRigidBody(const Scene& scene, const RigidBodyOptions& options, RigidBodyRun* run,
                       std::string* error) {
  if (!ValidateScene(scene, error)) return false;
  const std::vector<Eigen::Vector3d> body = options.markers_in_body.empty()
                                                ? DefaultRigidBody(options.num_markers)
                                                : options.markers_in_body;
  if (body.empty() || body.size() > 40 || options.num_frames < 0 || options.pixel_noise < 0 ||
      options.spurious_rate < 0 || options.drop_rate < 0 || options.drop_rate > 1) {
    if (error) *error = "rigid body: 1..40 markers, frames >= 0, noise/spurious/drop >= 0";
    return false;
  }
  run->markers_in_body = body;
  run->frames.assign(static_cast<size_t>(options.num_frames), RigidBodyFrame());
  Rng rng(options.seed);
  const SceneProjector proj(scene);
  for (int k = 0; k < options.num_frames; ++k) {
    RigidBodyFrame& f = run->frames[k];
    f.trigger = k;
    f.world_from_body = RigidBodyPoseAt(scene, options, k);
    for (const Eigen::Vector3d& p : body) f.markers.push_back(f.world_from_body * p);
    RenderMarkers(scene, proj, options, {}, &rng, &f);
  }
  return true;
}

bool WriteRigidBodyLog(const std::string& path, const Scene& scene, const RigidBodyRun& run,
                       std::string* error) {
  AtomicFile log;  // the one atomic writer (fresh temporary, checked writes)
  if (!log.Open(path, error)) return false;
  const int M = static_cast<int>(scene.cameras.size());
  const double period_us = 1e6 / scene.fps;
  struct Ev {
    int64_t recv;
    int camera;
    std::vector<uint8_t> data;
  };
  int64_t eventnum = 0;
  bool ok = true;
  std::vector<int64_t> last_seq(M, -1);
  std::vector<Ev> evs;
  for (const RigidBodyFrame& f : run.frames) {
    evs.clear();
    const int64_t t_us = scene.epoch_us + std::llround(f.trigger * period_us);
    for (int c = 0; c < M; ++c) {
      if (!f.present[c]) continue;
      const Camera& cam = scene.cameras[c].camera;
      vsn::blob_list_t msg;
      msg.camera_id = static_cast<int16_t>(c);
      msg.sequence = f.trigger + 1000 * (c + 1);
      msg.t_mono_us = 5000000 + c * 777 + std::llround(f.trigger * period_us);
      msg.t_realtime_us = t_us;
      msg.exposure_us = 500;
      msg.gain = 1.0f;
      msg.width = static_cast<int16_t>(cam.width);
      msg.height = static_cast<int16_t>(cam.height);
      msg.threshold = 40;
      msg.frames_dropped =
          last_seq[c] >= 0 ? static_cast<int32_t>(msg.sequence - last_seq[c] - 1) : 0;
      msg.flags = msg.frames_dropped > 0 ? vsn::blob_list_t::FLAG_FRAMES_DROPPED : 0;
      last_seq[c] = msg.sequence;
      for (const Eigen::Vector2d& p : f.uv[c]) {
        vsn::blob_t b;
        b.u = static_cast<float>(p.x());
        b.v = static_cast<float>(p.y());
        b.area = 12;
        b.intensity = 1200.0f;
        b.peak = 200;
        b.mxx = b.myy = 1.0f;
        b.mxy = 0.0f;
        msg.blobs.push_back(b);
      }
      msg.num_blobs = static_cast<int16_t>(msg.blobs.size());
      Ev e;
      e.recv = t_us + 2000 + 150 * c;  // exposure, readout, detection, network
      e.camera = c;
      e.data.resize(static_cast<size_t>(msg.getEncodedSize()));
      msg.encode(e.data.data(), 0, static_cast<int>(e.data.size()));
      evs.push_back(std::move(e));
    }
    for (const Ev& e : evs) {
      const std::string channel = VSN_CHANNEL_BLOBS_PREFIX + std::to_string(e.camera);
      if (!WriteLogEvent(log.file(), eventnum++, e.recv, channel, e.data.data(),
                         static_cast<int32_t>(e.data.size())))
        ok = false;
    }
    if (!ok) break;
  }
  if (!ok) {
    if (error) *error = path + ": write failed";
    return false;  // ~AtomicFile removes the temporary
  }
  return log.Commit(error);
}

bool WriteRigidBodyTruth(const std::string& path, const RigidBodyRun& run, std::string* error) {
  AtomicFile out;
  if (!out.Open(path, error)) return false;
  FILE* f = out.file();
  std::fprintf(f, "trigger,marker,x,y,z\n");
  for (const RigidBodyFrame& fr : run.frames)
    for (size_t m = 0; m < fr.markers.size(); ++m)
      std::fprintf(f, "%lld,%zu,%.9g,%.9g,%.9g\n", static_cast<long long>(fr.trigger), m,
                   fr.markers[m].x(), fr.markers[m].y(), fr.markers[m].z());
  return out.Commit(error);
}

bool WriteTrueCalibration(const std::string& path, const Scene& scene, std::string* error) {
  CalibrationResult r;
  r.usable = true;
  r.all_calibrated = true;
  r.num_cameras = static_cast<int>(scene.cameras.size());
  r.reference_camera = 0;
  r.world_frame = "triangle";
  r.ref_from_world = scene.cameras.empty() ? Rigid3d() : scene.cameras[0].cam_from_world;
  r.sigma_px = scene.imperfections.pixel_noise;  // the monitor's sigma (issue 18)
  for (const SimCamera& c : scene.cameras) {
    CameraCalibration cc;
    cc.calibrated = true;
    cc.camera = c.camera;
    cc.cam_from_world = c.cam_from_world;
    r.cameras.push_back(cc);
  }
  return WriteCalibration(path, r, error);
}

bool RunRigidBody(const Scene& scene, int num_markers, const std::string& log_path,
                  const std::string& out_dir, std::string* error) {
  RigidBodyOptions o;
  o.num_markers = num_markers;
  o.num_frames = scene.num_frames;
  o.pixel_noise = scene.imperfections.pixel_noise;
  o.spurious_rate = scene.imperfections.spurious_rate;
  o.drop_rate = scene.imperfections.drop_rate;
  o.seed = scene.seed;
  RigidBodyRun run;
  if (!SimulateRigidBody(scene, o, &run, error)) return false;
  if (!log_path.empty() && !WriteRigidBodyLog(log_path, scene, run, error)) return false;
  if (!out_dir.empty()) {
    if (!MakeDirs(out_dir, error) ||
        !WriteTrueCalibration(out_dir + "/calibration.yaml", scene, error) ||
        !WriteRigidBodyTruth(out_dir + "/rigid_body.csv", run, error))
      return false;
    if (!scene.camera_motions.empty() &&
        !WriteCameraPoses(out_dir + "/camera_poses.csv", scene, o.num_frames, error))
      return false;
  }
  return true;
}

std::vector<std::vector<Eigen::Vector3d>> BodyLayouts(int num_bodies, int markers_per_body,
                                                      bool symmetric) {
  std::vector<std::vector<Eigen::Vector3d>> out;
  std::mt19937_64 rng(0xB0D1E5);
  std::uniform_real_distribution<double> unif(0.0, 1.0);
  auto centered = [](std::vector<Eigen::Vector3d> m) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3d& p : m) c += p;
    c /= static_cast<double>(m.size());
    for (Eigen::Vector3d& p : m) p -= c;
    return m;
  };
  for (int b = 0; b < num_bodies; ++b) {
    if (b == 0 && symmetric) {
      // A regular polygon, 12 cm radius, perturbed by at most 0.5 mm.
      std::vector<Eigen::Vector3d> m;
      for (int i = 0; i < markers_per_body; ++i) {
        const double a = 2 * M_PI * i / markers_per_body;
        m.emplace_back(0.12 * std::cos(a) + 0.0005 * (unif(rng) - 0.5),
                       0.12 * std::sin(a) + 0.0005 * (unif(rng) - 0.5), 0.0005 * unif(rng));
      }
      out.push_back(centered(m));
      continue;
    }
    std::vector<Eigen::Vector3d> best;
    double best_sep = -1;
    for (int attempt = 0; attempt < 400 && best_sep < 0.012; ++attempt) {
      std::vector<Eigen::Vector3d> m;
      for (int i = 0; i < markers_per_body; ++i) {
        const double a = 2 * M_PI * unif(rng), r = 0.08 + 0.09 * unif(rng);
        m.emplace_back(r * std::cos(a), r * std::sin(a), 0.06 * (unif(rng) - 0.5));
      }
      m = centered(m);
      double spacing = 1;
      for (size_t i = 0; i < m.size(); ++i)
        for (size_t j = i + 1; j < m.size(); ++j) spacing = std::min(spacing, (m[i] - m[j]).norm());
      if (spacing < 0.04) continue;
      double sep = SelfSwapRisk(m).distance_difference_mm * 1e-3;
      for (const auto& o : out)
        sep = std::min(sep, CrossSwapRisk(m, o).distance_difference_mm * 1e-3);
      if (sep > best_sep) best_sep = sep, best = m;
    }
    out.push_back(best);
  }
  return out;
}

Rigid3d BodiesPoseAt(const Scene& scene, const BodiesOptions& options, int body, int64_t trigger) {
  const double t =
      options.still ? 0.0 : static_cast<double>(trigger) / scene.fps * options.base.speed;
  const Eigen::Vector3d mid = 0.5 * (scene.volume_min + scene.volume_max);
  const Eigen::Vector3d half = 0.5 * (scene.volume_max - scene.volume_min);
  const int n = std::max(1, options.num_bodies);
  const double dir = body % 2 ? -1.0 : 1.0;
  const double phase = 2 * M_PI * body / n;
  const double th = dir * 0.7 * t + phase;
  const double radius = 0.3 * std::min(half.x(), half.y());
  const Eigen::Vector3d c =
      mid + Eigen::Vector3d(radius * std::cos(th), 0.8 * radius * std::sin(th),
                            0.12 * (body - 0.5 * (n - 1)) + 0.04 * std::sin(0.9 * t + body));
  const double yaw = dir * options.yaw_rate * t + body;
  const double pitch = 0.3 * std::sin(1.3 * t + body), roll = 0.3 * std::sin(1.1 * t + 2 * body);
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  return Rigid3d(R, c);
}

bool SimulateBodies(const Scene& scene, const BodiesOptions& options, RigidBodyRun* run,
                    std::string* error) {
  if (!ValidateScene(scene, error)) return false;
  const RigidBodyOptions& base = options.base;
  if (options.num_bodies < 1 || options.num_bodies > 16 || options.markers_per_body < 3 ||
      options.markers_per_body > 12 || options.only_body >= options.num_bodies ||
      options.occlusion < 0 || options.occlusion > 0.5 || base.num_frames < 0 ||
      base.pixel_noise < 0 || base.spurious_rate < 0 || base.drop_rate < 0 || base.drop_rate > 1) {
    if (error)
      *error =
          "bodies: 1..16 bodies of 3..12 markers, body index below the count, occlusion "
          "0..0.5, frames >= 0, noise/spurious/drop >= 0";
    return false;
  }
  run->layouts = BodyLayouts(options.num_bodies, options.markers_per_body, options.symmetric);
  std::vector<int> bodies;
  for (int b = 0; b < options.num_bodies; ++b)
    if (options.only_body < 0 || b == options.only_body) bodies.push_back(b);
  run->marker_body.clear();
  run->marker_index.clear();
  for (int b : bodies)
    for (int m = 0; m < options.markers_per_body; ++m) {
      run->marker_body.push_back(b);
      run->marker_index.push_back(m);
    }
  run->markers_in_body = run->layouts[bodies[0]];
  const size_t nm = run->marker_body.size();
  run->frames.assign(static_cast<size_t>(base.num_frames), RigidBodyFrame());
  Rng rng(base.seed);
  const SceneProjector proj(scene);
  // Occlusion episodes: each marker hidden from every camera for windows of
  // 15 frames (phase per marker), a window with probability `occlusion`.
  std::vector<std::vector<uint8_t>> hidden(static_cast<size_t>(base.num_frames),
                                           std::vector<uint8_t>(nm, 0));
  if (options.occlusion > 0) {
    std::mt19937_64 occ(base.seed * 7919 + 17);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (size_t m = 0; m < nm; ++m) {
      const int phase = static_cast<int>(u(occ) * 15);
      bool h = false;
      for (int k = 0; k < base.num_frames; ++k) {
        if ((k + phase) % 15 == 0) h = u(occ) < options.occlusion;
        hidden[k][m] = h;
      }
    }
  }
  for (int k = 0; k < base.num_frames; ++k) {
    RigidBodyFrame& f = run->frames[k];
    f.trigger = k;
    for (int b = 0; b < options.num_bodies; ++b)
      f.body_poses.push_back(BodiesPoseAt(scene, options, b, k));
    f.world_from_body = f.body_poses[bodies[0]];
    for (size_t m = 0; m < nm; ++m)
      f.markers.push_back(f.body_poses[run->marker_body[m]] *
                          run->layouts[run->marker_body[m]][run->marker_index[m]]);
    RenderMarkers(scene, proj, base, hidden[k], &rng, &f);
  }
  return true;
}

bool WriteBodiesTruth(const std::string& path, const RigidBodyRun& run, std::string* error) {
  AtomicFile out;
  if (!out.Open(path, error)) return false;
  FILE* f = out.file();
  std::fprintf(f, "trigger,body,x,y,z,qw,qx,qy,qz\n");
  std::vector<int> bodies = run.marker_body;
  bodies.erase(std::unique(bodies.begin(), bodies.end()), bodies.end());
  for (const RigidBodyFrame& fr : run.frames)
    for (int b : bodies) {
      const Rigid3d& p = fr.body_poses[b];
      Eigen::Quaterniond q = p.rotation;
      if (q.w() < 0) q.coeffs() = -q.coeffs();
      std::fprintf(f, "%lld,body%d,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n",
                   static_cast<long long>(fr.trigger), b, p.translation.x(), p.translation.y(),
                   p.translation.z(), q.w(), q.x(), q.y(), q.z());
    }
  return out.Commit(error);
}

bool RunBodies(const Scene& scene, const BodiesOptions& options, const std::string& log_path,
               const std::string& out_dir, std::string* error) {
  RigidBodyRun run;
  if (!SimulateBodies(scene, options, &run, error)) return false;
  if (!log_path.empty() && !WriteRigidBodyLog(log_path, scene, run, error)) return false;
  if (out_dir.empty()) return true;
  if (!MakeDirs(out_dir, error) ||
      !WriteTrueCalibration(out_dir + "/calibration.yaml", scene, error) ||
      !WriteBodiesTruth(out_dir + "/bodies.csv", run, error))
    return false;
  if (!scene.camera_motions.empty() &&
      !WriteCameraPoses(out_dir + "/camera_poses.csv", scene, options.base.num_frames, error))
    return false;
  AtomicFile mk;
  if (!mk.Open(out_dir + "/body_markers.csv", error)) return false;
  std::fprintf(mk.file(), "trigger,body,marker,x,y,z\n");
  for (const RigidBodyFrame& fr : run.frames)
    for (size_t m = 0; m < fr.markers.size(); ++m)
      std::fprintf(mk.file(), "%lld,body%d,%d,%.9g,%.9g,%.9g\n", static_cast<long long>(fr.trigger),
                   run.marker_body[m], run.marker_index[m], fr.markers[m].x(), fr.markers[m].y(),
                   fr.markers[m].z());
  if (!mk.Commit(error)) return false;
  for (size_t b = 0; b < run.layouts.size(); ++b) {
    RigidBody body;
    body.name = "body" + std::to_string(b);
    body.markers = run.layouts[b];
    const SwapRisk r = SelfSwapRisk(body.markers);
    body.min_distance_difference_mm = r.distance_difference_mm;
    body.swap_error_mm = r.pose_error_mm;
    body.swap_error_deg = r.pose_error_deg;
    if (!WriteRigidBody(out_dir + "/" + body.name + ".yaml", body, error)) return false;
  }
  return true;
}

}  // namespace sim
}  // namespace vsn
