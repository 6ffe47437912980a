// Wand and triangle identification on synthetic views with noise and
// spurious blobs, for the paper's fisheye, a wide fisheye and a pinhole
// camera: no wrong label ever, high recovery of complete views, ambiguous
// frames rejected.
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "host/lib/calib/wand_id.h"
#include "tests/host/synth_rig.h"
#include "tools/vsnsim/sim.h"

#include "tests/cmocka_cxx.h"  // last

namespace {

vsn::WandSpec Wand3() {
  vsn::WandSpec w;
  w.markers = 3;
  w.L_AB = 0.2;
  w.L_BC = 0.4;
  return w;
}

struct Tally {
  int complete = 0;    // camera-frames with every marker (and possibly spurious blobs)
  int identified = 0;  // of which identified
  int wrong = 0;       // identified with any wrong label
  int false_pos = 0;   // identified though not complete
  int missed[7] = {};  // complete views not identified, per reason
};

Tally RunViews(const synth::Sim& s, const vsn::WandIdOptions& opt) {
  Tally t;
  const auto& blobs = s.ds.blobs;
  const int nm = s.ds.wand.markers;
  size_t i = 0;
  while (i < blobs.size()) {
    size_t j = i;
    std::vector<Eigen::Vector2d> uv;
    std::vector<int> lab;
    while (j < blobs.size() && blobs[j].frame == blobs[i].frame &&
           blobs[j].camera == blobs[i].camera) {
      uv.push_back(blobs[j].uv);
      lab.push_back(s.label[j]);
      ++j;
    }
    int seen = 0, spurious = 0;
    for (int l : lab) (l >= 0 ? seen : spurious)++;
    const bool complete = seen == nm;
    std::array<int, 3> idx;
    vsn::WandIdReason why;
    const bool ok =
        vsn::IdentifyWandInView(s.ds.cameras[blobs[i].camera], uv, s.ds.wand, opt, &idx, &why);
    if (complete && (nm == 3 || spurious == 0)) {
      ++t.complete;
      if (!ok) ++t.missed[static_cast<int>(why)];
    }
    if (ok) {
      if (!complete) {
        ++t.false_pos;
      } else {
        ++t.identified;
        for (int m = 0; m < nm; ++m) {
          // a 2-marker wand's labels are the blob order: only the set is checked
          const bool good = nm == 3 ? lab[idx[m]] == m : lab[idx[m]] >= 0;
          if (!good) ++t.wrong;
        }
      }
    }
    i = j;
  }
  return t;
}

void CheckCamera(const vsn::Camera& cam, const char* name, double noise, double min_recovery) {
  const synth::Rig rig = synth::Ring(4, cam);
  synth::SimOptions so;
  so.frames = 400;
  so.noise_px = noise;
  so.spurious_rate = 0.3;
  so.seed = 7;
  const synth::Sim s = synth::Simulate(rig, Wand3(), so);
  const Tally t = RunViews(s, vsn::WandIdOptions());
  const double rec = t.complete ? double(t.identified) / t.complete : 0;
  std::printf(
      "%s noise %.1f px: %d complete views, %d identified (%.2f %%), %d wrong labels, "
      "%d false positives\n",
      name, noise, t.complete, t.identified, 100 * rec, t.wrong, t.false_pos);
  std::printf("  missed:");
  for (int r = 1; r < 7; ++r)
    std::printf(" %s %d,", vsn::WandIdReasonName(static_cast<vsn::WandIdReason>(r)), t.missed[r]);
  std::printf("\n");
  assert_true(t.complete > 300);
  assert_int_equal(t.wrong, 0);
  assert_int_equal(t.false_pos, 0);
  assert_true(rec >= min_recovery);
}

void test_paper_fisheye(void** /*state*/) {
  CheckCamera(synth::PaperFisheye(), "paper fisheye", 0.0, 0.98);
  CheckCamera(synth::PaperFisheye(), "paper fisheye", 1.0, 0.97);
}

void test_wide_fisheye(void** /*state*/) {
  CheckCamera(synth::WideFisheye(), "wide fisheye", 0.5, 0.97);
}

void test_pinhole(void** /*state*/) {
  CheckCamera(synth::Pinhole(), "pinhole", 0.5, 0.97);
}

void test_dataset_and_stats(void** /*state*/) {
  const synth::Rig rig = synth::Ring(3, synth::PaperFisheye());
  synth::SimOptions so;
  so.frames = 150;
  so.noise_px = 0.3;
  so.spurious_rate = 0.5;
  const synth::Sim s = synth::Simulate(rig, Wand3(), so);
  vsn::WandIdStats st;
  const vsn::WandObservations w = vsn::IdentifyWand(s.ds, vsn::WandIdOptions(), &st);
  assert_int_equal(w.num_cameras, 3);
  assert_int_equal(w.num_markers, 3);
  assert_false(w.labels_ambiguous);
  assert_int_equal(static_cast<int64_t>(w.obs.size()), 3 * st.identified);
  int64_t rejected = 0;
  for (int r = 1; r < 7; ++r) rejected += st.rejected[r];
  assert_int_equal(st.identified + rejected, st.camera_frames);
  assert_true(st.spurious_removed > 0);
  for (size_t i = 1; i < w.obs.size(); ++i) {
    const auto& a = w.obs[i - 1];
    const auto& b = w.obs[i];
    assert_true(a.frame < b.frame || (a.frame == b.frame && a.camera < b.camera) ||
                (a.frame == b.frame && a.camera == b.camera && a.marker < b.marker));
  }
  std::printf("dataset: %lld camera-frames, %lld identified, %lld spurious removed; rejected:",
              static_cast<long long>(st.camera_frames), static_cast<long long>(st.identified),
              static_cast<long long>(st.spurious_removed));
  for (int r = 1; r < 7; ++r)
    std::printf(" %s %lld,", vsn::WandIdReasonName(static_cast<vsn::WandIdReason>(r)),
                static_cast<long long>(st.rejected[r]));
  std::printf("\n");
}

void test_two_marker_wand(void** /*state*/) {
  vsn::WandSpec w;
  w.markers = 2;
  w.L_AB = 0.5;
  const synth::Rig rig = synth::Ring(4, synth::PaperFisheye());
  synth::SimOptions so;
  so.frames = 300;
  so.noise_px = 0.5;
  so.spurious_rate = 0.1;
  const synth::Sim s = synth::Simulate(rig, w, so);
  const Tally t = RunViews(s, vsn::WandIdOptions());
  std::printf("2-marker: %d clean complete views, %d identified, %d wrong, %d false positives\n",
              t.complete, t.identified, t.wrong, t.false_pos);
  assert_int_equal(t.wrong, 0);
  assert_int_equal(t.false_pos, 0);
  assert_true(t.identified >= 0.97 * t.complete);
  const vsn::WandObservations obs = vsn::IdentifyWand(s.ds, vsn::WandIdOptions(), nullptr);
  assert_true(obs.labels_ambiguous);
  assert_int_equal(obs.num_markers, 2);
}

void test_ambiguous_and_helpers(void** /*state*/) {
  const vsn::Camera cam = synth::Pinhole();
  const vsn::WandIdOptions opt;
  // a clean view on the image's horizontal line through the principal point
  auto px = [&](double x_norm) {
    Eigen::Vector2d uv;
    assert_true(cam.ImgFromCam(Eigen::Vector3d(x_norm, 0, 1), &uv));
    return uv;
  };
  std::vector<Eigen::Vector2d> blobs = {px(0.3), px(-0.1), px(0.0333333)};  // C, A, B
  std::array<int, 3> idx;
  vsn::WandIdReason why;
  assert_true(vsn::IdentifyWandInView(cam, blobs, Wand3(), opt, &idx, &why));
  assert_int_equal(idx[0], 1);
  assert_int_equal(idx[1], 2);
  assert_int_equal(idx[2], 0);
  assert_true(vsn::PixelsCollinear(cam, blobs[1], blobs[2], blobs[0], opt));
  assert_false(vsn::PixelsCollinear(cam, blobs[1], blobs[0], blobs[2], opt));  // not between
  // a second collinear triple (a reflection on the line) makes it ambiguous
  blobs.push_back(px(0.5));
  assert_false(vsn::IdentifyWandInView(cam, blobs, Wand3(), opt, &idx, &why));
  assert_int_equal(static_cast<int>(why), static_cast<int>(vsn::WandIdReason::kAmbiguousTriple));
  // a 1:1 spacing: neither orientation
  blobs = {px(-0.1), px(0.1), px(0.3)};
  assert_false(vsn::IdentifyWandInView(cam, blobs, Wand3(), opt, &idx, &why));
  assert_int_equal(static_cast<int>(why), static_cast<int>(vsn::WandIdReason::kAmbiguousRatio));
  // off the line
  blobs = {px(-0.1), px(0.3)};
  Eigen::Vector2d off;
  assert_true(cam.ImgFromCam(Eigen::Vector3d(0.033, 0.05, 1), &off));
  blobs.push_back(off);
  assert_false(vsn::IdentifyWandInView(cam, blobs, Wand3(), opt, &idx, &why));
  assert_int_equal(static_cast<int>(why), static_cast<int>(vsn::WandIdReason::kNoCollinear));
  // too few
  blobs.resize(2);
  assert_false(vsn::IdentifyWandInView(cam, blobs, Wand3(), opt, &idx, &why));
  assert_int_equal(static_cast<int>(why), static_cast<int>(vsn::WandIdReason::kTooFewBlobs));
  // deviation helper
  double t = 0;
  const double dev = vsn::BearingLineDeviation(Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 1, 0),
                                               Eigen::Vector3d(1, 1, 0.2).normalized(), &t);
  assert_true(std::abs(dev - std::asin(0.2 / std::sqrt(2.04))) < 1e-12);
  assert_true(std::abs(t - 0.5) < 1e-12);
}

