// Streaming adapter for `vsncal track`; see track_stream.h.
#include "host/lib/track/track_stream.h"

#include <algorithm>
#include <cstdio>

#include <Eigen/Geometry>

namespace vsn {

TrackStream::TrackStream(const std::vector<Camera>& cameras,
                         const std::vector<Rigid3d>& cam_from_world,
                         const std::vector<bool>& usable, const TrackStreamOptions& options)
    : usable_(usable),
      unsynchronized_(options.unsynchronized),
      sync_([&] {
        SyncOptions s = options.sync;
        s.num_cameras = static_cast<int>(cameras.size());
        return s;
      }()),
      time_sync_([&] {
        TimeSyncOptions t;
        t.num_cameras = static_cast<int>(cameras.size());
        t.clocks = options.clocks;
        t.frame_period_us = options.sync.frame_period_us;
        t.window_us = options.sync.window_us;
        t.stale_us = options.sync.stale_us;
        return t;
      }()),
      tracker_(cameras, cam_from_world, usable, options.tracker),
      recent_(cameras.size(),
              std::vector<std::pair<int64_t, int64_t>>(kRing, std::make_pair(int64_t{-1}, 0))) {
  usable_.resize(cameras.size(), false);
}

void TrackStream::SetBodies(std::vector<RigidBody> bodies, const BodyTrackerOptions& options) {
  bodies_ = std::make_unique<BodyTracker>(&tracker_, std::move(bodies), options);
}

CalibMonitor* TrackStream::EnableMonitor(const CalibrationResult& calib,
                                         const CalibMonitorOptions& options) {
  monitor_ = std::make_unique<CalibMonitor>(&tracker_, calib, options);
  return monitor_.get();
}

void TrackStream::Add(const CameraFrame& frame) {
  if (unsynchronized_) {
    // A camera without a calibration has no clock either: its frames would
    // land in arbitrary slots.
    if (frame.camera < 0 || frame.camera >= static_cast<int>(usable_.size()) ||
        !usable_[frame.camera])
      return;
    time_sync_.Add(frame, &timed_ready_);
    EmitTimed(frame.recv_us);
    return;
  }
  if (frame.camera >= 0 && frame.camera < static_cast<int>(recent_.size()) && frame.sequence >= 0)
    recent_[frame.camera][frame.sequence % kRing] = {frame.sequence, frame.t_realtime_us};
  sync_.Add(frame, &ready_);
  Emit(frame.recv_us);
}

void TrackStream::Advance(int64_t now_us) {
  if (unsynchronized_) {
    time_sync_.Advance(now_us, &timed_ready_);
    EmitTimed(now_us);
    return;
  }
  sync_.Advance(now_us, &ready_);
  Emit(now_us);
}

void TrackStream::Flush() {
  if (unsynchronized_) {
    time_sync_.Flush(&timed_ready_);
    EmitTimed(0);
    return;
  }
  sync_.Flush(&ready_);
  Emit(0);
}

TrackFrameInfo TrackStream::FrameInfo(const SyncedFrame& f, int64_t now_us) const {
  TrackFrameInfo info;
  info.t_host_us = now_us;
  for (size_t c = 0; c < f.present.size(); ++c) {
    if (!f.present[c]) {
      if (c < usable_.size() && usable_[c]) info.cameras_missing = true;
      continue;
    }
    info.num_cameras_present++;
    if (c < 64) info.cameras_present_mask |= uint64_t{1} << c;
  }
  return info;
}

void TrackStream::Emit(int64_t now_us) {
  if (ready_.empty()) return;
  const std::vector<CameraSyncState> states = sync_.Cameras();
  for (const SyncedFrame& f : ready_) {
    TrackFrameInfo info = FrameInfo(f, now_us);
    for (size_t c = 0; c < f.present.size(); ++c) {
      if (!f.present[c]) continue;
      if (info.t_realtime_us == 0 && c < states.size() && states[c].anchored) {
        const int64_t seq = f.trigger + states[c].seq0;
        if (seq >= 0) {
          const auto& e = recent_[c][seq % kRing];
          if (e.first == seq) info.t_realtime_us = e.second;
        }
      }
    }
    Track(f, &info, nullptr);
  }
  ready_.clear();
}

void TrackStream::EmitTimed(int64_t now_us) {
  for (const TimedFrame& t : timed_ready_) {
    const SyncedFrame& f = t.frame;
    TrackFrameInfo info = FrameInfo(f, now_us);
    info.t_realtime_us = t.t_common_us;
    Track(f, &info, &t.dt);
  }
  timed_ready_.clear();
}

void TrackStream::Track(const SyncedFrame& f, TrackFrameInfo* info, const std::vector<double>* dt) {
  tracker_.Process(f.trigger, f.present, f.uv, &out_, dt);
  if (on_frame) on_frame(out_, *info);
  if (monitor_) monitor_->Process(out_, f.present, f.uv, info->t_realtime_us);
  if (bodies_) {
    bodies_->Process(out_, &body_out_);
    if (on_bodies) on_bodies(body_out_, *info);
  }
}

void ToMarkersMessage(const TrackFrame& frame, const TrackFrameInfo& info, markers3d_t* msg) {
  msg->trigger = frame.trigger;
  msg->t_realtime_us = info.t_realtime_us;
  msg->t_host_us = info.t_host_us;
  msg->flags = info.cameras_missing ? markers3d_t::FLAG_CAMERAS_MISSING : 0;
  msg->num_cameras_present = static_cast<int16_t>(info.num_cameras_present);
  msg->cameras_present_mask = static_cast<int64_t>(info.cameras_present_mask);
  const size_t n = std::min<size_t>(frame.markers.size(), markers3d_t::MAX_MARKERS);
  if (frame.markers.size() > n) msg->flags |= markers3d_t::FLAG_MARKER_OVERFLOW;
  msg->markers.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const TrackedMarker& m = frame.markers[i];
    marker3d_t& o = msg->markers[i];
    o.id = m.id;
    o.x = static_cast<float>(m.position.x());
    o.y = static_cast<float>(m.position.y());
    o.z = static_cast<float>(m.position.z());
    o.reprojection_rms_px = static_cast<float>(m.rms_px);
    o.num_cameras = static_cast<int16_t>(m.cameras.size());
    uint64_t mask = 0;
    for (int c : m.cameras)
      if (c >= 0 && c < 64) mask |= uint64_t{1} << c;
    o.camera_mask = static_cast<int64_t>(mask);
  }
  msg->num_markers = static_cast<int16_t>(n);
}

