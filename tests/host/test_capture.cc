// The capture pipeline end to end on simulator logs, and the validation of
// every message field.
//
// The log: vsnsim's messages (ForEachLcmEvent: board clock offsets of up to
// +-0.5 s, timestamp jitter, 5 % dropped frames, spurious blobs), with, on
// top, per-camera sequence offsets (real drivers do not share sequence
// numbers), 2 % duplicated messages, 3 % messages delayed past the next
// frames (out of order) and corrupt, truncated and foreign messages. The
// truth (labelled blobs) says which camera-frames hold the whole wand: at
// least 99.5 % of them must come out in the right synchronized frame with
// their blobs, and the wand identification on the captured dataset must
// label no marker wrongly.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <random>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include <lcm/eventlog.h>

#include "host/lib/live/capture.h"
#include "host/lib/dataset/dataset.h"
#include "host/lib/util/io_util.h"
#include "host/lib/live/lcm_input.h"
#include "host/lib/calib/wand_id.h"
#include "tools/vsnsim/sim.h"
#include "vsn/blob_list_t.hpp"
#include "vsn/edge_status_t.hpp"

#include "tests/cmocka_cxx.h"  // last

using vsn::BadReason;
using vsn::Camera;
using vsn::CameraFrame;

namespace {

struct Event {
  int64_t t;
  std::string channel;
  std::vector<uint8_t> data;
};

std::string TempDir() {
  char tmpl[] = "/tmp/vsn_test_capture_XXXXXX";
  const char* d = mkdtemp(tmpl);
  assert_non_null(d);
  return d;
}

bool WriteLog(const std::string& path, const std::vector<Event>& events) {
  lcm_eventlog_t* log = lcm_eventlog_create(path.c_str(), "w");
  if (!log) return false;
  for (const auto& e : events) {
    lcm_eventlog_event_t ev;
    ev.eventnum = 0;
    ev.timestamp = e.t;
    ev.channellen = static_cast<int32_t>(e.channel.size());
    ev.datalen = static_cast<int32_t>(e.data.size());
    ev.channel = const_cast<char*>(e.channel.c_str());
    ev.data = const_cast<uint8_t*>(e.data.data());
    if (lcm_eventlog_write_event(log, &ev) != 0) return false;
  }
  lcm_eventlog_destroy(log);
  return true;
}

std::vector<uint8_t> Encode(const vsn::blob_list_t& m) {
  std::vector<uint8_t> b(static_cast<size_t>(m.getEncodedSize()));
  assert_int_equal(m.encode(b.data(), 0, static_cast<int>(b.size())), static_cast<int>(b.size()));
  return b;
}

Camera TestCamera() {
  Camera c;
  c.model = vsn::CameraModelId::kPlumbBob;
  c.width = 640;
  c.height = 480;
  c.params = {500, 500, 319.5, 239.5, 0, 0, 0, 0, 0};
  return c;
}

vsn::blob_list_t GoodMessage(int cam, int64_t seq) {
  vsn::blob_list_t m;
  m.camera_id = static_cast<int16_t>(cam);
  m.sequence = seq;
  m.t_mono_us = 1000 + seq * 10000;
  m.t_realtime_us = 1767225600000000 + seq * 10000;
  m.exposure_us = 500;
  m.gain = 1;
  m.width = 640;
  m.height = 480;
  m.threshold = 40;
  m.flags = 0;
  m.frames_dropped = 0;
  m.num_blobs = 2;
  m.blobs.resize(2);
  for (int i = 0; i < 2; ++i) {
    vsn::blob_t& b = m.blobs[i];
    b.u = 100.5f + 50 * i;
    b.v = 200.25f;
    b.area = 12;
    b.intensity = 900;
    b.peak = 200;
    b.mxx = b.myy = 1.0f;
    b.mxy = 0;
  }
  return m;
}

// ---- validation of single messages ------------------------------------------

void ExpectBad(const std::string& ch, const std::vector<uint8_t>& d, BadReason want) {
  std::vector<Camera> cams(4, TestCamera());
  CameraFrame f;
  BadReason r = BadReason::kField;
  std::string why;
  const bool ok =
      vsn::ParseBlobList(ch, d.data(), static_cast<int>(d.size()), 1, cams, &f, &r, &why);
  if (ok || r != want)
    std::fprintf(stderr, "%s: ok=%d reason=%s why=%s\n", ch.c_str(), ok, vsn::BadReasonName(r),
                 why.c_str());
  assert_false(ok);
  assert_int_equal(static_cast<int>(r), static_cast<int>(want));
  assert_false(why.empty());
}

void test_parse_good(void** state) {
  (void)state;
  std::vector<Camera> cams(4, TestCamera());
  const auto d = Encode(GoodMessage(2, 77));
  CameraFrame f;
  BadReason r;
  std::string why;
  assert_true(vsn::ParseBlobList("VSN_BLOBS_2", d.data(), static_cast<int>(d.size()), 123, cams, &f,
                                 &r, &why));
  assert_int_equal(f.camera, 2);
  assert_int_equal(f.sequence, 77);
  assert_int_equal(f.recv_us, 123);
  assert_int_equal(f.uv.size(), 2);
  assert_true(f.uv[1].x() == 150.5);
  char kind;
  assert_int_equal(vsn::ChannelCameraId("VSN_BLOBS_12", &kind), 12);
  assert_int_equal(kind, 'B');
  assert_int_equal(vsn::ChannelCameraId("VSN_STATUS_0", &kind), 0);
  assert_int_equal(kind, 'S');
  assert_int_equal(vsn::ChannelCameraId("VSN_BLOBS_", &kind), -1);
  assert_int_equal(vsn::ChannelCameraId("VSN_BLOBS_01", &kind), -1);
  assert_int_equal(vsn::ChannelCameraId("VSN_BLOBS_1x", &kind), -1);
  assert_int_equal(vsn::ChannelCameraId("VSN_BLOBS_99999", &kind), -1);
  assert_int_equal(vsn::ChannelCameraId("OTHER", &kind), -1);
  assert_int_equal(kind, 0);
}

void test_parse_bad(void** state) {
  (void)state;
  const auto good = Encode(GoodMessage(1, 5));
  // Wrong fingerprint.
  auto d = good;
  d[0] ^= 0x5a;
  ExpectBad("VSN_BLOBS_1", d, BadReason::kStructure);
  // Truncated.
  d = good;
  d.resize(d.size() - 7);
  ExpectBad("VSN_BLOBS_1", d, BadReason::kStructure);
  d.resize(5);
  ExpectBad("VSN_BLOBS_1", d, BadReason::kStructure);
  ExpectBad("VSN_BLOBS_1", {}, BadReason::kStructure);
  // num_blobs (bytes 56..57) larger than the payload, and negative.
  d = good;
  d[56] = 0;
  d[57] = 40;
  ExpectBad("VSN_BLOBS_1", d, BadReason::kStructure);
  d[56] = 0xff;
  d[57] = 0xff;
  ExpectBad("VSN_BLOBS_1", d, BadReason::kStructure);
  // Trailing bytes.
  d = good;
  d.push_back(0);
  ExpectBad("VSN_BLOBS_1", d, BadReason::kStructure);
  // A status message on a blobs channel (a foreign type).
  vsn::edge_status_t st{};
  st.camera_id = 1;
  std::vector<uint8_t> sd(static_cast<size_t>(st.getEncodedSize()));
  st.encode(sd.data(), 0, static_cast<int>(sd.size()));
  ExpectBad("VSN_BLOBS_1", sd, BadReason::kStructure);
  // NaN and infinite coordinates, a centroid outside the image.
  auto m = GoodMessage(1, 5);
  m.blobs[1].u = std::nanf("");
  ExpectBad("VSN_BLOBS_1", Encode(m), BadReason::kCoordinates);
  m = GoodMessage(1, 5);
  m.blobs[0].v = INFINITY;
  ExpectBad("VSN_BLOBS_1", Encode(m), BadReason::kCoordinates);
  m = GoodMessage(1, 5);
  m.blobs[0].mxy = std::nanf("");
  ExpectBad("VSN_BLOBS_1", Encode(m), BadReason::kCoordinates);
  m = GoodMessage(1, 5);
  m.blobs[0].u = 640.0f;
  ExpectBad("VSN_BLOBS_1", Encode(m), BadReason::kCoordinates);
  m = GoodMessage(1, 5);
  m.blobs[0].v = -0.6f;
  ExpectBad("VSN_BLOBS_1", Encode(m), BadReason::kCoordinates);
  // Camera ids out of range (4 cameras given) and against the channel.
  m = GoodMessage(9, 5);
  ExpectBad("VSN_BLOBS_9", Encode(m), BadReason::kCameraId);
  m = GoodMessage(-3, 5);
  ExpectBad("VSN_BLOBS_3", Encode(m), BadReason::kCameraId);
  m = GoodMessage(1, 5);
  ExpectBad("VSN_BLOBS_2", Encode(m), BadReason::kChannel);
  ExpectBad("VSN_BLOBS_x", Encode(m), BadReason::kChannel);
  // Image size different from the camera file's.
  m = GoodMessage(1, 5);
  m.width = 1280;
  ExpectBad("VSN_BLOBS_1", Encode(m), BadReason::kImageSize);
  // Negative sequence, counter, area.
  m = GoodMessage(1, -5);
  ExpectBad("VSN_BLOBS_1", Encode(m), BadReason::kField);
  m = GoodMessage(1, 5);
  m.frames_dropped = -1;
  ExpectBad("VSN_BLOBS_1", Encode(m), BadReason::kField);
  m = GoodMessage(1, 5);
  m.blobs[0].area = -4;
  ExpectBad("VSN_BLOBS_1", Encode(m), BadReason::kField);
}

void test_random_bytes_never_crash(void** state) {
  (void)state;
  std::vector<Camera> cams(4, TestCamera());
  std::mt19937 rng(3);
  const auto good = Encode(GoodMessage(1, 5));
  int accepted = 0;
  for (int i = 0; i < 20000; ++i) {
    std::vector<uint8_t> d = good;
    const int flips = 1 + static_cast<int>(rng() % 4);
    for (int k = 0; k < flips; ++k) d[rng() % d.size()] = static_cast<uint8_t>(rng());
    if (rng() % 4 == 0) d.resize(rng() % (d.size() + 1));
    CameraFrame f;
    BadReason r;
    std::string why;
    if (vsn::ParseBlobList("VSN_BLOBS_1", d.data(), static_cast<int>(d.size()), 1, cams, &f, &r,
                           &why)) {
      ++accepted;
      for (const auto& uv : f.uv) assert_true(cams[1].InImage(uv));
    }
  }
  (void)accepted;
}

// ---- simulator logs -----------------------------------------------------------

struct SimLog {
  vsn::sim::Scene scene;
  vsn::sim::SimResult result;
  std::vector<Event> clean;  // the simulator's messages, per-camera sequence offsets added
};

void MakeSim(const std::string& spec, SimLog* s) {
  std::string error;
  if (!vsn::sim::PresetScene(spec, &s->scene, &error) ||
      !vsn::sim::Simulate(s->scene, &s->result, &error)) {
    std::fprintf(stderr, "sim: %s\n", error.c_str());
    fail();
  }
  const bool ok = vsn::sim::ForEachLcmEvent(
      s->scene, s->result,
      [&](const vsn::sim::LcmEvent& e) {
        Event ev{e.timestamp_us, e.channel, e.data};
        if (e.channel.rfind("VSN_BLOBS_", 0) == 0) {
          vsn::blob_list_t m;
          assert_int_equal(m.decode(e.data.data(), 0, static_cast<int>(e.data.size())),
                           static_cast<int>(e.data.size()));
          m.sequence += 1000 + 7919 * m.camera_id;  // drivers count from their own start
          ev.data = Encode(m);
        }
        s->clean.push_back(std::move(ev));
        return true;
      },
      &error);
  if (!ok) {
    std::fprintf(stderr, "sim: %s\n", error.c_str());
    fail();
  }
}

// Duplicates, out-of-order delays and bad messages on top of the clean stream.
std::vector<Event> Perturb(const std::vector<Event>& clean, unsigned seed, int* bad_added,
                           int* foreign_added) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0, 1);
  std::vector<Event> out;
  *bad_added = 0;
  *foreign_added = 0;
  for (const auto& e : clean) {
    Event x = e;
    if (uni(rng) < 0.03) x.t += 5000 + static_cast<int64_t>(25000 * uni(rng));  // out of order
    out.push_back(x);
    if (uni(rng) < 0.02) {
      Event d = x;
      d.t += 100 + static_cast<int64_t>(3000 * uni(rng));
      out.push_back(d);
    }
    if (uni(rng) < 0.01 && e.channel.rfind("VSN_BLOBS_", 0) == 0) {
      Event b = e;
      b.t += 50;
      switch (rng() % 6) {
        case 0:
          b.data[1] ^= 0xff;  // wrong fingerprint
          break;
        case 1:
          b.data.resize(b.data.size() / 2);  // truncated
          break;
        case 2:
          b.data[56] = 0x7f;  // counts larger than the payload
          break;
        case 3: {
          vsn::blob_list_t m;
          m.decode(e.data.data(), 0, static_cast<int>(e.data.size()));
          if (m.blobs.empty()) m.blobs.resize(1), m.num_blobs = 1;
          m.blobs[0].u = std::nanf("");
          b.data = Encode(m);
          break;
        }
        case 4: {
          vsn::blob_list_t m;
          m.decode(e.data.data(), 0, static_cast<int>(e.data.size()));
          m.camera_id = 99;  // out of range
          b.channel = "VSN_BLOBS_99";
          b.data = Encode(m);
          break;
        }
        default:
          b.channel = "SOMEONE_ELSES_CHANNEL";  // foreign: ignored, not bad
          --*bad_added;
          ++*foreign_added;
          break;
      }
      ++*bad_added;
      out.push_back(b);
    }
  }
  // lcm-logger writes in arrival order.
  std::stable_sort(out.begin(), out.end(),
                   [](const Event& a, const Event& b) { return a.t < b.t; });
  return out;
}

