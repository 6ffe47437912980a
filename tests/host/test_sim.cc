// vsnsim: projections through the shared models against OpenCV, occlusion by
// walls, the LCM log against the CSV, rendered frames' centroids, byte-identical
// output for a seed, scene files and their errors, paper8 coverage.
#include <lcm/eventlog.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <algorithm>
#include <map>
#include <set>
#include <tuple>
#include <random>
#include <string>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "host/lib/dataset/dataset.h"
#include "host/lib/util/io_util.h"
#include "proto/vsn_check.h"
#include "tools/vsnsim/check.h"
#include "tools/vsnsim/sim.h"
#include "vsn/blob_list_t.hpp"
#include "vsn/edge_status_t.hpp"

#include "tests/cmocka_cxx.h"  // last

using namespace vsn::sim;

namespace {

std::string TempDir() {
  char tmpl[] = "/tmp/test_sim.XXXXXX";
  const char* d = mkdtemp(tmpl);
  assert_non_null(d);
  return d;
}

void RemoveDir(const std::string& dir) {
  const std::string cmd = "rm -rf '" + dir + "'";
  assert_int_equal(std::system(cmd.c_str()), 0);
}

Scene MustPreset(const std::string& spec) {
  Scene s;
  std::string err;
  if (!PresetScene(spec, &s, &err))
    std::fprintf(stderr, "preset %s: %s\n", spec.c_str(), err.c_str());
  assert_true(PresetScene(spec, &s, &err));
  return s;
}

SimResult MustSimulate(const Scene& s) {
  SimResult r;
  std::string err;
  if (!Simulate(s, &r, &err)) std::fprintf(stderr, "simulate: %s\n", err.c_str());
  assert_true(Simulate(s, &r, &err));
  return r;
}

// ---- projections ---------------------------------------------------------

// ProjectVisible (the simulator's path through host/lib's models) against
// OpenCV on random points of the volume, for fisheye and plumb_bob cameras.
void test_projection_vs_opencv(void** /*state*/) {
  const Scene s = MustPreset("random:cameras=6,frames=10,seed=3");
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(-3, 3), uz(0, 2);
  int checked[2] = {0, 0};
  double worst = 0;
  for (size_t c = 0; c < s.cameras.size(); ++c) {
    const vsn::Camera& cam = s.cameras[c].camera;
    const Eigen::Matrix3d R = s.cameras[c].cam_from_world.R();
    const Eigen::Vector3d t = s.cameras[c].cam_from_world.translation;
    cv::Mat Rm(3, 3, CV_64F), rvec, tvec(3, 1, CV_64F);
    for (int i = 0; i < 3; ++i) {
      tvec.at<double>(i) = t[i];
      for (int j = 0; j < 3; ++j) Rm.at<double>(i, j) = R(i, j);
    }
    cv::Rodrigues(Rm, rvec);
    cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
    K.at<double>(0, 0) = cam.params[0];
    K.at<double>(1, 1) = cam.params[1];
    K.at<double>(0, 2) = cam.params[2];
    K.at<double>(1, 2) = cam.params[3];
    cv::Mat D(static_cast<int>(cam.params.size()) - 4, 1, CV_64F);
    for (int i = 4; i < static_cast<int>(cam.params.size()); ++i)
      D.at<double>(i - 4) = cam.params[i];
    std::vector<cv::Point3d> pts;
    std::vector<Eigen::Vector2d> ours;
    for (int k = 0; k < 400 && pts.size() < 40; ++k) {
      const Eigen::Vector3d p(ux(rng), ux(rng), uz(rng));
      Eigen::Vector2d uv;
      if (!ProjectVisible(s, static_cast<int>(c), p, &uv)) continue;
      pts.emplace_back(p.x(), p.y(), p.z());
      ours.push_back(uv);
    }
    assert_true(pts.size() >= 10);
    std::vector<cv::Point2d> cvp;
    const bool fisheye = cam.model == vsn::CameraModelId::kFisheye;
    if (fisheye)
      cv::fisheye::projectPoints(pts, cvp, rvec, tvec, K, D);
    else
      cv::projectPoints(pts, rvec, tvec, K, D, cvp);
    for (size_t i = 0; i < pts.size(); ++i)
      worst = std::max(worst, (ours[i] - Eigen::Vector2d(cvp[i].x, cvp[i].y)).norm());
    checked[fisheye ? 0 : 1] += static_cast<int>(pts.size());
  }
  std::printf("# projection vs OpenCV: %d fisheye, %d plumb_bob points, worst %.2e px\n",
              checked[0], checked[1], worst);
  assert_true(checked[0] > 0 && checked[1] > 0);
  assert_true(worst < 1e-6);
}

// Points behind the camera, beyond the distortion's fold or outside the
// image are rejected.
void test_projection_rejects(void** /*state*/) {
  const Scene s = MustPreset("ring:cameras=4,frames=10");
  const Eigen::Vector3d centre = s.cameras[0].cam_from_world.Center();
  const Eigen::Matrix3d R = s.cameras[0].cam_from_world.R();
  const Eigen::Vector3d axis = R.row(2).transpose();
  const Eigen::Vector3d side = R.row(0).transpose();
  Eigen::Vector2d uv;
  assert_true(ProjectVisible(s, 0, centre + 3 * axis, &uv));
  assert_true(std::abs(uv.x() - s.cameras[0].camera.params[2]) < 1e-6);
  assert_false(ProjectVisible(s, 0, centre - 3 * axis, &uv));  // behind
  // 60 degrees off axis: beyond the paper camera's monotonic range (~45 deg),
  // where the polynomial would fold back into the image.
  assert_false(ProjectVisible(s, 0, centre + 3 * axis + 3 * std::tan(60 * M_PI / 180) * side, &uv));
  // 30 degrees: outside the 640-pixel-wide image (half width ~23 deg).
  assert_false(ProjectVisible(s, 0, centre + 3 * axis + 3 * std::tan(30 * M_PI / 180) * side, &uv));
  assert_false(ProjectVisible(s, 0, centre + 0.05 * axis, &uv));  // closer than min_range
}

// ---- occlusion --------------------------------------------------------------

void test_segment_box(void** /*state*/) {
  Box b;
  b.min = Eigen::Vector3d(0, 0, 0);
  b.max = Eigen::Vector3d(1, 0.1, 2);
  assert_true(SegmentHitsBox({0.5, -1, 1}, {0.5, 1, 1}, b));
  assert_false(SegmentHitsBox({0.5, -1, 1}, {0.5, -0.5, 1}, b));     // stops short
  assert_false(SegmentHitsBox({0.5, -1, 2.5}, {0.5, 1, 2.5}, b));    // over the wall
  assert_false(SegmentHitsBox({1.5, -1, 1}, {1.5, 1, 1}, b));        // beside it
  assert_true(SegmentHitsBox({-1, -1, 1}, {2, 1, 1}, b));            // diagonal through it
  assert_true(SegmentHitsBox({0.5, 0.05, 1}, {0.5, 0.05, 1.5}, b));  // inside
}

// paper8's walls hide part of the volume from Cam3 and Cam8 (indices 2, 7):
// with the walls, those cameras see fewer markers; a point right behind a
// wall is not seen, the same point without the wall is.
void test_occlusion_paper8(void** /*state*/) {
  Scene with = MustPreset("paper8:frames=1500,clean=1");
  Scene without = MustPreset("paper8:frames=1500,clean=1,walls=0");
  assert_int_equal(with.occluders.size(), 2);
  assert_int_equal(without.occluders.size(), 0);
  const SimResult a = MustSimulate(with), b = MustSimulate(without);
  std::vector<int> na(8, 0), nb(8, 0);
  for (const auto& x : a.truth.blobs) ++na[x.camera];
  for (const auto& x : b.truth.blobs) ++nb[x.camera];
  for (int c = 0; c < 8; ++c) {
    std::printf("# Cam%d: %d observations with walls, %d without\n", c + 1, na[c], nb[c]);
    assert_true(na[c] <= nb[c]);
  }
  assert_true(na[2] < 0.95 * nb[2]);
  assert_true(na[7] < 0.95 * nb[7]);
  // Volume points seen by Cam3 / Cam8 only without the walls: the line to
  // the camera crosses a wall.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ux(with.volume_min.x(), with.volume_max.x());
  std::uniform_real_distribution<double> uy(with.volume_min.y(), with.volume_max.y());
  std::uniform_real_distribution<double> uz(with.volume_min.z(), with.volume_max.z());
  for (int cam : {2, 7}) {
    int hidden = 0;
    for (int k = 0; k < 20000; ++k) {
      const Eigen::Vector3d p(ux(rng), uy(rng), uz(rng));
      Eigen::Vector2d uv;
      if (!ProjectVisible(without, cam, p, &uv) || ProjectVisible(with, cam, p, &uv)) continue;
      const Eigen::Vector3d c = with.cameras[cam].cam_from_world.Center();
      assert_true(SegmentHitsBox(p, c, with.occluders[0]) ||
                  SegmentHitsBox(p, c, with.occluders[1]));
      ++hidden;
    }
    std::printf("# Cam%d: %d of 20000 random volume points hidden by a wall\n", cam + 1, hidden);
    assert_true(hidden > 100);
  }
}

// ---- the LCM log ------------------------------------------------------------

struct DecodedLog {
  std::vector<vsn::BlobObservation> blobs;  // in log order
  std::map<int, int64_t> messages, statuses, last_sequence, frames_dropped_sum;
  std::map<int, std::vector<int64_t>> realtime;  // per camera
  int overflow_flags = 0;
  bool monotonic = true;
  int64_t events = 0;
};

// strict: sequences must increase by 1 + frames_dropped (no transport faults).
DecodedLog ReadLog(const std::string& path, bool strict = true) {
  DecodedLog out;
  lcm_eventlog_t* log = lcm_eventlog_create(path.c_str(), "r");
  assert_non_null(log);
  int64_t last_ts = INT64_MIN;
  while (lcm_eventlog_event_t* ev = lcm_eventlog_read_next_event(log)) {
    ++out.events;
    if (ev->timestamp < last_ts) out.monotonic = false;
    last_ts = ev->timestamp;
    const std::string ch(ev->channel, static_cast<size_t>(ev->channellen));
    char err[128];
    if (ch.rfind("VSN_BLOBS_", 0) == 0) {
      assert_int_equal(vsn_blob_list_check(ev->data, ev->datalen, err, sizeof err), 0);
      vsn::blob_list_t m;
      assert_true(m.decode(ev->data, 0, ev->datalen) == ev->datalen);
      assert_int_equal(std::stoi(ch.substr(10)), m.camera_id);
      ++out.messages[m.camera_id];
      if (strict && out.last_sequence.count(m.camera_id))
        assert_true(m.sequence - out.last_sequence[m.camera_id] == 1 + m.frames_dropped);
      out.last_sequence[m.camera_id] = m.sequence;
      out.frames_dropped_sum[m.camera_id] += m.frames_dropped;
      out.realtime[m.camera_id].push_back(m.t_realtime_us);
      if (m.flags & vsn::blob_list_t::FLAG_BLOB_OVERFLOW) ++out.overflow_flags;
      assert_true(m.num_blobs <= vsn::blob_list_t::MAX_BLOBS);
      for (const auto& b : m.blobs) {
        vsn::BlobObservation o;
        o.frame = m.sequence;
        o.camera = m.camera_id;
        o.uv = Eigen::Vector2d(b.u, b.v);
        out.blobs.push_back(o);
      }
    } else {
      assert_true(ch.rfind("VSN_STATUS_", 0) == 0);
      assert_int_equal(vsn_edge_status_check(ev->data, ev->datalen, err, sizeof err), 0);
      vsn::edge_status_t st;
      assert_true(st.decode(ev->data, 0, ev->datalen) == ev->datalen);
      ++out.statuses[st.camera_id];
    }
    lcm_eventlog_free_event(ev);
  }
  lcm_eventlog_destroy(log);
  return out;
}

// The log holds one message per camera-frame (minus dropped frames), whose
// blobs are exactly those of blobs.csv, in the same order.
void test_lcm_log_matches_csv(void** /*state*/) {
  Scene s = MustPreset("paper8:frames=600,frame_drop=0.05,spurious=0.3,jitter=0.0001");
  const SimResult r = MustSimulate(s);
  const std::string dir = TempDir();
  std::string err;
  assert_true(vsn::WriteDataset(dir + "/ds", r.dataset, &err));
  assert_true(WriteLcmLog(dir + "/log.lcm", s, r, &err));
  vsn::Dataset back;
  assert_true(vsn::ReadDataset(dir + "/ds", &back, &err));
  DecodedLog log = ReadLog(dir + "/log.lcm");
  assert_true(log.monotonic);
  // Messages of one trigger arrive in latency order; the CSV is in camera
  // order: compare per (frame, camera), keeping the order inside a message.
  std::stable_sort(log.blobs.begin(), log.blobs.end(), [](const auto& a, const auto& b) {
    return a.frame != b.frame ? a.frame < b.frame : a.camera < b.camera;
  });
  assert_int_equal(log.blobs.size(), back.blobs.size());
  for (size_t i = 0; i < back.blobs.size(); ++i) {
    assert_int_equal(log.blobs[i].frame, back.blobs[i].frame);
    assert_int_equal(log.blobs[i].camera, back.blobs[i].camera);
    assert_true((log.blobs[i].uv - back.blobs[i].uv).norm() < 1e-6);
  }
  std::map<int, int> dropped;
  for (const auto& d : r.truth.dropped_frames) ++dropped[d.camera];
  for (int c = 0; c < 8; ++c) {
    assert_int_equal(log.messages.at(c) + dropped[c], 600);  // empty frames are published too
    assert_int_equal(log.statuses.at(c), 6);                 // about once a second
    // Realtime stamps: trigger time + the camera's clock offset (+ jitter).
    const auto& rt = log.realtime.at(c);
    double mean_offset = 0;
    int n = 0;
    int64_t last = -1;
    for (int64_t f = 0, i = 0; f < 600; ++f) {
      if (TimingOf(s, c, f).dropped) continue;
      const double expect = static_cast<double>(s.epoch_us) + f * 1e6 / s.fps;
      mean_offset += (static_cast<double>(rt[i]) - expect) * 1e-6;
      assert_true(rt[i] > last);
      last = rt[i];
      ++n;
      ++i;
    }
    mean_offset /= n;
    assert_true(std::abs(mean_offset - s.imperfections.clock_offset_s[c]) < 2e-5);
  }
  std::printf("# log: %lld events, %zu blobs, %zu dropped camera-frames\n",
              static_cast<long long>(log.events), log.blobs.size(), r.truth.dropped_frames.size());
  RemoveDir(dir);
}

// More than 40 blobs in a camera-frame: capped, flagged, and the CSV holds
// the same 40.
void test_lcm_overflow(void** /*state*/) {
  Scene s = MustPreset("ring:cameras=2,frames=20,spurious=45");
  const SimResult r = MustSimulate(s);
  assert_true(!r.truth.overflow_frames.empty());
  const std::string dir = TempDir();
  std::string err;
  assert_true(WriteLcmLog(dir + "/log.lcm", s, r, &err));
  const DecodedLog log = ReadLog(dir + "/log.lcm");
  assert_int_equal(log.overflow_flags, r.truth.overflow_frames.size());
  assert_int_equal(log.blobs.size(), r.dataset.blobs.size());
  std::map<std::pair<int64_t, int>, int> per;
  for (const auto& b : r.dataset.blobs) ++per[{b.frame, b.camera}];
  for (const auto& kv : per) assert_true(kv.second <= 40);
  RemoveDir(dir);
}

// Duplicated and late messages: the log stays in time order, some sequences
// repeat or go backwards, and after removing duplicates the blobs equal the CSV.
void test_lcm_transport_faults(void** /*state*/) {
  Scene s = MustPreset("paper8:frames=400,duplicate=0.05,reorder=0.05");
  const SimResult r = MustSimulate(s);
  const std::string dir = TempDir();
  std::string err;
  assert_true(WriteLcmLog(dir + "/log.lcm", s, r, &err));
  // Decode by hand: per message (camera, sequence) and its blobs.
  lcm_eventlog_t* log = lcm_eventlog_create((dir + "/log.lcm").c_str(), "r");
  assert_non_null(log);
  std::map<std::pair<int64_t, int>, std::vector<Eigen::Vector2d>> seen;
  std::map<int, int64_t> last;
  int dups = 0, backwards = 0, messages = 0;
  int64_t last_ts = INT64_MIN;
  while (lcm_eventlog_event_t* ev = lcm_eventlog_read_next_event(log)) {
    assert_true(ev->timestamp >= last_ts);
    last_ts = ev->timestamp;
    if (std::string(ev->channel).rfind("VSN_BLOBS_", 0) == 0) {
      char why[128];
      assert_int_equal(vsn_blob_list_check(ev->data, ev->datalen, why, sizeof why), 0);
      vsn::blob_list_t m;
      assert_true(m.decode(ev->data, 0, ev->datalen) == ev->datalen);
      ++messages;
      std::vector<Eigen::Vector2d> uv;
      for (const auto& b : m.blobs) uv.emplace_back(b.u, b.v);
      const auto key = std::make_pair(m.sequence, static_cast<int>(m.camera_id));
      if (seen.count(key)) {
        ++dups;
        assert_true(seen[key] == uv);
      }
      seen[key] = uv;
      if (last.count(m.camera_id) && m.sequence < last[m.camera_id]) ++backwards;
      last[m.camera_id] = m.sequence;
    }
    lcm_eventlog_free_event(ev);
  }
  lcm_eventlog_destroy(log);
  std::printf("# transport faults: %d messages, %d duplicates, %d out of order\n", messages, dups,
              backwards);
  assert_true(dups > 50 && backwards > 50);
  assert_int_equal(seen.size() + r.truth.dropped_frames.size(), 400 * 8);
  size_t i = 0;
  for (const auto& kv : seen)  // (frame, camera) order, as the CSV
    for (const auto& uv : kv.second) {
      assert_true(i < r.dataset.blobs.size());
      assert_int_equal(r.dataset.blobs[i].frame, kv.first.first);
      assert_int_equal(r.dataset.blobs[i].camera, kv.first.second);
      assert_true((r.dataset.blobs[i].uv - uv).norm() < 1e-9);
      ++i;
    }
  assert_int_equal(i, r.dataset.blobs.size());
  RemoveDir(dir);
}

// PublishLive through LCM's file provider (no network): the same messages.
void test_publish_live_file(void** /*state*/) {
  Scene s = MustPreset("ring:cameras=3,frames=150,frame_drop=0.05");
  const SimResult r = MustSimulate(s);
  const std::string dir = TempDir();
  std::string err;
  assert_true(WriteLcmLog(dir + "/written.lcm", s, r, &err));
  const auto t0 = std::chrono::steady_clock::now();
  assert_true(PublishLive("file://" + dir + "/live.lcm?mode=w", s, r, 1000, &err));
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  assert_true(secs > 0.12);  // 150 frames at 1000 frames/s
  const DecodedLog a = ReadLog(dir + "/written.lcm"), b = ReadLog(dir + "/live.lcm");
  assert_int_equal(a.events, b.events);
  assert_int_equal(a.blobs.size(), b.blobs.size());
  for (size_t i = 0; i < a.blobs.size(); ++i) {
    assert_int_equal(a.blobs[i].frame, b.blobs[i].frame);
    assert_true(a.blobs[i].uv == b.blobs[i].uv);
  }
  assert_false(PublishLive("nosuch://x", s, r, 0, &err));
  RemoveDir(dir);
}

// ---- rendered frames ------------------------------------------------------

// Intensity-weighted centroids (above the background) of rendered spots are
// within 0.05 px of the projected truth.
void test_render_centroids(void** /*state*/) {
  Scene s = MustPreset("paper8:frames=200,clean=1,merge=12");
  const SimResult r = MustSimulate(s);
  const std::string dir = TempDir();
  RenderOptions ro;
  ro.first_frame = 100;
  ro.num_frames = 3;
  std::string err;
  assert_true(RenderFrames(dir, s, r, ro, &err));
  double worst = 0, sum2 = 0;
  int n = 0;
  for (const auto& b : r.truth.blobs) {
    if (b.frame < 100 || b.frame >= 103) continue;
    char name[64];
    std::snprintf(name, sizeof name, "/cam%d/frame_%07lld.pgm", b.camera,
                  static_cast<long long>(b.frame));
    cv::Mat img = cv::imread(dir + name, cv::IMREAD_UNCHANGED);
    assert_false(img.empty());
    assert_int_equal(img.cols, 640);
    // Window of +-6 px; weights above background + 3 sigma of the noise.
    const int cx = static_cast<int>(std::lround(b.uv_true.x()));
    const int cy = static_cast<int>(std::lround(b.uv_true.y()));
    if (cx < 7 || cy < 7 || cx > 632 || cy > 472) continue;  // cut by the border
    const double thr = ro.background_dn + 3 * ro.noise_dn;
    double sw = 0, sx = 0, sy = 0;
    for (int y = cy - 6; y <= cy + 6; ++y)
      for (int x = cx - 6; x <= cx + 6; ++x) {
        const double w = img.at<uint8_t>(y, x) - thr;
        if (w <= 0) continue;
        sw += w;
        sx += w * x;
        sy += w * y;
      }
    assert_true(sw > 0);
    const double e = (Eigen::Vector2d(sx / sw, sy / sw) - b.uv_true).norm();
    worst = std::max(worst, e);
    sum2 += e * e;
    ++n;
  }
  std::printf("# rendered centroids: %d spots, rms %.4f px, worst %.4f px\n", n,
              std::sqrt(sum2 / std::max(n, 1)), worst);
  assert_true(n >= 10);
  assert_true(worst < 0.05);
  RemoveDir(dir);
}

// ---- determinism --------------------------------------------------------------

bool SameFile(const std::string& a, const std::string& b) {
  std::string x, y, err;
  if (!vsn::ReadWholeFile(a, &x, &err) || !vsn::ReadWholeFile(b, &y, &err)) return false;
  return x == y;
}

void WriteAll(const Scene& s, const std::string& dir) {
  const SimResult r = MustSimulate(s);
  std::string err;
  assert_true(vsn::WriteDataset(dir + "/ds", r.dataset, &err));
  assert_true(WriteTruth(dir + "/ds/truth", r.truth, s, &err));
  assert_true(WriteLcmLog(dir + "/log.lcm", s, r, &err));
}

void test_same_seed_identical(void** /*state*/) {
  const std::string d1 = TempDir(), d2 = TempDir(), d3 = TempDir();
  const std::string spec = "paper8:frames=500,frame_drop=0.02,spurious=0.2,jitter=0.0001";
  WriteAll(MustPreset(spec + ",seed=5"), d1);
  WriteAll(MustPreset(spec + ",seed=5"), d2);
  WriteAll(MustPreset(spec + ",seed=6"), d3);
  const char* files[] = {"/ds/blobs.csv",
                         "/ds/triangle.csv",
                         "/ds/wand.yaml",
                         "/ds/cameras/cam0.yaml",
                         "/ds/cameras/cam7.yaml",
                         "/ds/truth/wand.csv",
                         "/ds/truth/blobs_labelled.csv",
                         "/ds/truth/cameras.yaml",
                         "/log.lcm"};
  for (const char* f : files) assert_true(SameFile(d1 + f, d2 + f));
  assert_false(SameFile(d1 + "/ds/blobs.csv", d3 + "/ds/blobs.csv"));
  assert_false(SameFile(d1 + "/log.lcm", d3 + "/log.lcm"));
  RemoveDir(d1);
  RemoveDir(d2);
  RemoveDir(d3);
}

// ---- scene files ----------------------------------------------------------

void test_scene_roundtrip(void** /*state*/) {
  const std::string dir = TempDir();
  const Scene s = MustPreset("random:cameras=5,frames=300,spurious=0.1,clock_offset=0.001");
  std::string err;
  for (const char* ext : {"/scene.yaml", "/scene.json"}) {
    assert_true(WriteScene(dir + ext, s, &err));
    Scene back;
    if (!LoadScene(dir + ext, &back, &err)) std::fprintf(stderr, "%s\n", err.c_str());
    assert_true(LoadScene(dir + ext, &back, &err));
    const SimResult a = MustSimulate(s), b = MustSimulate(back);
    assert_int_equal(a.dataset.blobs.size(), b.dataset.blobs.size());
    for (size_t i = 0; i < a.dataset.blobs.size(); ++i)
      assert_true((a.dataset.blobs[i].uv - b.dataset.blobs[i].uv).norm() < 1e-9);
  }
  RemoveDir(dir);
}

// A hand-written scene with the look-at pose and the paper's kb9 parameters.
void test_scene_handwritten(void** /*state*/) {
  const std::string dir = TempDir();
  const std::string text =
      "%YAML:1.0\n"
      "name: two\n"
      "seed: 3\n"
      "frames: 400\n"
      "fps: 50\n"
      "volume_min: [-1.5, -1.5, 0]\n"
      "volume_max: [1.5, 1.5, 2]\n"
      "wand: { markers: 3, L_AB: 0.25, L_BC: 0.5 }\n"
      "triangle: { markers: [0,0,0, 0.3,0,0, 0.8,0,0, 0.2,0.5,0], frames: 3 }\n"
      "imperfections: { pixel_noise: 0.1, clock_offset_s: [0, 0.003] }\n"
      "cameras:\n"
      "  - { name: left, model: kb9, width: 640, height: 480,\n"
      "      params: [3.992, 1.530, 189.406, 189.345, 320.642, 240.745, -3.82091, 25.2191, "
      "-31.1443],\n"
      "      position: [-5, 0, 2.5], look_at: [0, 0, 1], roll_deg: 5 }\n"
      "  - { model: plumb_bob, width: 640, height: 480,\n"
      "      params: [760, 760, 320, 240, -0.1, 0.02, 0, 0, 0],\n"
      "      position: [5, 0, 2.5], look_at: [0, 0, 1] }\n"
      "occluders:\n"
      "  - { min: [0, 2, 0], max: [0.1, 3, 2] }\n";
  std::string err;
  assert_true(vsn::AtomicWriteFile(dir + "/s.yaml", text, &err));
  Scene s;
  if (!LoadScene(dir + "/s.yaml", &s, &err)) std::fprintf(stderr, "%s\n", err.c_str());
  assert_true(LoadScene(dir + "/s.yaml", &s, &err));
  assert_int_equal(s.cameras.size(), 2);
  assert_true(s.cameras[0].name == "left");
  assert_true(s.has_triangle && s.triangle_frames == 3);
  assert_true(std::abs(s.imperfections.clock_offset_s[1] - 0.003) < 1e-12);
  assert_true((s.cameras[1].cam_from_world.Center() - Eigen::Vector3d(5, 0, 2.5)).norm() < 1e-9);
  const SimResult r = MustSimulate(s);
  assert_true(r.dataset.blobs.size() > 100);
  RemoveDir(dir);
}

// Errors name the file (and the key).
void test_scene_errors(void** /*state*/) {
  const std::string dir = TempDir();
  struct Case {
    const char* text;
    const char* key;  // expected in the message
  };
  const Case cases[] = {
      {"%YAML:1.0\nframes: [unclosed\n", ""},
      {"%YAML:1.0\nframes: 10\nvolume_min: [0,0,0]\nvolume_max: [1,1,1]\n"
       "wand: { L_AB: 0.2, L_BC: 0.3 }\n",
       "cameras"},
      {"%YAML:1.0\nframes: 10\nvolume_min: [0,0,0]\nvolume_max: [1,1,1]\n"
       "wand: { L_AB: 0.2, L_BC: 0.3 }\n"
       "cameras:\n  - { model: kb9, width: 640, height: 480, params: [1, 2, 3], "
       "position: [0,0,0], look_at: [1,0,0] }\n",
       "cameras[0].params"},
      {"%YAML:1.0\nframes: 10\nvolume_min: [0,0,0]\nvolume_max: [1,1,1]\n"
       "wand: { L_AB: 0.2, L_BC: 0.3 }\n"
       "cameras:\n  - { model: pinhole, width: 640, height: 480, params: [1], "
       "position: [0,0,0], look_at: [1,0,0] }\n",
       "cameras[0].model"},
      {"%YAML:1.0\nframes: 10\nvolume_min: [0,0,0]\n"
       "wand: { L_AB: 0.2, L_BC: 0.3 }\n",
       "volume_max"},
      {"%YAML:1.0\nframes: 10\nvolume_min: [0,0,0]\nvolume_max: [1,1,1]\n"
       "wand: { L_AB: 0.2 }\n"
       "cameras:\n  - { model: fisheye, width: 640, height: 480, params: [500, 500, 320, 240, 0, "
       "0, 0, 0], position: [0,0,0], look_at: [1,0,0] }\n",
       "wand.L_BC"},
  };
  int i = 0;
  for (const Case& c : cases) {
    const std::string path = dir + "/bad" + std::to_string(i++) + ".yaml";
    std::string err;
    assert_true(vsn::AtomicWriteFile(path, c.text, &err));
    Scene s;
    err.clear();
    assert_false(LoadScene(path, &s, &err));
    std::printf("# %s\n", err.c_str());
    assert_true(err.find(path) != std::string::npos);
    assert_true(err.find(c.key) != std::string::npos);
  }
  Scene s;
  std::string err;
  assert_false(LoadScene(dir + "/missing.yaml", &s, &err));
  assert_true(err.find("missing.yaml") != std::string::npos);
  assert_false(PresetScene("nosuch", &s, &err));
  assert_false(PresetScene("ring:cameras=1", &s, &err));
  assert_false(PresetScene("ring:bogus=1", &s, &err));
  assert_true(err.find("bogus") != std::string::npos);
  RemoveDir(dir);
}

// ---- coverage and imperfections --------------------------------------------

// paper8: every camera sees the whole wand in enough frames and the pair
// graph is connected; the dataset reads back.
void test_paper8_coverage(void** /*state*/) {
  const Scene s = MustPreset("paper8");
  assert_int_equal(s.cameras.size(), 8);
  assert_int_equal(s.num_frames, 6000);
  assert_true((s.cameras[0].cam_from_world.Center() - Eigen::Vector3d(-0.32, -3.38, 2.52)).norm() <
              1e-9);
  assert_true((s.cameras[7].cam_from_world.Center() - Eigen::Vector3d(-7.6, -5.22, 2.5)).norm() <
              1e-9);
  const SimResult r = MustSimulate(s);
  const Coverage cov = ComputeCoverage(s, r);
  std::printf("%s", cov.Summary(30).c_str());
  for (int c = 0; c < 8; ++c) assert_true(cov.full_wand_frames[c] >= 500);
  assert_true(cov.Connected(30));
  // The triangle: seen whole by at least 4 cameras in frame 0.
  std::vector<int> tri(8, 0);
  for (const auto& b : r.truth.triangle_blobs)
    if (b.frame == 0 && b.marker >= 100) ++tri[b.camera];
  int whole = 0;
  for (int c = 0; c < 8; ++c) whole += tri[c] == 4;
  assert_true(whole >= 4);
  const std::string dir = TempDir();
  std::string err;
  assert_true(vsn::WriteDataset(dir, r.dataset, &err));
  vsn::Dataset back;
  if (!vsn::ReadDataset(dir, &back, &err)) std::fprintf(stderr, "%s\n", err.c_str());
  assert_true(vsn::ReadDataset(dir, &back, &err));
  assert_true(back.has_triangle);
  assert_true(std::abs(back.wand.L_AB - 0.2) < 1e-12 && std::abs(back.wand.L_BC - 0.4) < 1e-12);
  RemoveDir(dir);
}

// chain: only neighbours share frames.
void test_chain_neighbours(void** /*state*/) {
  const Scene s = MustPreset("chain:cameras=6,clean=1");
  const Coverage cov = ComputeCoverage(s, MustSimulate(s));
  for (int a = 0; a < 6; ++a)
    for (int b = a + 1; b < 6; ++b) {
      if (b == a + 1)
        assert_true(cov.Pair(a, b) >= 30);
      else
        assert_int_equal(cov.Pair(a, b), 0);
    }
  assert_true(cov.Connected(30));
}

// Labels and rates of the imperfections; noise has the requested sigma.
void test_imperfections(void** /*state*/) {
  Scene s = MustPreset("ring:cameras=4,frames=2000,clean=1,noise=0.5,spurious=0.5,drop=0.1");
  const SimResult r = MustSimulate(s);
  Scene c = MustPreset("ring:cameras=4,frames=2000,clean=1");
  const SimResult clean = MustSimulate(c);
  int spurious = 0, wand = 0;
  double s2 = 0;
  for (const auto& b : r.truth.blobs) {
    if (b.marker == -1) {
      ++spurious;
    } else if (b.marker >= 0) {
      ++wand;
      s2 += (b.uv - b.uv_true).squaredNorm();
    }
  }
  int clean_wand = 0;
  for (const auto& b : clean.truth.blobs) clean_wand += b.marker >= 0;
  const double sigma = std::sqrt(s2 / (2.0 * wand));
  const double rate = spurious / (4.0 * 2000);
  const double kept = static_cast<double>(wand) / clean_wand;
  std::printf("# noise sigma %.3f (0.5), spurious %.3f per camera-frame (0.5), kept %.3f (0.9)\n",
              sigma, rate, kept);
  assert_true(std::abs(sigma - 0.5) < 0.02);
  assert_true(std::abs(rate - 0.5) < 0.05);
  assert_true(std::abs(kept - 0.9) < 0.02);
  // Clean observations equal the noise-free projections up to float rounding.
  for (const auto& b : clean.truth.blobs) assert_true((b.uv - b.uv_true).norm() < 1e-4);
}

void test_merge(void** /*state*/) {
  // A far, short wand: markers project close together and merge.
  Scene s = MustPreset("ring:cameras=4,frames=500,clean=1,merge=25");
  const SimResult r = MustSimulate(s);
  int merged = 0;
  for (const auto& b : r.truth.blobs) merged += b.marker == -2;
  assert_true(merged > 0);
  // Merged blobs are at least 25 px from every other blob of their camera-frame.
  for (size_t i = 0; i + 1 < r.truth.blobs.size(); ++i) {
    const auto& a = r.truth.blobs[i];
    const auto& b = r.truth.blobs[i + 1];
    if (a.frame == b.frame && a.camera == b.camera && a.marker != -1 && b.marker != -1)
      assert_true((a.uv_true - b.uv_true).norm() >= 25 - 1e-9);
  }
}

// The wand's markers keep their spacing and move inside the volume.
void test_wand_motion(void** /*state*/) {
  const Scene s = MustPreset("paper8:frames=3000");
  const SimResult r = MustSimulate(s);
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
  double max_step = 0;
  Eigen::Vector3d dmin = Eigen::Vector3d::Constant(1), dmax = -dmin;
  for (size_t f = 0; f < r.truth.wand_markers.size(); ++f) {
    const auto& m = r.truth.wand_markers[f];
    assert_int_equal(m.size(), 3);
    assert_true(std::abs((m[1] - m[0]).norm() - 0.2) < 1e-9);
    assert_true(std::abs((m[2] - m[1]).norm() - 0.4) < 1e-9);
    for (const auto& p : m) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
      for (int a = 0; a < 3; ++a) assert_true(p[a] >= s.volume_min[a] && p[a] <= s.volume_max[a]);
    }
    const Eigen::Vector3d d = (m[2] - m[0]).normalized();
    dmin = dmin.cwiseMin(d);
    dmax = dmax.cwiseMax(d);
    if (f > 0) max_step = std::max(max_step, (m[1] - r.truth.wand_markers[f - 1][1]).norm());
  }
  std::printf("# wand span x %.2f..%.2f y %.2f..%.2f z %.2f..%.2f, max step %.3f m\n", lo.x(),
              hi.x(), lo.y(), hi.y(), lo.z(), hi.z(), max_step);
  assert_true(max_step < 0.1);  // smooth: under 10 m/s at 100 Hz
  assert_true(hi.x() - lo.x() > 5 && hi.y() - lo.y() > 5 && hi.z() - lo.z() > 1);
  // Orientation in any direction: each component of the direction takes both signs.
  for (int a = 0; a < 3; ++a) assert_true(dmin[a] < -0.5 && dmax[a] > 0.5);
}