// The floor triangle seen by every camera of a ring, with a reflection.
void CheckTriangle(const Eigen::Matrix<double, 4, 3>& world, const vsn::Camera& cam) {
  vsn::TriangleSpec tri;
  tri.markers = world;
  const synth::Rig rig = synth::Ring(6, cam, 3.0, 2.5);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0, 0.5);
  int ok = 0;
  for (int c = 0; c < 6; ++c) {
    std::vector<Eigen::Vector2d> uv;
    for (int k = 0; k < 4; ++k) {
      Eigen::Vector2d p;
      assert_true(cam.ImgFromCam(rig.cam_from_world[c] * Eigen::Vector3d(world.row(k)), &p));
      uv.push_back(p + Eigen::Vector2d(g(rng), g(rng)));
    }
    std::vector<int> order = {2, 0, 3, 1};  // shuffled
    std::vector<Eigen::Vector2d> blobs;
    for (int k : order) blobs.push_back(uv[k]);
    blobs.push_back(Eigen::Vector2d(17, 23));  // a reflection in the corner
    std::array<int, 4> idx;
    vsn::WandIdReason why;
    if (!vsn::IdentifyTriangleInView(cam, blobs, tri, vsn::WandIdOptions(), &idx, &why)) {
      std::printf("camera %d: %s\n", c, vsn::WandIdReasonName(why));
      continue;
    }
    ++ok;
    for (int m = 0; m < 4; ++m) assert_int_equal(order[idx[m]], m);
  }
  assert_true(ok >= 5);
}