struct Recovery {
  int64_t complete = 0;        // truth camera-frames with the whole wand
  int64_t recovered = 0;       // ... found in the right frame with all their blobs
  int64_t identified = 0;      // ... and the wand identified there
  int64_t labelled = 0;        // labelled markers checked against the truth
  int64_t wrong = 0;           // labelled wrongly (or a spurious blob labelled)
  int64_t wrong_complete = 0;  // ... in camera-frames where the truth has the whole wand
};

using Key = std::tuple<int64_t, int, float, float>;  // frame, camera, u, v

Recovery Check(const SimLog& s, const vsn::Dataset& ds) {
  Recovery r;
  // Truth marker of every blob, by (frame, camera, u, v) as floats.
  std::map<Key, int> truth;
  std::map<std::pair<int64_t, int>, std::vector<int>> markers;  // (frame, camera) -> labels
  for (const auto& b : s.result.truth.blobs) {
    truth[Key(b.frame, b.camera, static_cast<float>(b.uv.x()), static_cast<float>(b.uv.y()))] =
        b.marker;
    markers[{b.frame, b.camera}].push_back(b.marker);
  }
  std::set<std::pair<int64_t, int>> overflow;
  for (const auto& o : s.result.truth.overflow_frames) overflow.insert({o.frame, o.camera});
  // Frame offset (dataset frame = truth frame - offset): vote over rows.
  std::map<std::tuple<int, float, float>, int64_t> frame_of;
  for (const auto& t : s.result.truth.blobs)
    frame_of[{t.camera, static_cast<float>(t.uv.x()), static_cast<float>(t.uv.y())}] = t.frame;
  std::map<int64_t, int> votes;
  for (size_t i = 0; i < ds.blobs.size() && i < 2000; ++i) {
    const auto& b = ds.blobs[i];
    auto it = frame_of.find({b.camera, static_cast<float>(b.uv.x()), static_cast<float>(b.uv.y())});
    if (it != frame_of.end()) ++votes[it->second - b.frame];
  }
  int64_t offset = 0;
  int best = -1;
  for (const auto& v : votes)
    if (v.second > best) best = v.second, offset = v.first;
  // Captured blobs per (truth frame, camera).
  std::map<std::pair<int64_t, int>, std::vector<Key>> got;
  for (const auto& b : ds.blobs)
    got[{b.frame + offset, b.camera}].push_back(Key(
        b.frame + offset, b.camera, static_cast<float>(b.uv.x()), static_cast<float>(b.uv.y())));
  vsn::WandIdOptions wopt;
  vsn::WandIdStats wstats;
  const vsn::WandObservations obs = vsn::IdentifyWand(ds, wopt, &wstats);
  std::set<std::pair<int64_t, int>> identified, mislabelled;
  for (const auto& o : obs.obs) {
    const int64_t f = o.frame + offset;
    identified.insert({f, o.camera});
    ++r.labelled;
    auto it =
        truth.find(Key(f, o.camera, static_cast<float>(o.uv.x()), static_cast<float>(o.uv.y())));
    if (it == truth.end() || it->second != o.marker) {
      if (r.wrong < 10)
        std::fprintf(stderr,
                     "wrong label: frame %lld camera %d marker %d at (%.2f, %.2f): truth %d\n",
                     static_cast<long long>(f), o.camera, o.marker, o.uv.x(), o.uv.y(),
                     it == truth.end() ? -99 : it->second);
      ++r.wrong;
      mislabelled.insert({f, o.camera});
    }
  }
  for (const auto& fc : markers) {
    const auto& labels = fc.second;
    if (overflow.count(fc.first)) continue;
    bool has[3] = {false, false, false};
    bool merged = false;
    for (int l : labels) {
      if (l >= 0 && l < 3) has[l] = true;
      if (l == -2) merged = true;
    }
    if (merged || !has[0] || !has[1] || (s.scene.wand.markers == 3 && !has[2])) continue;
    ++r.complete;
    // Every truth blob of the camera-frame must be in the captured frame.
    auto g = got.find(fc.first);
    if (g == got.end() || g->second.size() != labels.size()) continue;
    bool all = true;
    for (const auto& k : g->second) all = all && truth.count(k) > 0;
    if (!all) continue;
    ++r.recovered;
    if (identified.count(fc.first)) ++r.identified;
    if (mislabelled.count(fc.first)) ++r.wrong_complete;
  }
  std::fprintf(
      stderr,
      "complete wand camera-frames %lld, recovered %lld (%.3f %%), identified %lld "
      "(%.2f %%), labelled markers %lld, wrong %lld (in complete views %lld)\n",
      static_cast<long long>(r.complete), static_cast<long long>(r.recovered),
      100.0 * r.recovered / std::max<int64_t>(1, r.complete), static_cast<long long>(r.identified),
      100.0 * r.identified / std::max<int64_t>(1, r.complete), static_cast<long long>(r.labelled),
      static_cast<long long>(r.wrong), static_cast<long long>(r.wrong_complete));
  return r;
}