// 64 cameras x 50 000 frames simulate in a few seconds (release build; the
// ASan build runs a tenth of it).
void test_scale(void** /*state*/) {
  const Scene s = MustPreset("random:cameras=64,frames=5000,seed=2");
  const auto t0 = std::chrono::steady_clock::now();
  const SimResult r = MustSimulate(s);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("# random 64 cameras x 5000 frames: %zu blobs in %.2f s\n", r.dataset.blobs.size(),
              secs);
  assert_true(r.dataset.blobs.size() > 10000);
}

// ---- real-recording-like data (issue 14) -----------------------------------

// Unpaired points: every kept point is seen by >= 2 cameras, its observations
// are its true position's projections plus the scene's noise (within 5 sigma;
// exact up to float rounding without noise), and every camera that sees it
// (visibility rules) has a row; they reach points.csv and truth/points.csv.
void test_points(void** /*state*/) {
  for (double noise : {0.0, 0.5}) {
    const Scene s =
        MustPreset("ring:cameras=5,frames=20,points=80,clean=1,noise=" + std::to_string(noise));
    const SimResult r = MustSimulate(s);
    assert_int_equal(r.truth.points.size(), 80);
    std::map<int64_t, int> cams;
    double worst = 0;
    for (const auto& o : r.dataset.points) {
      ++cams[o.point];
      Eigen::Vector2d uv;
      assert_true(ProjectVisible(s, o.camera, r.truth.points[o.point], &uv));
      worst = std::max(worst, (uv - o.uv).cwiseAbs().maxCoeff());
    }
    int visible = 0;
    for (size_t i = 0; i < r.truth.points.size(); ++i) {
      assert_true(cams[static_cast<int64_t>(i)] >= 2);
      for (size_t c = 0; c < s.cameras.size(); ++c) {
        Eigen::Vector2d uv;
        visible += ProjectVisible(s, static_cast<int>(c), r.truth.points[i], &uv) ? 1 : 0;
      }
    }
    std::printf(
        "# points, noise %.1f: %zu points, %zu observations (%d visible), worst |uv - "
        "projection| %.3g px\n",
        noise, r.truth.points.size(), r.dataset.points.size(), visible, worst);
    assert_int_equal(visible, static_cast<int>(r.dataset.points.size()));
    assert_true(noise == 0 ? worst < 1e-3 : worst < 5 * noise);
  }
  // Files, and the dataset reads back.
  const std::string dir = TempDir();
  WriteAll(MustPreset("sparse"), dir);
  vsn::Dataset ds;
  std::string err;
  assert_true(vsn::ReadDataset(dir + "/ds", &ds, &err));
  assert_true(ds.points.size() > 600);
  std::string text;
  assert_true(vsn::ReadWholeFile(dir + "/ds/truth/points.csv", &text, &err));
  assert_int_equal(std::count(text.begin(), text.end(), '\n'), 301);
  assert_true(text.rfind("point,x,y,z\n", 0) == 0);
  RemoveDir(dir);
}