void test_triangle(void** /*state*/) {
  Eigen::Matrix<double, 4, 3> w;
  // E, F, G on x (spacing 0.2 : 0.4), D on y at E
  w << 0, 0, 0, 0.2, 0, 0, 0.6, 0, 0, 0, 0.4, 0;
  CheckTriangle(w, synth::PaperFisheye());
  CheckTriangle(w, synth::Pinhole());
  // a symmetric line: oriented by D's foot (at E)
  w << 0, 0, 0, 0.3, 0, 0, 0.6, 0, 0, 0, 0.4, 0;
  CheckTriangle(w, synth::PaperFisheye());
}

}  // namespace

// Noisy centroids (paper8 at 2 px): the noise is estimated from the views
// (the fixed tolerances cut them at about 4 sigma: a slight underestimate)
// and the widened tolerances keep more of the whole-wand views, with the
// labels still right.
void test_noise_adapted_tolerances(void** /*state*/) {
  vsn::sim::Scene scene;
  vsn::sim::SimResult sim;
  std::string err;
  assert_true(vsn::sim::PresetScene("paper8:frames=400,noise=2.0", &scene, &err));
  assert_true(vsn::sim::Simulate(scene, &sim, &err));
  std::map<std::tuple<int64_t, int, int>, Eigen::Vector2d> truth;
  for (const auto& b : sim.truth.blobs)
    if (b.marker >= 0 && b.marker <= 2) truth[{b.frame, b.camera, b.marker}] = b.uv;
  vsn::WandIdStats fixed_stats, adapted_stats;
  const vsn::WandObservations fixed =
      vsn::IdentifyWand(sim.dataset, vsn::WandIdOptions(), &fixed_stats);
  double sigma = 0;
  const vsn::WandObservations adapted =
      vsn::IdentifyWandForNoise(sim.dataset, vsn::WandIdOptions(), &adapted_stats, &sigma);
  int wrong = 0;
  for (const auto& o : adapted.obs) {
    const auto it = truth.find({o.frame, o.camera, o.marker});
    if (it == truth.end() || (it->second - o.uv).norm() > 1e-3) ++wrong;
  }
  std::printf(
      "sigma 2 px: estimated %.3f px; whole wand in %lld (fixed tolerances) and %lld "
      "(widened) of %lld camera-frames; %d of %zu labels wrong\n",
      sigma, static_cast<long long>(fixed_stats.identified),
      static_cast<long long>(adapted_stats.identified),
      static_cast<long long>(adapted_stats.camera_frames), wrong, adapted.obs.size());
  assert_true(sigma > 1.6 && sigma < 2.2);
  assert_true(adapted_stats.identified > 1.1 * fixed_stats.identified);
  assert_true(wrong <= static_cast<int>(adapted.obs.size() / 100));
  // at the design noise and below, nothing changes
  vsn::WandIdOptions o;
  const vsn::WandIdOptions same = vsn::WandIdOptionsForNoise(o, vsn::kWandIdDesignSigmaPx);
  assert_true(same.collinearity_tol_px == o.collinearity_tol_px && same.ratio_tol == o.ratio_tol);
}

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_paper_fisheye),   cmocka_unit_test(test_wide_fisheye),
      cmocka_unit_test(test_pinhole),         cmocka_unit_test(test_dataset_and_stats),
      cmocka_unit_test(test_two_marker_wand), cmocka_unit_test(test_ambiguous_and_helpers),
      cmocka_unit_test(test_triangle),        cmocka_unit_test(test_noise_adapted_tolerances),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