void test_sim_log_recovery(void** state) {
  (void)state;
  SimLog s;
  MakeSim(
      "ring:cameras=6,frames=2500,seed=11,clock_offset=0.5,jitter=0.0002,frame_drop=0.05,"
      "spurious=0.06,noise=0.1",
      &s);
  int bad = 0, foreign = 0;
  const auto events = Perturb(s.clean, 5, &bad, &foreign);
  const std::string dir = TempDir();
  const std::string log = dir + "/run.lcmlog";
  assert_true(WriteLog(log, events));

  vsn::Dataset ds;
  vsn::CaptureStats stats;
  std::string error;
  const std::vector<Camera> cams = s.result.dataset.cameras;
  const bool ok = vsn::DatasetFromLog(log, cams, s.scene.wand, &ds, &stats, &error);
  if (!ok) std::fprintf(stderr, "%s\n", error.c_str());
  assert_true(ok);
  std::fprintf(stderr, "%s\n", vsn::SummaryLine(stats).c_str());
  std::fprintf(stderr, "%s",
               vsn::RenderProgress(stats, vsn::Readiness{}, vsn::CaptureOptions{}).c_str());
  // Every bad message counted, none accepted; foreign channels ignored.
  assert_int_equal(stats.input.Bad(), bad);
  assert_true(stats.input.other_channels >= foreign);
  assert_int_equal(stats.input.messages, static_cast<int64_t>(events.size()));
  // Spurious fraction of the blobs, for the record.
  int64_t spurious = 0;
  for (const auto& b : s.result.truth.blobs) spurious += b.marker == -1;
  std::fprintf(stderr, "spurious blobs %.2f %% of %zu\n",
               100.0 * spurious / std::max<size_t>(1, s.result.truth.blobs.size()),
               s.result.truth.blobs.size());
  int64_t dups = 0;
  for (const auto& c : stats.cameras) dups += c.duplicates;
  assert_true(dups > 0);
  // Clock offsets recovered (relative to the reference camera).
  const int ref = stats.sync.reference_camera;
  for (size_t c = 0; c < cams.size(); ++c) {
    const double want =
        (s.scene.imperfections.clock_offset_s[c] - s.scene.imperfections.clock_offset_s[ref]) * 1e6;
    std::fprintf(stderr, "cam %zu clock offset %.1f us, truth %.1f us\n", c,
                 stats.cameras[c].clock_offset_us, want);
    assert_true(stats.cameras[c].clock_fit);
    assert_true(std::fabs(stats.cameras[c].clock_offset_us - want) < 50);
  }
  const Recovery r = Check(s, ds);
  assert_true(r.complete > 5000);
  assert_true(r.recovered >= 0.995 * r.complete);
  // No marker labelled wrongly where the camera sees the whole wand. A view
  // with one marker hidden and a reflection exactly where it would be is
  // indistinguishable in one camera (wand_id works per view); those are
  // printed above and must stay rare.
  assert_int_equal(r.wrong_complete, 0);
  assert_true(r.wrong * 5000 <= r.labelled);
  assert_true(r.labelled > 0);

  // The same log without perturbation gives every camera-frame back.
  vsn::Dataset ds2;
  vsn::CaptureStats stats2;
  assert_true(WriteLog(log, s.clean));
  assert_true(vsn::DatasetFromLog(log, cams, s.scene.wand, &ds2, &stats2, &error));
  assert_int_equal(ds2.blobs.size(), s.result.dataset.blobs.size());
  assert_int_equal(stats2.input.Bad(), 0);
  unlink(log.c_str());
  rmdir(dir.c_str());
}