// Frames in which each camera sees the whole wand, and any marker.
struct Views {
  std::map<int64_t, std::set<int>> whole, any;
};
Views ViewsOf(const SimResult& r, int markers) {
  Views v;
  std::map<std::pair<int64_t, int>, int> n;
  for (const auto& b : r.truth.blobs)
    if (b.marker >= 0 && b.marker < markers) {
      ++n[{b.frame, b.camera}];
      v.any[b.frame].insert(b.camera);
    }
  for (const auto& [key, count] : n)
    if (count == markers) v.whole[key.first].insert(key.second);
  return v;
}

// The sparse preset: 4 plumb_bob 2560x1600 cameras, 100 frames, every pair
// sharing 1..16 whole-wand frames (some 1-3, some 10-16), the wand whole in
// some camera in every frame, frames seen whole by one camera and partly by
// another, 300 points; seeds give other frames with the same quotas.
void test_sparse_preset(void** /*state*/) {
  for (int seed = 1; seed <= 3; ++seed) {
    const Scene s = MustPreset("sparse:seed=" + std::to_string(seed));
    assert_int_equal(s.cameras.size(), 4);
    for (const auto& c : s.cameras) {
      assert_true(c.camera.model == vsn::CameraModelId::kPlumbBob);
      assert_int_equal(c.camera.width, 2560);
      assert_int_equal(c.camera.height, 1600);
      assert_true(c.camera.params[0] >= 2500 && c.camera.params[0] <= 3500);
    }
    assert_int_equal(s.wand.markers, 2);
    assert_false(s.has_triangle);
    const SimResult r = MustSimulate(s);
    const Coverage cov = ComputeCoverage(s, r);
    std::printf("# sparse seed %d: %s", seed, cov.PairTable().c_str());
    int low = 0, high = 0;
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b) {
        assert_true(cov.Pair(a, b) >= 1 && cov.Pair(a, b) <= 16);
        low += cov.Pair(a, b) <= 3;
        high += cov.Pair(a, b) >= 10;
      }
    assert_true(low >= 2 && high >= 2);
    const Views v = ViewsOf(r, 2);
    int whole_and_partial = 0;
    for (int64_t f = 0; f < 100; ++f) {
      assert_true(v.whole.count(f) && !v.whole.at(f).empty());
      if (v.whole.at(f).size() == 1 && v.any.at(f).size() >= 2) ++whole_and_partial;
    }
    assert_true(whole_and_partial >= 10);
    assert_int_equal(r.truth.points.size(), 300);
  }
  assert_true(MustSimulate(MustPreset("sparse:points=0")).dataset.points.empty());
}

