// Grouping of free-running cameras' frames by common time; see time_sync.h.
#include "host/lib/track/time_sync.h"

#include <algorithm>
#include <cmath>

#include "host/lib/util/statistics.h"

namespace vsn {

TimeSync::TimeSync(const TimeSyncOptions& options)
    : opt_(options),
      P_(options.frame_period_us > 0 ? options.frame_period_us : 0.0),
      last_recv_(std::max(0, options.num_cameras), 0),
      last_slot_(std::max(0, options.num_cameras), INT64_MIN) {
  opt_.clocks.resize(last_recv_.size());
  stats_.frame_period_us = P_;
}

double TimeSync::CommonTimeUs(int camera, int64_t t_realtime_us) const {
  const CameraClock& k = opt_.clocks[camera];
  const double t = static_cast<double>(t_realtime_us) + k.offset_s * 1e6;
  return t + k.rate * (t - t0_us_);
}

void TimeSync::Add(const CameraFrame& frame, std::vector<TimedFrame>* out) {
  const int M = static_cast<int>(last_recv_.size());
  if (frame.camera < 0 || frame.camera >= M) return;
  if (!has_origin_) {
    has_origin_ = true;
    t0_us_ = static_cast<double>(frame.t_realtime_us) + opt_.clocks[frame.camera].offset_s * 1e6;
  }
  if (P_ <= 0) {
    held_.push_back(frame);
    // Bounded while no camera's sequence and clock advance together.
    if (static_cast<int>(held_.size()) > opt_.max_pending_slots) held_.erase(held_.begin());
    // The period: the median board-clock step per frame of the first camera
    // with enough messages.
    std::vector<double> steps;
    const CameraFrame* prev = nullptr;
    for (const CameraFrame& f : held_) {
      if (f.camera != frame.camera) continue;
      if (prev && f.sequence > prev->sequence && f.t_realtime_us > prev->t_realtime_us)
        steps.push_back(static_cast<double>(f.t_realtime_us - prev->t_realtime_us) /
                        static_cast<double>(f.sequence - prev->sequence));
      prev = &f;
    }
    if (static_cast<int>(steps.size()) + 1 < opt_.period_messages) return;
    AdoptPeriod(steps);
    Emit(frame.recv_us, false, out);
    return;
  }
  Place(frame);
  Emit(frame.recv_us, false, out);
}

void TimeSync::Place(const CameraFrame& frame) {
  const int c = frame.camera;
  const double tc = CommonTimeUs(c, frame.t_realtime_us);
  if (stats_.messages == 0 && pending_.empty() && emitted_upto_ == INT64_MIN) origin_us_ = tc;
  const int64_t k = std::llround((tc - origin_us_) / P_);
  last_recv_[c] = std::max(last_recv_[c], frame.recv_us);
  if (k <= emitted_upto_) {
    stats_.late++;
    return;
  }
  const double dt = (tc - (origin_us_ + static_cast<double>(k) * P_)) / P_;
  auto it = pending_.find(k);
  if (it == pending_.end()) {
    Pending p;
    p.first_recv = frame.recv_us;
    const size_t M = last_recv_.size();
    p.slot.frame.trigger = k;
    p.slot.frame.present.assign(M, 0);
    p.slot.frame.uv.assign(M, {});
    p.slot.dt.assign(M, 0.0);
    p.slot.t_common_us = std::llround(origin_us_ + static_cast<double>(k) * P_);
    it = pending_.emplace(k, std::move(p)).first;
  }
  TimedFrame& s = it->second.slot;
  if (s.frame.present[c]) {
    stats_.collisions++;
    if (std::abs(dt) >= std::abs(s.dt[c])) return;
  } else {
    stats_.messages++;
  }
  s.frame.present[c] = 1;
  s.frame.uv[c] = frame.uv;
  s.dt[c] = dt;
  last_slot_[c] = std::max(last_slot_[c], k);
}

bool TimeSync::Ready(int64_t k, const Pending& p, int64_t now_us) const {
  if (static_cast<double>(now_us - p.first_recv) >= opt_.window_us) return true;
  for (size_t c = 0; c < last_recv_.size(); ++c) {
    if (last_recv_[c] == 0 || static_cast<double>(now_us - last_recv_[c]) > opt_.stale_us)
      continue;  // never heard, or silent: not waited for
    if (last_slot_[c] < k) return false;
  }
  return true;
}

void TimeSync::Emit(int64_t now_us, bool all, std::vector<TimedFrame>* out) {
  while (!pending_.empty()) {
    auto it = pending_.begin();
    const bool forced = static_cast<int>(pending_.size()) > opt_.max_pending_slots;
    if (!all && !forced && !Ready(it->first, it->second, now_us)) break;
    emitted_upto_ = it->first;
    out->push_back(std::move(it->second.slot));
    pending_.erase(it);
    stats_.slots++;
  }
}

void TimeSync::AdoptPeriod(const std::vector<double>& steps) {
  P_ = Median(steps);
  stats_.frame_period_us = P_;
  std::vector<CameraFrame> held;
  held.swap(held_);
  for (const CameraFrame& f : held) Place(f);
}

void TimeSync::Advance(int64_t now_us, std::vector<TimedFrame>* out) {
  if (P_ > 0) Emit(now_us, false, out);
}

void TimeSync::Flush(std::vector<TimedFrame>* out) {
  if (P_ <= 0 && !held_.empty()) {
    // Too few messages for the period: what the held ones give, else nothing.
    std::vector<double> steps;
    for (size_t i = 1; i < held_.size(); ++i)
      for (size_t j = i; j-- > 0;)
        if (held_[j].camera == held_[i].camera) {
          if (held_[i].sequence > held_[j].sequence &&
              held_[i].t_realtime_us > held_[j].t_realtime_us)
            steps.push_back(static_cast<double>(held_[i].t_realtime_us - held_[j].t_realtime_us) /
                            static_cast<double>(held_[i].sequence - held_[j].sequence));
          break;
        }
    if (!steps.empty()) AdoptPeriod(steps);
    held_.clear();
  }
  Emit(0, true, out);
}

}  // namespace vsn