void test_log_errors(void** state) {
  (void)state;
  std::vector<Camera> cams(2, TestCamera());
  vsn::Dataset ds;
  vsn::CaptureStats stats;
  std::string error;
  assert_false(
      vsn::DatasetFromLog("/nonexistent/x.lcmlog", cams, vsn::WandSpec{}, &ds, &stats, &error));
  assert_true(error.find("/nonexistent/x.lcmlog") != std::string::npos);
  // A log of garbage only: an error that says so, with the counts.
  const std::string dir = TempDir();
  const std::string log = dir + "/junk.lcmlog";
  std::vector<Event> junk;
  for (int i = 0; i < 50; ++i)
    junk.push_back({1000 + i, "VSN_BLOBS_0", std::vector<uint8_t>(i, 7)});
  assert_true(WriteLog(log, junk));
  error.clear();
  assert_false(vsn::DatasetFromLog(log, cams, vsn::WandSpec{}, &ds, &stats, &error));
  assert_true(error.find("no valid") != std::string::npos);
  assert_int_equal(stats.input.Bad(vsn::BadReason::kStructure), 50);
  // A file that is not an LCM log at all.
  assert_true(vsn::AtomicWriteFile(log, "this is not an lcm log\n", &error));
  assert_false(vsn::DatasetFromLog(log, cams, vsn::WandSpec{}, &ds, &stats, &error));
  unlink(log.c_str());
  rmdir(dir.c_str());
}