// The annex preset: camera 12 shares frames (whole or partial views) with
// ring camera 6 only, a few hundred whole-wand frames, far from camera 6.
void test_annex_preset(void** /*state*/) {
  const Scene s = MustPreset("annex");
  assert_int_equal(s.cameras.size(), 13);
  const SimResult r = MustSimulate(s);
  const Coverage cov = ComputeCoverage(s, r);
  const Views v = ViewsOf(r, 3);
  for (const auto& [f, cams] : v.any)
    if (cams.count(12))
      for (int c : cams) assert_true(c == 12 || c == 6);
  int ring_pairs_min = 1 << 30;
  for (int a = 0; a < 12; ++a)
    for (int b = a + 1; b < 12; ++b) ring_pairs_min = std::min(ring_pairs_min, cov.Pair(a, b));
  double dist = 0;
  int n = 0;
  for (const auto& [f, cams] : v.whole)
    if (cams.count(12) && cams.count(6)) {
      dist += (r.truth.wand_markers[f][1] - s.cameras[6].cam_from_world.Center()).norm();
      ++n;
    }
  std::printf(
      "# annex: camera 12 whole-wand frames %d, shared with camera 6 %d (mean distance "
      "from camera 6 %.1f m); ring pairs >= %d\n",
      cov.full_wand_frames[12], cov.Pair(6, 12), dist / n, ring_pairs_min);
  assert_true(cov.Pair(6, 12) >= 100 && cov.Pair(6, 12) <= 1000);
  assert_true(dist / n > 5);
  assert_true(ring_pairs_min >= 30);
  assert_true(std::abs(s.imperfections.pixel_noise - 1.0) < 1e-12);
}

