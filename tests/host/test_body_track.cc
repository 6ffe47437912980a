// Rigid bodies (host/lib/track/rigid_body.h, host/lib/track/body_track.h) on vsnsim's
// bodies in paper8 with the true calibration: the pose from the 2-D blobs
// against the truth and against the Cramer-Rao bound of a pose from the same
// observations; three bodies crossing with occluded markers and spurious
// blobs (no identity swap, untrusted poses flagged); layouts refused at
// definition; body files.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include "host/lib/track/body_track.h"
#include "host/lib/util/io_util.h"
#include "host/lib/track/rigid_body.h"
#include "host/lib/track/track.h"
#include "tools/vsnsim/rigid_body.h"
#include "tools/vsnsim/sim.h"
#include "tests/cmocka_cxx.h"  // last

namespace {

using vsn::BodyFrame;
using vsn::BodyTracker;
using vsn::RigidBody;
using vsn::Tracker;
using vsn::TrackFrame;
using vsn::sim::BodiesOptions;
using vsn::sim::RigidBodyRun;
using vsn::sim::Scene;

Scene Paper8() {
  Scene s;
  std::string error;
  if (!vsn::sim::PresetScene("paper8", &s, &error)) fail_msg("%s", error.c_str());
  return s;
}

Tracker MakeTracker(const Scene& s) {
  std::vector<vsn::Camera> cams;
  std::vector<vsn::Rigid3d> poses;
  for (const auto& c : s.cameras) {
    cams.push_back(c.camera);
    poses.push_back(c.cam_from_world);
  }
  return Tracker(cams, poses, std::vector<bool>(cams.size(), true));
}

std::vector<RigidBody> TrueBodies(const RigidBodyRun& run) {
  std::vector<RigidBody> out;
  for (size_t b = 0; b < run.layouts.size(); ++b) {
    RigidBody body;
    body.name = "body" + std::to_string(b);
    body.markers = run.layouts[b];
    out.push_back(body);
  }
  return out;
}

double AngleDeg(const vsn::Rigid3d& a, const vsn::Rigid3d& b) {
  return Eigen::AngleAxisd(a.rotation * b.rotation.conjugate()).angle() * 180.0 / M_PI;
}

// One body, 0.2 px noise: the 2-D refinement against the truth and the bound.
void test_pose_against_cramer_rao(void**) {
  const Scene scene = Paper8();
  BodiesOptions o;
  o.num_bodies = 1;
  o.base.num_frames = 400;
  o.base.pixel_noise = 0.2;
  RigidBodyRun run;
  std::string error;
  assert_true(vsn::sim::SimulateBodies(scene, o, &run, &error));
  Tracker tracker = MakeTracker(scene);
  vsn::BodyTrackerOptions bo;
  bo.sigma_px = 0.2;
  BodyTracker bodies(&tracker, TrueBodies(run), bo);
  TrackFrame tf;
  BodyFrame bf;
  double e2_pos = 0, e2_rot = 0, e2_pos3 = 0, e2_rot3 = 0, crb_pos = 0, crb_rot = 0, chi2 = 0;
  int n = 0;
  for (const auto& f : run.frames) {
    tracker.Process(f.trigger, f.present, f.uv, &tf);
    bodies.Process(tf, &bf);
    const vsn::BodyPose& p = bf.bodies[0];
    if (!p.measured || f.trigger < 10) continue;
    // The observations the refinement had: every blob of the matched markers.
    std::vector<vsn::BodyObservation> obs;
    for (size_t k = 0; k < p.markers.size(); ++k) {
      const vsn::TrackedMarker& m = tf.markers[p.points[k]];
      for (size_t c = 0; c < m.cameras.size(); ++c)
        obs.push_back({p.markers[k], m.cameras[c], m.uv[c]});
    }
    vsn::Matrix6d info;
    assert_true(bodies.Information(bodies.bodies()[0], obs, f.body_poses[0], &info));
    const vsn::Matrix6d crb = 0.04 * info.inverse();
    const vsn::Rigid3d& truth = f.body_poses[0];
    const Eigen::Vector3d ep = p.world_from_body.translation - truth.translation;
    const Eigen::Vector3d er =
        Eigen::AngleAxisd(p.world_from_body.rotation * truth.rotation.conjugate()).angle() *
        Eigen::AngleAxisd(p.world_from_body.rotation * truth.rotation.conjugate()).axis();
    e2_pos += ep.squaredNorm();
    e2_rot += er.squaredNorm();
    e2_pos3 += (p.world_from_body_3d.translation - truth.translation).squaredNorm();
    e2_rot3 += std::pow(AngleDeg(p.world_from_body_3d, truth) * M_PI / 180, 2);
    crb_pos += crb.bottomRightCorner<3, 3>().trace();
    crb_rot += crb.topLeftCorner<3, 3>().trace();
    Eigen::Matrix<double, 6, 1> e;
    e << er, ep;
    chi2 += e.dot(p.covariance.inverse() * e);
    n++;
  }
  assert_true(n > 350);
  const double pos = std::sqrt(e2_pos / n), rot = std::sqrt(e2_rot / n);
  const double bpos = std::sqrt(crb_pos / n), brot = std::sqrt(crb_rot / n);
  const double pos3 = std::sqrt(e2_pos3 / n), rot3 = std::sqrt(e2_rot3 / n);
  std::printf(
      "# %d poses: 2-D refinement RMS %.3f mm %.4f deg; Cramer-Rao bound %.3f mm %.4f deg "
      "(ratio %.3f, %.3f); 3-D Umeyama fit %.3f mm %.4f deg (%.2fx, %.2fx the refinement); "
      "chi2/6 %.3f\n",
      n, pos * 1e3, rot * 180 / M_PI, bpos * 1e3, brot * 180 / M_PI, pos / bpos, rot / brot,
      pos3 * 1e3, rot3 * 180 / M_PI, pos3 / pos, rot3 / rot, chi2 / n / 6);
  assert_true(pos < 1.2 * bpos);
  assert_true(rot < 1.2 * brot);
  assert_true(chi2 / n / 6 > 0.7 && chi2 / n / 6 < 1.4);
}

// Three bodies crossing, 30 % occlusion episodes, spurious blobs: no swap.
void test_three_bodies_crossing(void**) {
  const Scene scene = Paper8();
  BodiesOptions o;
  o.num_bodies = 3;
  o.occlusion = 0.3;
  o.base.num_frames = 400;
  o.base.pixel_noise = 0.2;
  o.base.spurious_rate = 1.0;
  RigidBodyRun run;
  std::string error;
  assert_true(vsn::sim::SimulateBodies(scene, o, &run, &error));
  Tracker tracker = MakeTracker(scene);
  BodyTracker bodies(&tracker, TrueBodies(run));
  TrackFrame tf;
  BodyFrame bf;
  int64_t swaps = 0, with3 = 0, posed_with3 = 0, measured = 0, bad_unflagged = 0, flagged = 0;
  int64_t crossings = 0;
  double worst = 0;
  for (const auto& f : run.frames) {
    tracker.Process(f.trigger, f.present, f.uv, &tf);
    bodies.Process(tf, &bf);
    // Markers of each body seen by >= 2 cameras in this frame.
    std::vector<int> seen_by(f.markers.size(), 0);
    for (const auto& labels : f.label)
      for (int l : labels)
        if (l >= 0) seen_by[l]++;
    for (int b = 0; b < 3; ++b) {
      int visible = 0;
      for (size_t m = 0; m < f.markers.size(); ++m)
        visible += run.marker_body[m] == b && seen_by[m] >= 2;
      const vsn::BodyPose& p = bf.bodies[b];
      if (f.trigger >= 10 && visible >= 3) {
        with3++;
        posed_with3 += p.measured;
      }
      if (b > 0 && (f.body_poses[b].translation - f.body_poses[b - 1].translation).norm() < 0.25)
        crossings++;
      if (!p.measured) {
        flagged++;
        continue;
      }
      measured++;
      int nearest = 0;
      for (int q = 1; q < 3; ++q)
        if ((p.world_from_body.translation - f.body_poses[q].translation).norm() <
            (p.world_from_body.translation - f.body_poses[nearest].translation).norm())
          nearest = q;
      const double err = (p.world_from_body.translation - f.body_poses[b].translation).norm();
      if (nearest != b || AngleDeg(p.world_from_body, f.body_poses[b]) > 5) swaps++;
      if (getenv("VSN_DEBUG") && (err > 0.01 || nearest != b))
        std::printf(
            "# frame %lld body %d nearest %d err %.1f mm rot %.1f deg markers %zu flags %d visible "
            "%d\n",
            (long long)f.trigger, b, nearest, err * 1e3,
            AngleDeg(p.world_from_body, f.body_poses[b]), p.markers.size(), p.flags, visible);
      if (!(p.flags & vsn::kBodyAmbiguous)) worst = std::max(worst, err);
      if (err > 0.01 && !(p.flags & vsn::kBodyAmbiguous)) bad_unflagged++;
    }
  }
  const double frac = static_cast<double>(posed_with3) / std::max<int64_t>(1, with3);
  std::printf(
      "# 3 bodies, 400 frames, %lld body-frames closer than 25 cm: %lld measured poses, %lld "
      "swaps, "
      "poses in %.4f of the body-frames with >= 3 markers visible; %lld not measured (coasting or "
      "lost flag), %lld ambiguous, largest error of an unflagged pose %.2f mm\n",
      static_cast<long long>(crossings), static_cast<long long>(measured),
      static_cast<long long>(swaps), frac, static_cast<long long>(flagged),
      static_cast<long long>(bodies.stats().ambiguous), worst * 1e3);
  assert_true(crossings > 0);
  assert_int_equal(swaps, 0);
  assert_int_equal(bad_unflagged, 0);
  assert_true(frac > 0.9);
}

// Layouts: the near-symmetric one refused with its reason; the family passes.
void test_layout_checks(void**) {
  const auto sym = vsn::sim::BodyLayouts(1, 5, true);
  std::string why;
  vsn::LayoutOptions lo;
  assert_false(vsn::CheckLayout(sym[0], lo, &why));
  std::printf("# refused: %s\n", why.c_str());
  assert_non_null(std::strstr(why.c_str(), "near-symmetric"));
  assert_non_null(std::strstr(why.c_str(), "differ by only"));
  const auto fam = vsn::sim::BodyLayouts(4, 5, false);
  std::vector<RigidBody> bodies;
  for (size_t b = 0; b < fam.size(); ++b) {
    assert_true(vsn::CheckLayout(fam[b], lo, &why));
    RigidBody r;
    r.name = "b" + std::to_string(b);
    r.markers = fam[b];
    bodies.push_back(r);
    std::printf("# layout %zu: separation %.2f mm\n", b,
                vsn::SelfSwapRisk(fam[b]).distance_difference_mm);
  }
  assert_true(vsn::CheckDistinct(bodies, lo, &why));
  bodies.push_back(bodies[1]);
  bodies.back().name = "copy";
  assert_false(vsn::CheckDistinct(bodies, lo, &why));
  assert_non_null(std::strstr(why.c_str(), "confused"));
  const std::vector<Eigen::Vector3d> two = {Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX()};
  assert_false(vsn::CheckLayout(two, lo, &why));
  assert_non_null(std::strstr(why.c_str(), "at least 3"));
}

// Body files: round trip; bad files give one line naming the file.
void test_body_files(void**) {
  char dir[] = "/tmp/vsn_body_XXXXXX";
  assert_non_null(mkdtemp(dir));
  const std::string path = std::string(dir) + "/b.yaml";
  RigidBody b;
  b.name = "drone1";
  b.markers = vsn::sim::BodyLayouts(1, 5, false)[0];
  b.frames = 100;
  std::string error;
  assert_true(vsn::WriteRigidBody(path, b, &error));
  RigidBody r;
  assert_true(vsn::ReadRigidBody(path, &r, &error));
  assert_string_equal(r.name.c_str(), "drone1");
  assert_int_equal(r.markers.size(), 5);
  assert_true((r.markers[3] - b.markers[3]).norm() < 1e-12);
  const char* bad[] = {"",
                       "name: x\n",
                       "%YAML:1.0\nname: x\nmarkers: [1, 2]\n",
                       "%YAML:1.0\nname: x\nmarkers: !!opencv-matrix\n  rows: 2\n  cols: 3\n  dt: "
                       "d\n  data: [0,0,0,1,1,1]\n",
                       "%YAML:1.0\nmarkers: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n  "
                       "data: [0,0,0,1,1,1,0,1,0]\n",
                       "not: [yaml"};
  for (const char* text : bad) {
    assert_true(vsn::AtomicWriteFile(path, text, &error));
    error.clear();
    assert_false(vsn::ReadRigidBody(path, &r, &error));
    assert_non_null(std::strstr(error.c_str(), path.c_str()));
    assert_null(std::strchr(error.c_str(), '\n'));
  }
  assert_false(vsn::ReadRigidBody(std::string(dir) + "/none.yaml", &r, &error));
  std::remove(path.c_str());
  rmdir(dir);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_pose_against_cramer_rao),
      cmocka_unit_test(test_three_bodies_crossing),
      cmocka_unit_test(test_layout_checks),
      cmocka_unit_test(test_body_files),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