void test_keep_log_roundtrip(void** state) {
  (void)state;
  // Reading a log with keep_log_path records the same messages: the kept log
  // gives the same dataset.
  SimLog s;
  MakeSim("ring:cameras=3,frames=300,seed=4,frame_drop=0.05", &s);
  const std::string dir = TempDir();
  const std::string log = dir + "/a.lcmlog", kept = dir + "/b.lcmlog";
  assert_true(WriteLog(log, s.clean));
  const auto cams = s.result.dataset.cameras;
  vsn::CapturePipeline p1(cams, s.scene.wand, vsn::CaptureOptions{});
  vsn::CaptureRun run;
  run.url = vsn::LogUrl(log);
  run.live = false;
  run.keep_log_path = kept;
  std::string error;
  assert_true(vsn::RunCapture(run, cams, &p1, &error));
  assert_true(vsn::FileExists(kept));
  assert_false(vsn::FileExists(kept + ".partial"));
  vsn::Dataset d1, d2;
  p1.BuildDataset(&d1);
  vsn::CaptureStats st;
  assert_true(vsn::DatasetFromLog(kept, cams, s.scene.wand, &d2, &st, &error));
  assert_int_equal(d1.blobs.size(), d2.blobs.size());
  assert_int_equal(d1.blobs.size(), s.result.dataset.blobs.size());
  for (size_t i = 0; i < d1.blobs.size(); ++i) {
    assert_int_equal(d1.blobs[i].frame, d2.blobs[i].frame);
    assert_true(d1.blobs[i].uv == d2.blobs[i].uv);
  }
  // Progress display: some wand frames, grid and pair table present.
  const std::string text = vsn::RenderProgress(p1.stats(), p1.Assess(), vsn::CaptureOptions{});
  assert_true(text.find("common wand frames per pair") != std::string::npos);
  assert_true(p1.stats().wand_frames > 0);
  // Duration in log time stops early.
  vsn::CapturePipeline p2(cams, s.scene.wand, vsn::CaptureOptions{});
  run.keep_log_path.clear();
  run.duration_s = 1.0;  // of 3 s
  assert_true(vsn::RunCapture(run, cams, &p2, &error));
  std::fprintf(stderr, "1 s of log: %lld frames\n", static_cast<long long>(p2.stats().sync.frames));
  assert_true(p2.stats().sync.frames > 80 && p2.stats().sync.frames < 120);
  unlink(log.c_str());
  unlink(kept.c_str());
  rmdir(dir.c_str());
}