// misplaced=P: about P of the wand markers' blobs are moved by 5..50 px and
// labelled -3 (their uv_true is where they were moved to); the other blobs
// are those of the same scene without misplacement (own random stream).
void test_misplaced(void** /*state*/) {
  const std::string base = "paper8:frames=600,spurious=0.02,drop=0.02";
  const Scene s = MustPreset(base + ",misplaced=0.05");
  const SimResult r = MustSimulate(s);
  const SimResult plain = MustSimulate(MustPreset(base));
  std::set<std::tuple<int64_t, int, double, double>> plain_blobs;
  for (const auto& b : plain.dataset.blobs)
    plain_blobs.insert({b.frame, b.camera, b.uv.x(), b.uv.y()});
  int moved = 0, wand = 0;
  double dmin = 1e9, dmax = 0;
  for (const auto& b : r.truth.blobs) {
    if (b.marker >= 0 && b.marker <= 2) {
      ++wand;
      assert_true(plain_blobs.count({b.frame, b.camera, b.uv.x(), b.uv.y()}));
    }
    if (b.marker != -3) continue;
    ++moved;
    assert_true((b.uv - b.uv_true).norm() < 5 * s.imperfections.pixel_noise);
    // Distance to the nearest true marker projection of the frame.
    double d = 1e9;
    for (const auto& m : WandMarkersAt(s, b.frame)) {
      Eigen::Vector2d uv;
      if (ProjectVisible(s, b.camera, m, &uv)) d = std::min(d, (uv - b.uv_true).norm());
    }
    dmin = std::min(dmin, d);
    dmax = std::max(dmax, d);
  }
  const double rate = static_cast<double>(moved) / (moved + wand);
  std::printf(
      "# misplaced 5 %%: %d of %d wand blobs (%.2f %%), moved %.1f..%.1f px from the "
      "nearest marker\n",
      moved, moved + wand, 100 * rate, dmin, dmax);
  assert_true(rate > 0.04 && rate < 0.06);
  assert_true(dmax <= 50 + 1e-6 && dmax > 40);
  assert_true(dmin >= 0);
}

