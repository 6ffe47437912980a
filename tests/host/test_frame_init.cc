// host/lib/calib/frame_init: the wand frames' and points' initial values and
// the labels of partly seen wands, on a 4-camera ring at its true poses with
// exact (noise-free) pixels: BlobIndex finds each camera-frame's blobs;
// GroupFullViews keeps the full views only; InitFrame places a frame at its
// truth, refuses a wrong length and leaves out a wrongly labelled view;
// InitFrameOneView places a frame seen whole by one camera from the others'
// blobs and labels them; InitPoint triangulates a point and refuses one
// behind a camera; ResolveTwoMarkerLabels swaps a 2-marker view's labels
// back; LabelPartialViews labels a camera's partial view and skips a
// spurious blob that is too far.
#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "host/lib/calib/frame_init.h"
#include "host/lib/geometry/triangulation.h"
#include "tests/host/synth_rig.h"

#include "tests/cmocka_cxx.h"  // last

namespace {

constexpr int kM = 4;

// The ring in the reference (camera 0) frame: cam_from_ref[0] = identity.
vsn::BundleState Rig(int markers = 3) {
  const synth::Rig rig = synth::Ring(kM, synth::Pinhole());
  vsn::BundleState st;
  st.cameras = rig.cameras;
  const vsn::Rigid3d ref_from_world = rig.cam_from_world[0];
  for (int c = 0; c < kM; ++c)
    st.cam_from_ref.push_back(rig.cam_from_world[c] * ref_from_world.Inverse());
  st.camera_active.assign(kM, 1);
  st.reference = 0;
  st.offsets = markers == 3 ? std::vector<double>{0, 0.2, 0.5} : std::vector<double>{0, 0.5};
  return st;
}

// A wand frame near the ring's centre (world (0, 0, 1)), in the reference frame.
vsn::WandFrame TrueFrame(int64_t id, const Eigen::Vector3d& jitter) {
  const synth::Rig rig = synth::Ring(kM, synth::Pinhole());
  vsn::WandFrame f;
  f.frame = id;
  f.point = rig.cam_from_world[0] * (Eigen::Vector3d(-0.2, 0.05, 1.0) + jitter);
  f.dir = rig.cam_from_world[0].rotation * Eigen::Vector3d(1, 0.2, 0.1).normalized();
  return f;
}

Eigen::Vector2d Pixel(const vsn::BundleState& st, int c, const Eigen::Vector3d& x_ref) {
  const auto p = vsn::Project(st.cameras[c], st.cam_from_ref[c], x_ref);
  assert_true(p.has_value());
  return *p;
}

vsn::RegistrationView ViewOf(const vsn::BundleState& st, int c, const vsn::WandFrame& f) {
  vsn::RegistrationView v;
  v.camera = c;
  for (size_t k = 0; k < st.offsets.size(); ++k)
    v.uv.push_back(Pixel(st, c, f.point + st.offsets[k] * f.dir));
  return v;
}

double Distance(const vsn::WandFrame& a, const vsn::WandFrame& b) {
  return std::max((a.point - b.point).norm(), (a.dir - b.dir).norm());
}

void test_blob_index_and_full_views(void**) {
  std::vector<vsn::BlobObservation> blobs;
  auto add = [&](int64_t f, int c, double u) {
    vsn::BlobObservation b;
    b.frame = f;
    b.camera = c;
    b.uv = Eigen::Vector2d(u, 1);
    blobs.push_back(b);
  };
  add(1, 0, 10);
  add(1, 0, 11);
  add(1, 2, 12);
  add(4, 1, 13);
  const vsn::BlobIndex index(blobs);
  auto r = index.Find(1, 0);
  assert_int_equal(r.first, 0);
  assert_int_equal(r.second, 2);
  r = index.Find(4, 1);
  assert_int_equal(r.first, 3);
  assert_int_equal(r.second, 4);
  assert_true(index[r.first].uv.x() == 13);
  r = index.Find(1, 1);  // none
  assert_int_equal(r.first, r.second);
  r = index.Find(5, 0);
  assert_int_equal(r.first, r.second);

  // Frame 0: cameras 0 and 2 whole, camera 1 two of three markers;
  // frame 3: camera 1 only part; frame 5: camera 7 (out of range) whole.
  vsn::WandObservations w;
  w.num_cameras = kM;
  w.num_markers = 3;
  auto mark = [&](int64_t f, int c, int k) {
    vsn::MarkerObservation o;
    o.frame = f;
    o.camera = c;
    o.marker = k;
    o.uv = Eigen::Vector2d(100 * c + k, f);
    w.obs.push_back(o);
  };
  for (int k = 0; k < 3; ++k) mark(0, 0, k);
  mark(0, 1, 0);
  mark(0, 1, 2);
  for (int k = 0; k < 3; ++k) mark(0, 2, k);
  mark(3, 1, 1);
  for (int k = 0; k < 3; ++k) mark(5, 7, k);
  const auto frames = vsn::GroupFullViews(w, kM, 3);
  assert_int_equal(frames.size(), 1);
  assert_int_equal(frames[0].first, 0);
  assert_int_equal(frames[0].second.size(), 2);
  assert_int_equal(frames[0].second[0].camera, 0);
  assert_int_equal(frames[0].second[1].camera, 2);
  assert_true(frames[0].second[1].uv[2] == Eigen::Vector2d(202, 0));
}

void test_init_frame(void**) {
  const vsn::BundleState st = Rig();
  const vsn::WandFrame truth = TrueFrame(17, Eigen::Vector3d::Zero());
  std::vector<vsn::RegistrationView> views;
  for (int c = 0; c < kM; ++c) views.push_back(ViewOf(st, c, truth));

  vsn::WandFrame f;
  f.frame = 17;
  f.active = false;
  assert_true(vsn::InitFrame(st, views, 0.02, 0.0, 0.0, &f));
  assert_true(f.active);
  assert_int_equal(f.frame, 17);
  assert_true(Distance(f, truth) < 1e-6);

  // A wand of another length: refused, the frame left as it was.
  vsn::BundleState shorter = st;
  for (double& o : shorter.offsets) o *= 0.8;
  vsn::WandFrame g;
  g.frame = 17;
  g.active = false;
  assert_false(vsn::InitFrame(shorter, views, 0.02, 0.0, 0.0, &g));
  assert_false(g.active);
  assert_true(g.point == Eigen::Vector3d::Zero());

  // One view with its labels reversed (C, B, A: a wrong identification):
  // left out, the frame exactly from the other three (the four together
  // would not give the truth).
  std::vector<vsn::RegistrationView> bad = views;
  std::swap(bad[3].uv[0], bad[3].uv[2]);
  vsn::WandFrame h;
  h.frame = 17;
  assert_true(vsn::InitFrame(st, bad, 0.02, 0.0, 0.0, &h));
  assert_true(Distance(h, truth) < 1e-6);
}

void test_init_frame_one_view(void**) {
  const vsn::BundleState st = Rig();
  const vsn::WandFrame truth = TrueFrame(5, Eigen::Vector3d(0.1, -0.1, 0.05));
  const vsn::RegistrationView view = ViewOf(st, 1, truth);
  // The other cameras' blobs: camera 0 sees markers A and C, camera 2 only
  // B, camera 3 nothing.
  std::vector<std::vector<Eigen::Vector2d>> others(kM);
  others[0] = {Pixel(st, 0, st.offsets[2] * truth.dir + truth.point), Pixel(st, 0, truth.point)};
  others[2] = {Pixel(st, 2, truth.point + st.offsets[1] * truth.dir)};
  vsn::WandFrame f;
  f.frame = 5;
  f.active = false;
  std::vector<vsn::BundleObservation> labels;
  assert_true(vsn::InitFrameOneView(st, view, others.data(), 3.0, 0.3, &f, &labels));
  assert_true(f.active);
  assert_int_equal(f.frame, 5);
  assert_true(Distance(f, truth) < 1e-4);
  assert_int_equal(labels.size(), 3);
  for (const vsn::BundleObservation& o : labels) {
    assert_true(o.partial);
    assert_true(o.camera == 0 || o.camera == 2);
    const Eigen::Vector2d want =
        Pixel(st, o.camera, truth.point + st.offsets[o.marker] * truth.dir);
    assert_true((o.uv - want).norm() < 1e-9);  // the blob itself, as the marker it is
  }
  // No other camera's blobs: nothing to place it with.
  std::vector<std::vector<Eigen::Vector2d>> none(kM);
  vsn::WandFrame g;
  g.active = false;
  labels.clear();
  assert_false(vsn::InitFrameOneView(st, view, none.data(), 3.0, 0.3, &g, &labels));
  assert_false(g.active);
  assert_true(labels.empty());
}

void test_init_point(void**) {
  vsn::BundleState st = Rig();
  const Eigen::Vector3d x = TrueFrame(0, Eigen::Vector3d::Zero()).point;
  vsn::WandFrame p;
  p.is_point = true;
  p.active = false;
  st.frames = {p};
  std::vector<int> obs;
  for (int c = 0; c < 3; ++c) {
    st.obs.push_back({0, c, 0, Pixel(st, c, x), false, true});
    obs.push_back(c);
  }
  assert_true(vsn::InitPoint(&st, 0, obs, 1.0));
  assert_true(st.frames[0].active);
  assert_true((st.frames[0].point - x).norm() < 1e-6);

  // Off by 20 px in one camera: above the gate.
  vsn::BundleState bad = st;
  bad.frames[0].active = false;
  bad.frames[0].point.setZero();
  bad.obs[2].uv += Eigen::Vector2d(20, 0);
  assert_false(vsn::InitPoint(&bad, 0, obs, 1.0));
  assert_false(bad.frames[0].active);
  // One active camera left: too few.
  bad = st;
  bad.frames[0].active = false;
  bad.camera_active[1] = bad.camera_active[2] = 0;
  assert_false(vsn::InitPoint(&bad, 0, obs, 1.0));
}

void test_two_marker_labels(void**) {
  const vsn::BundleState st = Rig(2);
  const vsn::WandFrame truth = TrueFrame(0, Eigen::Vector3d::Zero());
  std::vector<vsn::RegistrationView> views;
  for (int c = 0; c < kM; ++c) views.push_back(ViewOf(st, c, truth));
  std::vector<vsn::RegistrationView> swapped = views;
  std::swap(swapped[2].uv[0], swapped[2].uv[1]);
  vsn::ResolveTwoMarkerLabels(st, &swapped);
  for (int c = 0; c < kM; ++c) assert_true(swapped[c].uv == views[c].uv);
  // The first view decides: swapped there, every other view follows.
  swapped = views;
  std::swap(swapped[0].uv[0], swapped[0].uv[1]);
  vsn::ResolveTwoMarkerLabels(st, &swapped);
  for (int c = 1; c < kM; ++c) {
    assert_true(swapped[c].uv[0] == views[c].uv[1]);
    assert_true(swapped[c].uv[1] == views[c].uv[0]);
  }
}

void test_label_partial_views(void**) {
  vsn::BundleState st = Rig();
  st.frames = {TrueFrame(9, Eigen::Vector3d::Zero())};
  const vsn::WandFrame& f = st.frames[0];
  // Camera 3: B's blob, C's blob 1.5 px off, a spurious blob; camera 2:
  // already labelled before (partial), left alone.
  std::vector<vsn::BlobObservation> blobs;
  auto add = [&](int c, const Eigen::Vector2d& uv) {
    vsn::BlobObservation b;
    b.frame = 9;
    b.camera = c;
    b.uv = uv;
    blobs.push_back(b);
  };
  add(2, Pixel(st, 2, f.point));
  const Eigen::Vector2d b3 = Pixel(st, 3, f.point + st.offsets[1] * f.dir);
  const Eigen::Vector2d c3 =
      Pixel(st, 3, f.point + st.offsets[2] * f.dir) + Eigen::Vector2d(1.5, 0);
  add(3, b3);
  add(3, c3);
  add(3, Eigen::Vector2d(20, 20));
  const vsn::BlobIndex index(blobs);
  st.obs.push_back({0, 2, 0, Pixel(st, 2, f.point), true, true});
  std::vector<std::vector<char>> has_full = {{1, 1, 0, 0}};
  assert_int_equal(vsn::LabelPartialViews(index, has_full, 3.0, &st), 2);
  assert_int_equal(st.obs.size(), 3);
  assert_int_equal(st.obs[1].camera, 3);
  assert_int_equal(st.obs[1].marker, 1);
  assert_true(st.obs[1].uv == b3);
  assert_true(st.obs[1].partial);
  assert_int_equal(st.obs[2].marker, 2);
  assert_true(st.obs[2].uv == c3);
  // Again: every (frame, camera) is labelled now, nothing added.
  assert_int_equal(vsn::LabelPartialViews(index, has_full, 3.0, &st), 0);
  // A gate below C's 1.5 px: only B.
  vsn::BundleState tight = st;
  tight.obs.resize(1);
  assert_int_equal(vsn::LabelPartialViews(index, has_full, 1.0, &tight), 1);
  assert_int_equal(tight.obs[1].marker, 1);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_blob_index_and_full_views), cmocka_unit_test(test_init_frame),
      cmocka_unit_test(test_init_frame_one_view),       cmocka_unit_test(test_init_point),
      cmocka_unit_test(test_two_marker_labels),         cmocka_unit_test(test_label_partial_views),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