void ToBodiesMessage(const BodyFrame& frame, const std::vector<RigidBody>& bodies,
                     const TrackFrameInfo& info, rigid_body_t* msg) {
  msg->trigger = frame.trigger;
  msg->t_realtime_us = info.t_realtime_us;
  msg->t_host_us = info.t_host_us;
  msg->flags = info.cameras_missing ? rigid_body_t::FLAG_CAMERAS_MISSING : 0;
  msg->num_cameras_present = static_cast<int16_t>(info.num_cameras_present);
  const size_t n = std::min<size_t>(frame.bodies.size(), rigid_body_t::MAX_BODIES);
  if (frame.bodies.size() > n) msg->flags |= rigid_body_t::FLAG_BODY_OVERFLOW;
  msg->bodies.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const BodyPose& p = frame.bodies[i];
    rigid_body_pose_t& o = msg->bodies[i];
    o.id = static_cast<int16_t>(p.body);
    o.name_hash = static_cast<int32_t>(
        p.body < static_cast<int>(bodies.size()) ? BodyNameHash(bodies[p.body].name) : 0);
    o.flags = p.flags;
    Eigen::Quaterniond q = p.world_from_body.rotation.normalized();
    if (q.w() < 0) q.coeffs() = -q.coeffs();
    o.x = static_cast<float>(p.world_from_body.translation.x());
    o.y = static_cast<float>(p.world_from_body.translation.y());
    o.z = static_cast<float>(p.world_from_body.translation.z());
    o.qw = static_cast<float>(q.w());
    o.qx = static_cast<float>(q.x());
    o.qy = static_cast<float>(q.y());
    o.qz = static_cast<float>(q.z());
    o.std_pos_mm = static_cast<float>(p.std_pos_mm);
    o.std_rot_deg = static_cast<float>(p.std_rot_deg);
    o.num_markers = static_cast<int16_t>(p.measured ? p.markers.size() : 0);
    uint32_t mm = 0;
    if (p.measured)
      for (int m : p.markers)
        if (m >= 0 && m < 32) mm |= uint32_t{1} << m;
    o.marker_mask = static_cast<int32_t>(mm);
    o.num_cameras = static_cast<int16_t>(p.measured ? p.cameras.size() : 0);
    uint64_t cm = 0;
    if (p.measured)
      for (int c : p.cameras)
        if (c >= 0 && c < 64) cm |= uint64_t{1} << c;
    o.camera_mask = static_cast<int64_t>(cm);
  }
  msg->num_bodies = static_cast<int16_t>(n);
}

const char* BodiesCsvHeader() {
  return "trigger,t_realtime_us,body,x,y,z,qw,qx,qy,qz,std_pos_mm,std_rot_deg,markers\n";
}

std::string BodiesCsvRows(const BodyFrame& frame, const std::vector<RigidBody>& bodies,
                          const TrackFrameInfo& info) {
  std::string out;
  char buf[400];
  for (const BodyPose& p : frame.bodies) {
    if (!p.measured || p.body >= static_cast<int>(bodies.size())) continue;
    Eigen::Quaterniond q = p.world_from_body.rotation.normalized();
    if (q.w() < 0) q.coeffs() = -q.coeffs();
    const Eigen::Vector3d& t = p.world_from_body.translation;
    std::snprintf(buf, sizeof buf,
                  "%lld,%lld,%s,%.6f,%.6f,%.6f,%.7f,%.7f,%.7f,%.7f,%.4f,%.4f,%zu\n",
                  static_cast<long long>(frame.trigger), static_cast<long long>(info.t_realtime_us),
                  bodies[p.body].name.c_str(), t.x(), t.y(), t.z(), q.w(), q.x(), q.y(), q.z(),
                  p.std_pos_mm, p.std_rot_deg, p.markers.size());
    out += buf;
  }
  return out;
}

const char* TrackCsvHeader() {
  return "trigger,t_realtime_us,id,x,y,z,rms_px,num_cameras,cameras\n";
}

std::string TrackCsvRows(const TrackFrame& frame, const TrackFrameInfo& info) {
  std::string out;
  char buf[256];
  for (const TrackedMarker& m : frame.markers) {
    std::string cams;
    for (size_t k = 0; k < m.cameras.size(); ++k)
      cams += (k ? " " : "") + std::to_string(m.cameras[k]);
    std::snprintf(buf, sizeof buf, "%lld,%lld,%d,%.6f,%.6f,%.6f,%.4f,%zu,",
                  static_cast<long long>(frame.trigger), static_cast<long long>(info.t_realtime_us),
                  m.id, m.position.x(), m.position.y(), m.position.z(), m.rms_px, m.cameras.size());
    out += buf;
    out += cams;
    out += '\n';
  }
  return out;
}

}  // namespace vsn