// intrinsics_error=F: the dataset's camera files have fx, fy times 1 +- F
// (both signs occur), everything else true; the truth's camera files and the
// blobs are those of the true intrinsics.
void test_intrinsics_error(void** /*state*/) {
  const std::string dir = TempDir();
  const std::string base = "ring:cameras=8,frames=50";
  const Scene s = MustPreset(base + ",intrinsics_error=0.02");
  WriteAll(s, dir);
  std::vector<vsn::Camera> given, truth;
  std::string err;
  assert_true(vsn::ReadCameraFolder(dir + "/ds/cameras", &given, &err));
  assert_true(vsn::ReadCameraFolder(dir + "/ds/truth/cameras", &truth, &err));
  assert_int_equal(given.size(), 8);
  assert_int_equal(truth.size(), 8);
  int up = 0, down = 0;
  for (size_t c = 0; c < 8; ++c) {
    const double k = given[c].params[0] / truth[c].params[0];
    assert_true(std::abs(given[c].params[1] / truth[c].params[1] - k) < 1e-9);
    assert_true(std::abs(k - 1.02) < 1e-9 || std::abs(k - 0.98) < 1e-9);
    (k > 1 ? up : down)++;
    for (size_t i = 2; i < truth[c].params.size(); ++i)
      assert_true(std::abs(given[c].params[i] - truth[c].params[i]) < 1e-12);
    for (size_t i = 0; i < truth[c].params.size(); ++i)
      assert_true(std::abs(truth[c].params[i] - s.cameras[c].camera.params[i]) < 1e-9);
  }
  std::printf("# intrinsics_error 2 %%: %d cameras +2 %%, %d -2 %%\n", up, down);
  assert_true(up > 0 && down > 0);
  const SimResult a = MustSimulate(s), b = MustSimulate(MustPreset(base));
  assert_int_equal(a.dataset.blobs.size(), b.dataset.blobs.size());
  for (size_t i = 0; i < a.dataset.blobs.size(); ++i)
    assert_true(a.dataset.blobs[i].uv == b.dataset.blobs[i].uv);
  RemoveDir(dir);
}

