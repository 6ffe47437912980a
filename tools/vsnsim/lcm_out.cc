// The messages the edges would publish for a simulated capture: an
// lcm-logger log file, or live publishing to an LCM URL.
#include <lcm/lcm.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <thread>

#include "host/lib/io/event_log.h"
#include "host/lib/util/io_util.h"
#include "tools/vsnsim/rng.h"
#include "tools/vsnsim/sim.h"
#include "vsn/blob_list_t.hpp"
#include "vsn/edge_status_t.hpp"
#include "proto/vsn_channels.h"

namespace vsn {
namespace sim {

namespace {

// Synthetic blob statistics from the apparent marker radius (a uniformly
// lit disc: area pi r^2, second moments r^2 / 4).
constexpr int kThresholdDn = 40;
constexpr int kPeakDn = 200;

vsn::blob_t MakeBlob(const Truth::LabelledBlob& b) {
  vsn::blob_t o;
  const double r = std::max(b.radius_px, 0.7);
  o.u = static_cast<float>(b.uv.x());
  o.v = static_cast<float>(b.uv.y());
  o.area = std::max(1, static_cast<int>(std::lround(M_PI * r * r)));
  o.intensity = static_cast<float>(o.area * (kPeakDn - kThresholdDn) * 0.6);
  o.peak = kPeakDn;
  o.mxx = static_cast<float>(r * r / 4);
  o.mxy = 0.0f;
  o.myy = static_cast<float>(r * r / 4);
  return o;
}

template <typename Msg>
bool Encode(const Msg& msg, std::vector<uint8_t>* out) {
  const int n = msg.getEncodedSize();
  out->resize(static_cast<size_t>(n));
  return msg.encode(out->data(), 0, n) == n;
}

}  // namespace

bool ForEachLcmEvent(const Scene& scene, const SimResult& result,
                     const std::function<bool(const LcmEvent&)>& fn, std::string* error) {
  const int M = static_cast<int>(scene.cameras.size());
  const auto& blobs = result.truth.blobs;
  std::vector<Truth::CameraFrame> overflow = result.truth.overflow_frames;
  std::sort(overflow.begin(), overflow.end(), [](const auto& a, const auto& b) {
    return a.frame != b.frame ? a.frame < b.frame : a.camera < b.camera;
  });
  const int64_t status_every = std::max<int64_t>(1, std::llround(scene.fps));
  std::vector<int64_t> pending_drops(M, 0), total_drops(M, 0), frames_done(M, 0);
  std::vector<std::string> blob_channel(M), status_channel(M);
  for (int c = 0; c < M; ++c) {
    blob_channel[c] = VSN_CHANNEL_BLOBS_PREFIX + std::to_string(c);
    status_channel[c] = VSN_CHANNEL_STATUS_PREFIX + std::to_string(c);
  }
  std::vector<LcmEvent> events, late;  // late: delayed into the next trigger's batch
  const Imperfections& imp = scene.imperfections;
  const int64_t period_us = std::llround(1e6 / scene.fps);
  size_t bi = 0, oi = 0;
  vsn::blob_list_t msg;
  for (int64_t f = 0; f < scene.num_frames; ++f) {
    events.clear();
    for (LcmEvent& e : late) events.push_back(std::move(e));
    late.clear();
    for (int c = 0; c < M; ++c) {
      const FrameTiming t = TimingOf(scene, c, f);
      const Camera& cam = scene.cameras[c].camera;
      if (t.dropped) {
        ++pending_drops[c];
        ++total_drops[c];
      } else {
        msg.camera_id = static_cast<int16_t>(c);
        msg.sequence = t.sequence;
        msg.t_mono_us = t.t_mono_us;
        msg.t_realtime_us = t.t_realtime_us;
        msg.exposure_us = 500;
        msg.gain = 1.0f;
        msg.width = static_cast<int16_t>(cam.width);
        msg.height = static_cast<int16_t>(cam.height);
        msg.threshold = kThresholdDn;
        msg.flags = 0;
        msg.frames_dropped = static_cast<int32_t>(pending_drops[c]);
        if (pending_drops[c] > 0) msg.flags |= vsn::blob_list_t::FLAG_FRAMES_DROPPED;
        pending_drops[c] = 0;
        while (oi < overflow.size() &&
               (overflow[oi].frame < f || (overflow[oi].frame == f && overflow[oi].camera < c)))
          ++oi;
        if (oi < overflow.size() && overflow[oi].frame == f && overflow[oi].camera == c)
          msg.flags |= vsn::blob_list_t::FLAG_BLOB_OVERFLOW;
        msg.blobs.clear();
        while (bi < blobs.size() &&
               (blobs[bi].frame < f || (blobs[bi].frame == f && blobs[bi].camera < c)))
          ++bi;
        while (bi < blobs.size() && blobs[bi].frame == f && blobs[bi].camera == c &&
               static_cast<int>(msg.blobs.size()) < vsn::blob_list_t::MAX_BLOBS)
          msg.blobs.push_back(MakeBlob(blobs[bi++]));
        msg.num_blobs = static_cast<int16_t>(msg.blobs.size());
        LcmEvent e;
        e.timestamp_us = t.t_receive_us;
        e.channel = blob_channel[c];
        if (!Encode(msg, &e.data)) {
          if (error) *error = "cannot encode vsn.blob_list_t";
          return false;
        }
        // Transport faults: a delay past the next trigger's messages (out of
        // order in the log) and/or a duplicate shortly after.
        bool delay = false, dup = false;
        if (imp.duplicate_rate > 0 || imp.reorder_rate > 0) {
          Rng net(Hash(scene.seed, kStreamNet, static_cast<uint64_t>(f), static_cast<uint64_t>(c)));
          dup = net.Uniform() < imp.duplicate_rate;
          delay = net.Uniform() < imp.reorder_rate;
        }
        if (delay) e.timestamp_us += period_us + period_us * 3 / 10;
        std::vector<LcmEvent>& dest = delay ? late : events;
        if (dup) {
          LcmEvent d = e;
          d.timestamp_us += period_us / 20 + 1;
          dest.push_back(std::move(d));
        }
        dest.push_back(std::move(e));
        ++frames_done[c];
      }
      if ((f + 1) % status_every == 0) {
        vsn::edge_status_t st{};  // every field, the config ones too (0 = none handled)
        st.camera_id = static_cast<int16_t>(c);
        st.t_realtime_us = t.t_realtime_us + 50;
        st.state = vsn::edge_status_t::STATE_STREAMING;
        st.fps = static_cast<float>(scene.fps * (1.0 - scene.imperfections.frame_drop_rate));
        st.frames = frames_done[c];
        st.frames_dropped = total_drops[c];
        st.errors = 0;
        st.reconnects = 0;
        st.source = "vsnsim:" + scene.name;
        st.pixel_format = "GREY";
        st.width = static_cast<int16_t>(cam.width);
        st.height = static_cast<int16_t>(cam.height);
        st.threshold = kThresholdDn;
        st.min_area = 1;
        st.max_area = 10000;
        st.max_elongation = 3.0f;
        st.max_blobs = static_cast<int16_t>(scene.max_blobs);
        st.exposure_us = 500;
        st.gain = 1.0f;
        st.frame_rate = static_cast<float>(scene.fps);
        st.version = "vsnsim";
        st.message = "";
        LcmEvent e;
        e.timestamp_us = t.t_receive_us + 50;
        e.channel = status_channel[c];
        if (!Encode(st, &e.data)) {
          if (error) *error = "cannot encode vsn.edge_status_t";
          return false;
        }
        events.push_back(std::move(e));
      }
    }
    std::stable_sort(events.begin(), events.end(), [](const LcmEvent& a, const LcmEvent& b) {
      return a.timestamp_us < b.timestamp_us;
    });
    for (const LcmEvent& e : events)
      if (!fn(e)) return true;
  }
  std::stable_sort(late.begin(), late.end(), [](const LcmEvent& a, const LcmEvent& b) {
    return a.timestamp_us < b.timestamp_us;
  });
  for (const LcmEvent& e : late)
    if (!fn(e)) return true;
  return true;
}

bool WriteLcmLog(const std::string& path, const Scene& scene, const SimResult& result,
                 std::string* error) {
  // Through the one atomic writer: a fresh temporary (never a planted
  // symlink), every write and the final flush checked, renamed when whole.
  AtomicFile log;
  if (!log.Open(path, error)) return false;
  int64_t n = 0;
  bool write_failed = false;
  const bool ok = ForEachLcmEvent(
      scene, result,
      [&](const LcmEvent& e) {
        if (!WriteLogEvent(log.file(), n++, e.timestamp_us, e.channel, e.data.data(),
                           static_cast<int32_t>(e.data.size()))) {
          write_failed = true;
          return false;
        }
        return true;
      },
      error);
  if (!ok || write_failed) {
    if (write_failed && error) *error = path + ": write failed: " + std::strerror(errno);
    log.Discard();
    return false;
  }
  return log.Commit(error);
}

bool PublishLive(const std::string& url, const Scene& scene, const SimResult& result, double rate,
                 std::string* error) {
  lcm_t* lcm = lcm_create(url.c_str());
  if (!lcm) {
    if (error) *error = "cannot create LCM for URL '" + url + "'";
    return false;
  }
  const auto start = std::chrono::steady_clock::now();
  bool publish_failed = false;
  // An event of trigger time t (s) goes out at start + t * fps / rate.
  const double scale = rate > 0 ? scene.fps / rate : 0.0;
  const bool ok = ForEachLcmEvent(
      scene, result,
      [&](const LcmEvent& e) {
        if (scale > 0) {
          const double t = static_cast<double>(e.timestamp_us - scene.epoch_us) * 1e-6 * scale;
          std::this_thread::sleep_until(
              start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                          std::chrono::duration<double>(t)));
        }
        if (lcm_publish(lcm, e.channel.c_str(), e.data.data(),
                        static_cast<unsigned int>(e.data.size())) < 0) {
          publish_failed = true;
          return false;
        }
        return true;
      },
      error);
  lcm_destroy(lcm);
  if (publish_failed) {
    if (error) *error = "lcm_publish failed on " + url;
    return false;
  }
  return ok;
}

}  // namespace sim
}  // namespace vsn