// The paper's 8-camera scene as the simulator's own log writer sends it,
// with its transport faults (duplicates, messages arriving after the next
// trigger's), 5 % dropped frames, board clock offsets up to +-0.3 s.
void test_paper8_sim_log_with_transport_faults(void** state) {
  (void)state;
  vsn::sim::Scene scene;
  vsn::sim::SimResult res;
  std::string error;
  assert_true(
      vsn::sim::PresetScene("paper8:frames=2000,seed=7,frame_drop=0.05,duplicate=0.02,"
                            "reorder=0.03,clock_offset=0.3,jitter=0.0002,spurious=0.06",
                            &scene, &error));
  assert_true(vsn::sim::Simulate(scene, &res, &error));
  const std::string dir = TempDir();
  const std::string log = dir + "/paper8.lcmlog";
  assert_true(vsn::sim::WriteLcmLog(log, scene, res, &error));
  vsn::Dataset ds;
  vsn::CaptureStats stats;
  assert_true(vsn::DatasetFromLog(log, res.dataset.cameras, scene.wand, &ds, &stats, &error));
  std::fprintf(stderr, "paper8: %s\n", vsn::SummaryLine(stats).c_str());
  assert_int_equal(stats.input.Bad(), 0);
  int64_t dups = 0, late = 0;
  for (const auto& c : stats.cameras) dups += c.duplicates, late += c.late;
  assert_true(dups > 0);
  assert_int_equal(late, 0);
  SimLog s;
  s.scene = scene;
  s.result = std::move(res);
  const Recovery r = Check(s, ds);
  assert_true(r.complete > 3000);
  assert_true(r.recovered >= 0.995 * r.complete);
  assert_int_equal(r.wrong_complete, 0);
  assert_true(r.wrong * 5000 <= r.labelled);
  unlink(log.c_str());
  rmdir(dir.c_str());
}

