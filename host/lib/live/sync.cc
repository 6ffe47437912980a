#include "host/lib/live/sync.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "host/lib/util/statistics.h"

namespace vsn {

namespace {

constexpr size_t kRecentMax = 512;           // (k, recv) pairs kept for anchoring
constexpr size_t kDeliveredRing = 4096;      // per camera: triggers delivered recently (power of 2)
constexpr int64_t kRecentStaleUs = 2000000;  // older than this: extrapolate from h_ instead

}  // namespace

int SyncedFrame::NumPresent() const {
  int n = 0;
  for (uint8_t p : present) n += p ? 1 : 0;
  return n;
}

void FrameSync::ClockFit::Add(int64_t k, int64_t t) {
  if (!has_origin) {
    has_origin = true;
    k0 = k;
    t0 = t;
  }
  const double x = static_cast<double>(k - k0), y = static_cast<double>(t - t0);
  n += 1;
  sk += x;
  st += y;
  skk += x * x;
  skt += x * y;
}

bool FrameSync::ClockFit::Line(double* a_at_k0, double* slope) const {
  const double den = n * skk - sk * sk;
  if (n < 2 || den <= 0) return false;
  *slope = (n * skt - sk * st) / den;
  *a_at_k0 = (st - *slope * sk) / n;
  return true;
}

FrameSync::FrameSync(const SyncOptions& options) : opt_(options) {
  cams_.resize(static_cast<size_t>(std::max(0, opt_.num_cameras)));
  T_ = opt_.frame_period_us;
  stats_.frame_period_us = T_;
}

// T from the board clock: median of Δt/Δseq over consecutive sequence numbers.
void FrameSync::EstimatePeriod(const std::vector<Msg>& msgs) {
  std::vector<const Msg*> s;
  for (const auto& m : msgs) s.push_back(&m);
  std::sort(s.begin(), s.end(), [](const Msg* a, const Msg* b) { return a->seq < b->seq; });
  std::vector<double> ratios;
  for (size_t i = 1; i < s.size(); ++i) {
    const int64_t ds = s[i]->seq - s[i - 1]->seq;
    const int64_t dt = s[i]->t_rt - s[i - 1]->t_rt;
    if (ds >= 1 && ds <= 10 && dt > 0) ratios.push_back(static_cast<double>(dt) / ds);
  }
  if (ratios.size() < 2) return;
  double T = MedianAveraged(ratios);
  if (T < 100.0 || T > 10.0e6) return;  // 0.1 Hz .. 10 kHz
  // Refine: least squares of t against seq over the messages near the line.
  std::vector<double> a;
  for (const Msg* m : s)
    a.push_back(static_cast<double>(m->t_rt - s[0]->t_rt) - (m->seq - s[0]->seq) * T);
  const double a_med = MedianAveraged(a);
  ClockFit fit;
  for (size_t i = 0; i < s.size(); ++i)
    if (std::fabs(a[i] - a_med) < opt_.tolerance * T) fit.Add(s[i]->seq, s[i]->t_rt);
  double a0 = 0, slope = 0;
  if (fit.Line(&a0, &slope) && std::fabs(slope / T - 1) < 0.1) T = slope;
  T_ = T;
  stats_.frame_period_us = T;
}

bool FrameSync::Anchor(int c, bool force) {
  Cam& cam = cams_[c];
  auto& buf = cam.anchor_buf;
  if (buf.empty()) return false;
  if (!force && static_cast<int>(buf.size()) < opt_.anchor_messages) return false;
  if (T_ <= 0) EstimatePeriod(buf);
  if (T_ <= 0) {
    if (force || static_cast<int>(buf.size()) >= 4 * opt_.anchor_messages) {
      // Cannot tell the frame rate (all one sequence number?): give up on these.
      cam.state.inconsistent += static_cast<int64_t>(buf.size());
      buf.clear();
    }
    return false;
  }
  const int64_t buf_recv = AnchorTime(buf.back());
  // h: host receive time of trigger 0, from the cameras already anchored.
  bool have_h = false;
  if (!recent_.empty() && buf_recv - recent_.back().second < kRecentStaleUs) {
    // The latest entries only: an error in T then hardly matters.
    std::vector<double> hs;
    const size_t n = std::min<size_t>(recent_.size(), 96);
    for (size_t i = recent_.size() - n; i < recent_.size(); ++i)
      hs.push_back(static_cast<double>(recent_[i].second) - recent_[i].first * T_);
    h_ = MedianAveraged(hs);
    have_h = true;
  } else if (has_h_) {
    have_h = true;  // extrapolate over the silence
  }
  if (!have_h) {
    // The first camera defines trigger 0 at its earliest buffered sequence.
    int64_t seq_min = buf[0].seq;
    for (const auto& m : buf) seq_min = std::min(seq_min, m.seq);
    std::vector<double> hs;
    for (const auto& m : buf)
      hs.push_back(static_cast<double>(AnchorTime(m)) - (m.seq - seq_min) * T_);
    h_ = MedianAveraged(hs);
    has_h_ = true;
    stats_.reference_camera = c;
  }
  // Sequence numbers and clocks relative to the buffer's first message, in
  // integers: a sequence near INT64_MAX is not exact in a double (nor is
  // seq * T), and would make every message look inconsistent.
  const int64_t seq_base = buf[0].seq, t_base = buf[0].t_rt;
  std::vector<double> x;
  for (const auto& m : buf)
    x.push_back(static_cast<double>(m.seq - seq_base) - (AnchorTime(m) - h_) / T_);
  const double x_med = MedianAveraged(x);
  const int64_t x_int = static_cast<int64_t>(std::llround(x_med));
  int64_t seq0 = 0;
  if (!std::isfinite(x_med) || std::fabs(x_med) > 4.0e18 ||
      __builtin_add_overflow(seq_base, x_int, &seq0)) {
    cam.state.inconsistent += static_cast<int64_t>(buf.size());
    buf.clear();
    return false;
  }
  cam.state.seq0 = seq0;
  cam.state.anchor_residual = x_med - static_cast<double>(x_int);
  // The board-clock line through the buffer; drop messages off it.
  auto clock_residual = [&](const Msg& m) {
    return static_cast<double>(m.t_rt - t_base) - static_cast<double>(m.seq - seq_base) * T_;
  };
  std::vector<double> a;
  for (const auto& m : buf) a.push_back(clock_residual(m));
  const double a_med = MedianAveraged(a);
  std::vector<Msg> msgs = std::move(buf);
  buf.clear();
  bool have_last = false;
  for (auto& m : msgs) {
    if (std::fabs(clock_residual(m) - a_med) > opt_.tolerance * T_) {
      ++cam.state.inconsistent;
      continue;
    }
    if (!have_last || m.seq > cam.last_seq) {
      cam.last_seq = m.seq;
      cam.last_t = m.t_rt;
      have_last = true;
    }
    const int64_t k = m.seq - cam.state.seq0;
    Place(c, std::move(m), k);
  }
  cam.state.anchored = have_last;
  return have_last;
}

void FrameSync::Place(int c, Msg&& m, int64_t k) {
  Cam& cam = cams_[c];
  const size_t slot = static_cast<size_t>(k & (kDeliveredRing - 1));
  if (k <= emitted_upto_) {
    // Handed out already: with this camera in it (a duplicate) or without (late).
    if (cam.delivered.size() == kDeliveredRing && cam.delivered[slot] == k)
      ++cam.state.duplicates;
    else
      ++cam.state.late;
    return;
  }
  auto it = pending_.find(k);
  if (it == pending_.end()) {
    Pending p;
    p.first_recv = m.recv;
    p.frame.trigger = k;
    p.frame.present.assign(cams_.size(), 0);
    p.frame.uv.resize(cams_.size());
    it = pending_.emplace(k, std::move(p)).first;
    stats_.held_max = std::max<int64_t>(stats_.held_max, static_cast<int64_t>(pending_.size()));
  }
  SyncedFrame& f = it->second.frame;
  if (f.present[c]) {
    ++cam.state.duplicates;
    return;
  }
  f.present[c] = 1;
  f.uv[c] = std::move(m.uv);
  if (cam.delivered.empty()) cam.delivered.assign(kDeliveredRing, INT64_MIN);
  cam.delivered[slot] = k;
  CameraSyncState& s = cam.state;
  if (s.messages == 0) {
    s.first_trigger = s.last_trigger = k;
  } else {
    s.first_trigger = std::min(s.first_trigger, k);
    s.last_trigger = std::max(s.last_trigger, k);
  }
  ++s.messages;
  cam.fit.Add(k, m.t_rt);
  // The reference board's clock line refines T as the capture goes on (an
  // error in T grows with the trigger distance when a camera is anchored).
  if (c == stats_.reference_camera && opt_.frame_period_us <= 0 && s.messages % 64 == 0) {
    double a0 = 0, slope = 0;
    if (cam.fit.Line(&a0, &slope) && std::fabs(slope / T_ - 1) < 0.01) {
      T_ = slope;
      stats_.frame_period_us = slope;
    }
  }
  recent_.emplace_back(k, AnchorTime(m));
  if (recent_.size() > kRecentMax) recent_.pop_front();
}

bool FrameSync::WaitingFor(const SyncedFrame& f, int64_t now_us) const {
  for (size_t c = 0; c < cams_.size(); ++c) {
    if (f.present[c]) continue;
    const Cam& cam = cams_[c];
    if (now_us - cam.state.last_recv_us > opt_.stale_us) continue;     // stopped or not started
    if (!cam.anchor_buf.empty() || !cam.suspect.empty()) return true;  // being (re)anchored
    if (cam.state.anchored && cam.state.messages > 0 && f.trigger >= cam.state.first_trigger)
      return true;
  }
  return false;
}

void FrameSync::Emit(int64_t now_us, bool all, std::vector<SyncedFrame>* out) {
  while (!pending_.empty()) {
    auto it = pending_.begin();
    const bool over = static_cast<int>(pending_.size()) > opt_.max_pending_frames;
    const bool ready = all || now_us - it->second.first_recv >= opt_.window_us ||
                       !WaitingFor(it->second.frame, now_us);
    if (!ready && !over) break;
    if (!ready) ++stats_.forced_flushes;
    emitted_upto_ = it->first;
    ++stats_.frames;
    if (it->second.frame.NumPresent() == static_cast<int>(cams_.size())) ++stats_.complete_frames;
    out->push_back(std::move(it->second.frame));
    pending_.erase(it);
  }
}

void FrameSync::Add(const CameraFrame& frame, std::vector<SyncedFrame>* out) {
  const int c = frame.camera;
  if (c < 0 || c >= static_cast<int>(cams_.size())) return;  // validated upstream
  now_us_ = std::max(now_us_, frame.recv_us);
  Cam& cam = cams_[c];
  cam.state.last_recv_us = std::max(cam.state.last_recv_us, frame.recv_us);
  Msg m{frame.sequence, frame.t_realtime_us, frame.recv_us, frame.frames_dropped, frame.uv};
  if (!cam.state.anchored) {
    cam.anchor_buf.push_back(std::move(m));
    Anchor(c, false);
  } else {
    const double dseq = static_cast<double>(m.seq - cam.last_seq);
    const double dt = static_cast<double>(m.t_rt - cam.last_t) / T_;
    if (std::fabs(dseq - dt) <= opt_.tolerance) {
      cam.state.inconsistent += static_cast<int64_t>(cam.suspect.size());
      cam.suspect.clear();
      if (m.seq > cam.last_seq) {
        cam.last_seq = m.seq;
        cam.last_t = m.t_rt;
      }
      const int64_t k = m.seq - cam.state.seq0;
      Place(c, std::move(m), k);
    } else {
      cam.suspect.push_back(std::move(m));
      if (static_cast<int>(cam.suspect.size()) >= opt_.reanchor_after) {
        // Sequence reset, clock jump or restart: anchor the camera again.
        cam.state.anchored = false;
        ++cam.state.reanchors;
        cam.anchor_buf = std::move(cam.suspect);
        cam.suspect.clear();
        Anchor(c, false);
      }
    }
  }
  Emit(now_us_, false, out);
}

void FrameSync::Advance(int64_t now_us, std::vector<SyncedFrame>* out) {
  now_us_ = std::max(now_us_, now_us);
  // A camera that fell silent while being anchored: anchor it with what it sent.
  for (size_t c = 0; c < cams_.size(); ++c) {
    if (!cams_[c].anchor_buf.empty() && now_us_ - cams_[c].state.last_recv_us > opt_.stale_us / 4)
      Anchor(static_cast<int>(c), true);
  }
  Emit(now_us_, false, out);
}

void FrameSync::Flush(std::vector<SyncedFrame>* out) {
  for (size_t c = 0; c < cams_.size(); ++c) {
    Cam& cam = cams_[c];
    if (!cam.anchor_buf.empty()) Anchor(static_cast<int>(c), true);
    cam.state.inconsistent += static_cast<int64_t>(cam.suspect.size());
    cam.suspect.clear();
  }
  Emit(now_us_, true, out);
}

std::vector<CameraSyncState> FrameSync::Cameras() const {
  std::vector<CameraSyncState> out;
  out.reserve(cams_.size());
  const int ref = stats_.reference_camera;
  double ref_a = 0, ref_b = 0;
  bool ref_ok = ref >= 0 && cams_[ref].fit.Line(&ref_a, &ref_b);
  const int64_t k_ref =
      ref_ok ? (cams_[ref].state.first_trigger + cams_[ref].state.last_trigger) / 2 : 0;
  for (const auto& cam : cams_) {
    CameraSyncState s = cam.state;
    if (s.messages > 0)
      s.dropped = std::max<int64_t>(0, s.last_trigger - s.first_trigger + 1 - s.messages);
    double a = 0, b = 0;
    if (ref_ok && cam.fit.Line(&a, &b)) {
      // Both boards' clocks at trigger k_ref, minus each other.
      const double t_c =
          static_cast<double>(cam.fit.t0) + a + b * static_cast<double>(k_ref - cam.fit.k0);
      const double t_r = static_cast<double>(cams_[ref].fit.t0) + ref_a +
                         ref_b * static_cast<double>(k_ref - cams_[ref].fit.k0);
      s.clock_offset_us = t_c - t_r;
      s.drift_ppm = (b / ref_b - 1.0) * 1e6;
      s.clock_fit = true;
    }
    out.push_back(s);
  }
  return out;
}

}  // namespace vsn
