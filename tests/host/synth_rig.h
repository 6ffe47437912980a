// Small synthetic rigs for the front-half tests (wand identification,
// essential matrix, pairwise): cameras on a ring looking at a volume, a wand
// at random poses in it, blobs with noise, spurious blobs and a shuffled
// order, plus the truth label of every blob. Projection only through the
// shared camera models.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "host/lib/camera/camera.h"
#include "host/lib/dataset/dataset.h"
#include "host/lib/geometry/geometry.h"

namespace synth {

inline vsn::Camera PaperFisheye() {
  Eigen::Matrix<double, 9, 1> p;
  p << 3.992, 1.530, 189.406, 189.345, 320.642, 240.745, -3.82091, 25.2191, -31.1443;
  const auto f = vsn::PaperToFisheye(p);
  vsn::Camera c;
  c.model = vsn::CameraModelId::kFisheye;
  c.width = 640;
  c.height = 480;
  c.params.assign(f.data(), f.data() + 8);
  return c;
}

// A wide fisheye (about 180 degrees across the image diagonal).
inline vsn::Camera WideFisheye() {
  vsn::Camera c;
  c.model = vsn::CameraModelId::kFisheye;
  c.width = 1280;
  c.height = 1024;
  c.params = {330.0, 330.0, 640.5, 511.5, 0.02, -0.01, 0.002, -0.0005};
  return c;
}

inline vsn::Camera Pinhole() {
  vsn::Camera c;
  c.model = vsn::CameraModelId::kPlumbBob;
  c.width = 1280;
  c.height = 1024;
  c.params = {900.0, 905.0, 642.3, 511.7, -0.21, 0.08, 0.0012, -0.0007, -0.015};
  return c;
}

// cam_from_world of a camera at `pos` looking at `target`, world z up, image
// x right, y down.
inline vsn::Rigid3d LookAt(const Eigen::Vector3d& pos, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - pos).normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());
  if (x.norm() < 1e-9) x = Eigen::Vector3d::UnitX();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R;  // rows: camera axes in world
  R.row(0) = x;
  R.row(1) = y;
  R.row(2) = z;
  return vsn::Rigid3d(R, -R * pos);
}

struct Rig {
  std::vector<vsn::Camera> cameras;
  std::vector<vsn::Rigid3d> cam_from_world;
};

// m cameras on a circle of `radius` at `height`, looking at (0, 0, 1).
inline Rig Ring(int m, const vsn::Camera& cam, double radius = 3.5, double height = 2.5) {
  Rig rig;
  for (int i = 0; i < m; ++i) {
    const double a = 2 * M_PI * i / m + 0.3;
    rig.cameras.push_back(cam);
    rig.cam_from_world.push_back(
        LookAt(Eigen::Vector3d(radius * std::cos(a), radius * std::sin(a), height),
               Eigen::Vector3d(0, 0, 1.0)));
  }
  return rig;
}

struct Sim {
  vsn::Dataset ds;
  std::vector<int> label;  // per ds.blobs entry: marker 0..2, or -1 spurious
  std::vector<std::vector<Eigen::Vector3d>> markers;  // per frame, world A, B[, C]
};

struct SimOptions {
  int frames = 500;
  double noise_px = 0.0;       // Gaussian sigma per axis
  double spurious_rate = 0.0;  // probability of one spurious blob per camera-frame
  double half_extent = 0.8;    // wand centre uniform in [-h, h]^2 x [1 - h/2, 1 + h/2]
  uint64_t seed = 1;
};

// Projects a random wand per frame into every camera; markers outside the
// image are not seen. Blobs in each camera-frame are shuffled.
inline Sim Simulate(const Rig& rig, const vsn::WandSpec& wand, const SimOptions& o) {
  Sim s;
  s.ds.cameras = rig.cameras;
  s.ds.wand = wand;
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> u01(0, 1);
  std::normal_distribution<double> g(0, 1);
  const std::vector<double> off = wand.Offsets();
  const double len = wand.Length();
  for (int f = 0; f < o.frames; ++f) {
    const Eigen::Vector3d c((2 * u01(rng) - 1) * o.half_extent, (2 * u01(rng) - 1) * o.half_extent,
                            1.0 + (u01(rng) - 0.5) * o.half_extent);
    const Eigen::Vector3d d = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    std::vector<Eigen::Vector3d> mk;
    for (double s_k : off) mk.push_back(c + (s_k - 0.5 * len) * d);
    s.markers.push_back(mk);
    for (int cam = 0; cam < static_cast<int>(rig.cameras.size()); ++cam) {
      std::vector<std::pair<Eigen::Vector2d, int>> blobs;
      for (int k = 0; k < static_cast<int>(mk.size()); ++k) {
        Eigen::Vector2d uv;
        if (!rig.cameras[cam].ImgFromCam(rig.cam_from_world[cam] * mk[k], &uv)) continue;
        uv += o.noise_px * Eigen::Vector2d(g(rng), g(rng));
        if (!rig.cameras[cam].InImage(uv)) continue;
        blobs.push_back({uv, k});
      }
      if (u01(rng) < o.spurious_rate) {
        blobs.push_back({Eigen::Vector2d(u01(rng) * (rig.cameras[cam].width - 1),
                                         u01(rng) * (rig.cameras[cam].height - 1)),
                         -1});
      }
      std::shuffle(blobs.begin(), blobs.end(), rng);
      for (const auto& b : blobs) {
        vsn::BlobObservation ob;
        ob.frame = f;
        ob.camera = cam;
        ob.uv = b.first;
        s.ds.blobs.push_back(ob);
        s.label.push_back(b.second);
      }
    }
  }
  return s;
}

}  // namespace synth
