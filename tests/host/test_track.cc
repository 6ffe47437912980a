// vsncal track: triangulation, matching and identities on simulated rigid
// bodies in the paper8 scene (fisheye cameras, walls), with the true
// calibration: accuracy against the noise propagated through the refinement,
// no identity swaps, a camera dropping out mid-run, spurious blobs that must
// not become ghosts.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "host/lib/track/track.h"
#include "tools/vsnsim/rigid_body.h"
#include "tools/vsnsim/sim.h"
#include "tests/cmocka_cxx.h"  // last

namespace {

using vsn::Tracker;
using vsn::TrackerOptions;
using vsn::TrackFrame;
using vsn::sim::RigidBodyOptions;
using vsn::sim::RigidBodyRun;
using vsn::sim::Scene;

Scene Paper8() {
  Scene s;
  std::string error;
  if (!vsn::sim::PresetScene("paper8", &s, &error)) fail_msg("%s", error.c_str());
  return s;
}

Tracker MakeTracker(const Scene& s, const TrackerOptions& o = TrackerOptions()) {
  std::vector<vsn::Camera> cams;
  std::vector<vsn::Rigid3d> poses;
  for (const auto& c : s.cameras) {
    cams.push_back(c.camera);
    poses.push_back(c.cam_from_world);
  }
  return Tracker(cams, poses, std::vector<bool>(cams.size(), true), o);
}

// What a run of the tracker against the truth gave.
struct Score {
  int64_t outputs = 0;        // output markers
  int64_t truth_visible = 0;  // (frame, marker) seen by >= 2 cameras, after the first 10 frames
  int64_t truth_tracked = 0;  // ... that an output marker matched
  int64_t swaps = 0;          // output markers nearest to another truth marker than their id's
  int64_t ghosts = 0;         // output markers farther than 3 cm from every truth marker
  int ids = 0;                // distinct ids output
  double sum_err2 = 0;        // squared 3-D errors (m^2)
  double sum_pred2 = 0;       // traces of the propagated covariances (m^2)
  double sum_chi2 = 0;        // e^T Sigma^-1 e (3 degrees of freedom each)
  int64_t used_camera_in_dropout = 0;
  double Rms() const { return std::sqrt(sum_err2 / std::max<int64_t>(1, outputs)); }
  double PredRms() const { return std::sqrt(sum_pred2 / std::max<int64_t>(1, outputs)); }
  double MeanChi2() const { return sum_chi2 / std::max<int64_t>(1, outputs); }
  double Coverage() const {
    return static_cast<double>(truth_tracked) / std::max<int64_t>(1, truth_visible);
  }
};

Score RunAndScore(const Scene& scene, const RigidBodyOptions& ro, Tracker* tracker,
                  int64_t from = 0, int64_t to = -1) {
  RigidBodyRun run;
  std::string error;
  if (!vsn::sim::SimulateRigidBody(scene, ro, &run, &error)) fail_msg("%s", error.c_str());
  const double sigma2 = ro.pixel_noise * ro.pixel_noise;
  Score s;
  std::map<int, int> marker_of;  // id -> truth marker, from its first output
  std::set<int> ids;
  TrackFrame out;
  for (const auto& f : run.frames) {
    tracker->Process(f.trigger, f.present, f.uv, &out);
    if (f.trigger < from || (to >= 0 && f.trigger >= to)) continue;
    std::vector<int> seen_by(f.markers.size(), 0);
    for (size_t c = 0; c < f.label.size(); ++c)
      for (int l : f.label[c])
        if (l >= 0) seen_by[l]++;
    std::vector<uint8_t> tracked(f.markers.size(), 0);
    for (const auto& m : out.markers) {
      s.outputs++;
      ids.insert(m.id);
      int best = -1;
      double best_d = 1e9;
      for (size_t k = 0; k < f.markers.size(); ++k) {
        const double d = (m.position - f.markers[k]).norm();
        if (d < best_d) best_d = d, best = static_cast<int>(k);
      }
      if (best_d > 0.03) {
        s.ghosts++;
        continue;
      }
      auto it = marker_of.find(m.id);
      if (it == marker_of.end()) it = marker_of.emplace(m.id, best).first;
      if (it->second != best) s.swaps++;
      tracked[best] = 1;
      const Eigen::Vector3d e = m.position - f.markers[best];
      const Eigen::Matrix3d cov = sigma2 * m.cov_per_px2;
      s.sum_err2 += e.squaredNorm();
      s.sum_pred2 += cov.trace();
      s.sum_chi2 += e.dot(cov.inverse() * e);
      if (!f.present[ro.dropout_camera < 0 ? 0 : ro.dropout_camera] &&
          std::count(m.cameras.begin(), m.cameras.end(), ro.dropout_camera))
        s.used_camera_in_dropout++;
    }
    if (f.trigger < 10) continue;
    for (size_t k = 0; k < f.markers.size(); ++k) {
      if (seen_by[k] < 2) continue;
      s.truth_visible++;
      s.truth_tracked += tracked[k];
    }
  }
  s.ids = static_cast<int>(ids.size());
  std::printf(
      "# outputs %lld coverage %.4f swaps %lld ghosts %lld ids %d rms %.3f mm predicted %.3f mm "
      "chi2/3 %.3f\n",
      static_cast<long long>(s.outputs), s.Coverage(), static_cast<long long>(s.swaps),
      static_cast<long long>(s.ghosts), s.ids, 1e3 * s.Rms(), 1e3 * s.PredRms(), s.MeanChi2() / 3);
  return s;
}

// Noise-free rays meet at the point; a wrong blob in one camera is dropped.
void test_triangulate_exact_and_outlier(void**) {
  const Scene scene = Paper8();
  const Tracker tracker = MakeTracker(scene);
  const Eigen::Vector3d X(-5.0, 0.3, 1.2);
  std::vector<vsn::PointObservation> obs;
  for (int c = 0; c < tracker.num_cameras(); ++c) {
    vsn::PointObservation o;
    o.camera = c;
    if (!tracker.Project(c, X, &o.uv)) continue;
    assert_true(tracker.Ray(c, o.uv, &o.ray));
    obs.push_back(o);
  }
  assert_true(obs.size() >= 4);
  Eigen::Vector3d x;
  double rms = 0;
  Eigen::Matrix3d cov;
  std::vector<int> kept;
  assert_true(tracker.Triangulate(obs, &x, &rms, &cov, &kept));
  assert_true((x - X).norm() < 1e-7);
  assert_true(rms < 1e-6);
  assert_int_equal(kept.size(), obs.size());
  // Camera 1's blob 20 px off: dropped, the point unchanged.
  obs[1].uv += Eigen::Vector2d(20, -5);
  assert_true(tracker.Ray(obs[1].camera, obs[1].uv, &obs[1].ray));
  assert_true(tracker.Triangulate(obs, &x, &rms, &cov, &kept));
  assert_int_equal(kept.size(), obs.size() - 1);
  assert_true(std::find(kept.begin(), kept.end(), 1) == kept.end());
  assert_true((x - X).norm() < 1e-7);
  // Two rays that miss each other: no point.
  std::vector<vsn::PointObservation> two = {obs[0], obs[1]};
  assert_false(tracker.Triangulate(two, &x, &rms, &cov, &kept));
}

// 5-marker body, 0.2 px noise: error consistent with the propagated noise,
// no swaps, no ghosts, every marker seen by >= 2 cameras tracked.
void test_rigid_body_accuracy(void**) {
  const Scene scene = Paper8();
  Tracker tracker = MakeTracker(scene);
  RigidBodyOptions ro;
  ro.num_markers = 5;
  ro.num_frames = 800;
  ro.pixel_noise = 0.2;
  const Score s = RunAndScore(scene, ro, &tracker);
  assert_int_equal(s.swaps, 0);
  assert_int_equal(s.ghosts, 0);
  assert_true(s.Coverage() > 0.97);
  assert_true(s.ids <= 7);
  // 3-D RMS against sqrt(mean trace sigma^2 (J^T J)^-1), and the normalised
  // squared error against its expectation 3 (chi-square, 3 dof).
  assert_true(s.Rms() > 0.8 * s.PredRms() && s.Rms() < 1.25 * s.PredRms());
  assert_true(s.MeanChi2() > 0.8 * 3 && s.MeanChi2() < 1.25 * 3);
  assert_true(s.Rms() < 0.01);
}

// Camera 2 (in view of the whole volume) sends nothing for triggers 200..499:
// tracking goes on with the others, a bit less accurate, no swaps; after it
// returns it is used again.
void test_camera_dropout(void**) {
  const Scene scene = Paper8();
  Tracker tracker = MakeTracker(scene);
  RigidBodyOptions ro;
  ro.num_markers = 5;
  ro.num_frames = 700;
  ro.dropout_camera = 2;
  ro.dropout_begin = 200;
  ro.dropout_end = 500;
  const Score during = RunAndScore(scene, ro, &tracker, 200, 500);
  assert_int_equal(during.swaps, 0);
  assert_int_equal(during.ghosts, 0);
  assert_int_equal(during.used_camera_in_dropout, 0);
  assert_true(during.Coverage() > 0.95);
  assert_true(during.MeanChi2() < 1.3 * 3);
  Tracker tracker2 = MakeTracker(scene);
  const Score all = RunAndScore(scene, ro, &tracker2);
  assert_int_equal(all.swaps, 0);
  assert_true(all.Coverage() > 0.95);
  // Identities survive the dropout: no track had to start again.
  assert_true(all.ids <= 7);
}

// Spurious blobs (3 per camera-frame) and lost observations (5 %): chance
// matches make tentative tracks, none is confirmed; the body is still tracked.
void test_spurious_blobs_no_ghosts(void**) {
  const Scene scene = Paper8();
  Tracker tracker = MakeTracker(scene);
  RigidBodyOptions ro;
  ro.num_markers = 5;
  ro.num_frames = 600;
  ro.spurious_rate = 3.0;
  ro.drop_rate = 0.05;
  ro.seed = 7;
  const Score s = RunAndScore(scene, ro, &tracker);
  std::printf("# tracks started %lld confirmed %lld\n",
              static_cast<long long>(tracker.stats().tracks_started),
              static_cast<long long>(tracker.stats().tracks_confirmed));
  assert_int_equal(s.ghosts, 0);
  assert_int_equal(s.swaps, 0);
  assert_true(s.Coverage() > 0.95);
  // Ghost hypotheses were made (and rejected by the confirmation).
  assert_true(tracker.stats().tracks_started > tracker.stats().tracks_confirmed);
}

// Two bodies (10 markers) crossing the same volume with merged blobs where
// markers overlap in an image: no swaps.
void test_many_markers_no_swaps(void**) {
  const Scene scene = Paper8();
  Tracker tracker = MakeTracker(scene);
  RigidBodyOptions ro;
  ro.num_markers = 12;
  ro.num_frames = 400;
  ro.merge_distance_px = 2.0;
  ro.spurious_rate = 0.5;
  ro.seed = 3;
  const Score s = RunAndScore(scene, ro, &tracker);
  assert_int_equal(s.swaps, 0);
  assert_int_equal(s.ghosts, 0);
  assert_true(s.Coverage() > 0.9);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_triangulate_exact_and_outlier),
      cmocka_unit_test(test_rigid_body_accuracy),
      cmocka_unit_test(test_camera_dropout),
      cmocka_unit_test(test_spurious_blobs_no_ghosts),
      cmocka_unit_test(test_many_markers_no_swaps),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