// Triangle mode: the simulator's floor-triangle capture, encoded as the
// edges would send it (every camera, every frame), goes to triangle_blobs.
void test_triangle_capture(void** state) {
  (void)state;
  SimLog s;
  MakeSim("ring:cameras=4,frames=10,seed=2,triangle=1", &s);
  s.scene.triangle_frames = 20;
  std::string error;
  assert_true(vsn::sim::Simulate(s.scene, &s.result, &error));
  const auto& tb = s.result.dataset.triangle_blobs;
  assert_true(!tb.empty());
  std::vector<Event> events;
  size_t i = 0;
  for (int64_t f = 0; f < s.scene.triangle_frames; ++f) {
    for (int c = 0; c < static_cast<int>(s.scene.cameras.size()); ++c) {
      const vsn::sim::FrameTiming t = vsn::sim::TimingOf(s.scene, c, f);
      vsn::blob_list_t m = GoodMessage(c, t.sequence);
      m.t_realtime_us = t.t_realtime_us;
      m.width = static_cast<int16_t>(s.scene.cameras[c].camera.width);
      m.height = static_cast<int16_t>(s.scene.cameras[c].camera.height);
      m.blobs.clear();
      while (i < tb.size() && tb[i].frame == f && tb[i].camera == c) {
        vsn::blob_t b = GoodMessage(c, 0).blobs[0];
        b.u = static_cast<float>(tb[i].uv.x());
        b.v = static_cast<float>(tb[i].uv.y());
        m.blobs.push_back(b);
        ++i;
      }
      m.num_blobs = static_cast<int16_t>(m.blobs.size());
      events.push_back({t.t_receive_us, "VSN_BLOBS_" + std::to_string(c), Encode(m)});
    }
  }
  assert_int_equal(i, tb.size());
  std::stable_sort(events.begin(), events.end(),
                   [](const Event& a, const Event& b) { return a.t < b.t; });
  const std::string dir = TempDir();
  const std::string log = dir + "/tri.lcmlog";
  assert_true(WriteLog(log, events));
  vsn::CaptureOptions opt;
  opt.triangle = true;
  opt.triangle_spec = s.scene.triangle;
  vsn::Dataset ds;
  vsn::CaptureStats stats;
  assert_true(
      vsn::DatasetFromLog(log, s.result.dataset.cameras, s.scene.wand, opt, &ds, &stats, &error));
  assert_true(ds.has_triangle);
  assert_true(ds.blobs.empty());
  assert_int_equal(ds.triangle_blobs.size(), tb.size());
  for (size_t k = 0; k < tb.size(); ++k) {
    assert_int_equal(ds.triangle_blobs[k].frame, tb[k].frame - tb[0].frame);
    assert_int_equal(ds.triangle_blobs[k].camera, tb[k].camera);
  }
  // The triangle is identified in the cameras that see it.
  int64_t seen = 0;
  for (const auto& p : stats.progress) seen += p.wand_frames;
  std::fprintf(stderr, "triangle identified in %lld camera-frames\n", static_cast<long long>(seen));
  assert_true(seen > 0);
  // The CLI's triangle mode adds triangle.csv/.yaml to an existing wand
  // dataset and keeps its blobs.csv (when the test runner gives VSN_BIN).
  const char* bin = std::getenv("VSN_BIN");
  if (bin) {
    vsn::Dataset wand_ds = s.result.dataset;
    wand_ds.has_triangle = false;
    wand_ds.triangle_blobs.clear();
    const std::string out = dir + "/ds";
    assert_true(vsn::WriteDataset(out, wand_ds, &error));
    assert_true(vsn::WriteTriangleFile(dir + "/tri.yaml", s.scene.triangle, &error));
    const std::string cmd = std::string(bin) + "/vsncal capture --cameras " + out + " --triangle " +
                            dir + "/tri.yaml --log " + log + " -o " + out + " --quiet > " + dir +
                            "/cli.out 2>&1";
    const int rc = std::system(cmd.c_str());
    std::string text;
    vsn::ReadWholeFile(dir + "/cli.out", &text, &error);
    std::fprintf(stderr, "%s", text.c_str());
    assert_int_equal(rc, 0);
    vsn::Dataset back;
    assert_true(vsn::ReadDataset(out, &back, &error));
    assert_true(back.has_triangle);
    assert_int_equal(back.triangle_blobs.size(), tb.size());
    assert_int_equal(back.blobs.size(), wand_ds.blobs.size());
    std::system(("rm -rf '" + out + "' '" + dir + "/tri.yaml' '" + dir + "/cli.out'").c_str());
  }
  unlink(log.c_str());
  rmdir(dir.c_str());
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_parse_good),
      cmocka_unit_test(test_parse_bad),
      cmocka_unit_test(test_random_bytes_never_crash),
      cmocka_unit_test(test_log_errors),
      cmocka_unit_test(test_keep_log_roundtrip),
      cmocka_unit_test(test_sim_log_recovery),
      cmocka_unit_test(test_paper8_sim_log_with_transport_faults),
      cmocka_unit_test(test_triangle_capture),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