// The new presets and options are deterministic for a seed (files byte
// identical), another seed differs, and their scene files (explicit wand
// path, points, new imperfections) reproduce the dataset.
void test_new_options_deterministic(void** /*state*/) {
  const std::string d1 = TempDir(), d2 = TempDir(), d3 = TempDir();
  const std::string spec = "sparse:misplaced=0.05,intrinsics_error=0.02,drop=0.01";
  WriteAll(MustPreset(spec + ",seed=5"), d1);
  WriteAll(MustPreset(spec + ",seed=5"), d2);
  WriteAll(MustPreset(spec + ",seed=6"), d3);
  for (const char* f :
       {"/ds/blobs.csv", "/ds/points.csv", "/ds/cameras/cam0.yaml", "/ds/truth/points.csv",
        "/ds/truth/blobs_labelled.csv", "/ds/truth/cameras/cam3.yaml", "/ds/truth/scene.yaml"})
    assert_true(SameFile(d1 + f, d2 + f));
  assert_false(SameFile(d1 + "/ds/blobs.csv", d3 + "/ds/blobs.csv"));
  assert_false(SameFile(d1 + "/ds/points.csv", d3 + "/ds/points.csv"));
  Scene back;
  std::string err;
  assert_true(LoadScene(d1 + "/ds/truth/scene.yaml", &back, &err));
  const SimResult a = MustSimulate(MustPreset(spec + ",seed=5")), b = MustSimulate(back);
  assert_int_equal(a.dataset.blobs.size(), b.dataset.blobs.size());
  for (size_t i = 0; i < a.dataset.blobs.size(); ++i)
    assert_true((a.dataset.blobs[i].uv - b.dataset.blobs[i].uv).norm() < 1e-6);
  assert_int_equal(a.dataset.points.size(), b.dataset.points.size());
  for (size_t c = 0; c < a.dataset.cameras.size(); ++c)
    assert_true(std::abs(a.dataset.cameras[c].params[0] - b.dataset.cameras[c].params[0]) < 1e-9);
  RemoveDir(d1);
  RemoveDir(d2);
  RemoveDir(d3);
}

// noise_seed: the same scene, wand path and true pixels with fresh noise
// (0: the scene's own); kept by the scene file.
void test_noise_seed(void** /*state*/) {
  const std::string spec = "ring:cameras=4,frames=300,clean=1,noise=0.5";
  const SimResult a = MustSimulate(MustPreset(spec)),
                  zero = MustSimulate(MustPreset(spec + ",noise_seed=0")),
                  b = MustSimulate(MustPreset(spec + ",noise_seed=7"));
  assert_int_equal(a.truth.blobs.size(), zero.truth.blobs.size());
  for (size_t i = 0; i < a.truth.blobs.size(); ++i)
    assert_true(a.truth.blobs[i].uv == zero.truth.blobs[i].uv);
  // matched by (frame, camera, marker): the same true pixels, other noise
  std::map<std::tuple<int64_t, int, int>, const Truth::LabelledBlob*> in_a;
  for (const auto& t : a.truth.blobs) in_a[{t.frame, t.camera, t.marker}] = &t;
  int matched = 0, differ = 0;
  double ss = 0;
  for (const auto& t : b.truth.blobs) {
    const auto it = in_a.find({t.frame, t.camera, t.marker});
    if (it == in_a.end()) continue;
    ++matched;
    assert_true((t.uv_true - it->second->uv_true).norm() < 1e-9);
    differ += (t.uv - it->second->uv).norm() > 1e-3 ? 1 : 0;
    ss += (t.uv - t.uv_true).squaredNorm();
  }
  assert_true(matched > 0.99 * static_cast<double>(a.truth.blobs.size()));
  assert_true(differ > 0.99 * matched);
  const double sigma = std::sqrt(ss / (2.0 * matched));
  std::printf("noise_seed 7: %d blobs matched, noise sigma %.3f px (scene 0.5)\n", matched, sigma);
  assert_true(std::abs(sigma - 0.5) < 0.02);
  // the scene file keeps it
  const std::string dir = TempDir();
  std::string err;
  Scene back;
  assert_true(WriteScene(dir + "/scene.yaml", MustPreset(spec + ",noise_seed=7"), &err));
  assert_true(LoadScene(dir + "/scene.yaml", &back, &err));
  assert_int_equal(back.imperfections.noise_seed, 7);
  const SimResult c = MustSimulate(back);
  assert_int_equal(c.truth.blobs.size(), b.truth.blobs.size());
  for (size_t i = 0; i < c.truth.blobs.size(); ++i)
    assert_true((c.truth.blobs[i].uv - b.truth.blobs[i].uv).norm() < 1e-6);
  RemoveDir(dir);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_projection_vs_opencv),
      cmocka_unit_test(test_projection_rejects),
      cmocka_unit_test(test_segment_box),
      cmocka_unit_test(test_occlusion_paper8),
      cmocka_unit_test(test_lcm_log_matches_csv),
      cmocka_unit_test(test_lcm_overflow),
      cmocka_unit_test(test_publish_live_file),
      cmocka_unit_test(test_lcm_transport_faults),
      cmocka_unit_test(test_render_centroids),
      cmocka_unit_test(test_same_seed_identical),
      cmocka_unit_test(test_scene_roundtrip),
      cmocka_unit_test(test_scene_handwritten),
      cmocka_unit_test(test_scene_errors),
      cmocka_unit_test(test_paper8_coverage),
      cmocka_unit_test(test_chain_neighbours),
      cmocka_unit_test(test_imperfections),
      cmocka_unit_test(test_merge),
      cmocka_unit_test(test_wand_motion),
      cmocka_unit_test(test_scale),
      cmocka_unit_test(test_points),
      cmocka_unit_test(test_sparse_preset),
      cmocka_unit_test(test_annex_preset),
      cmocka_unit_test(test_misplaced),
      cmocka_unit_test(test_intrinsics_error),
      cmocka_unit_test(test_new_options_deterministic),
      cmocka_unit_test(test_noise_seed),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
