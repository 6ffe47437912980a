#include "host/lib/console/console_state.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

namespace vsn {
namespace {

// A minimal JSON writer: commas are put by the writer itself (none after
// an opening bracket or a key); strings are escaped, non-finite numbers null.
class Json {
 public:
  Json& Key(const char* k) {
    Comma();
    Quote(k);
    o_ += ':';
    first_ = true;  // the value follows without a comma
    return *this;
  }
  Json& Str(const std::string& s) {
    Comma();
    Quote(s);
    first_ = false;
    return *this;
  }
  Json& Num(double v, const char* fmt = "%.6g") {
    Comma();
    if (std::isfinite(v)) {
      char b[40];
      std::snprintf(b, sizeof(b), fmt, v);
      o_ += b;
    } else {
      o_ += "null";
    }
    first_ = false;
    return *this;
  }
  Json& Int(int64_t v) {
    Comma();
    o_ += std::to_string(v);
    first_ = false;
    return *this;
  }
  Json& Bool(bool b) {
    Comma();
    o_ += b ? "true" : "false";
    first_ = false;
    return *this;
  }
  Json& Null() {
    Comma();
    o_ += "null";
    first_ = false;
    return *this;
  }
  Json& Open(char c) {
    Comma();
    o_ += c;
    first_ = true;
    return *this;
  }
  Json& Close(char c) {
    o_ += c;
    first_ = false;
    return *this;
  }
  std::string Take() { return std::move(o_); }

 private:
  void Comma() {
    if (!first_) o_ += ',';
    first_ = false;
  }
  void Quote(const std::string& s) {
    o_ += '"';
    for (unsigned char c : s) {
      if (c == '"' || c == '\\') {
        o_ += '\\';
        o_ += static_cast<char>(c);
      } else if (c < 0x20) {
        char b[8];
        std::snprintf(b, sizeof(b), "\\u%04x", c);
        o_ += b;
      } else {
        o_ += static_cast<char>(c);
      }
    }
    o_ += '"';
  }
  std::string o_;
  bool first_ = true;
};

const char* EdgeState(int s) {
  static const char* kState[] = {"streaming", "reconnecting", "stopped"};
  return s >= 0 && s <= 2 ? kState[s] : "unknown";
}

}  // namespace

std::string CaptureStateJson(const std::vector<Camera>& cameras, const CaptureStats& s,
                             const Readiness& r, const CaptureOptions& opt,
                             const CaptureConsoleInfo& info) {
  Json j;
  j.Open('{');
  j.Key("mode").Str("capture");
  j.Key("what").Str(opt.triangle ? "triangle" : "wand");
  j.Key("live").Bool(info.live);
  j.Key("finished").Bool(info.finished);
  j.Key("auto_stop").Bool(info.auto_stop);
  j.Key("ready").Bool(r.ready);
  j.Key("verdict").Str(r.ready ? "READY TO CALIBRATE" : "keep waving");
  j.Key("frames").Int(s.sync.frames);
  j.Key("complete_frames").Int(s.sync.complete_frames);
  j.Key("wand_frames").Int(s.wand_frames);
  j.Key("blobs").Int(s.blobs);
  j.Key("messages").Int(s.input.messages);
  j.Key("bad").Int(s.input.Bad());
  j.Key("last_bad").Str(s.input.last_bad);
  j.Key("without_camera_file").Str(CamerasWithoutFile(s.input));
  j.Key("grid_cols").Int(opt.grid_cols);
  j.Key("grid_rows").Int(opt.grid_rows);
  j.Key("min_frames").Int(opt.triangle ? opt.min_triangle_frames : opt.min_wand_frames);
  j.Key("min_coverage").Num(opt.min_coverage);
  j.Key("min_pair_frames").Int(opt.min_pair_frames);
  j.Key("summary").Str(SummaryLine(s));
  j.Key("cameras").Open('[');
  for (size_t c = 0; c < s.progress.size(); ++c) {
    const CameraProgress& p = s.progress[c];
    j.Open('{');
    j.Key("id").Int(static_cast<int64_t>(c));
    j.Key("width").Int(c < cameras.size() ? cameras[c].width : 0);
    j.Key("height").Int(c < cameras.size() ? cameras[c].height : 0);
    j.Key("frames").Int(p.frames);
    j.Key("blob_frames").Int(p.blob_frames);
    j.Key("wand_frames").Int(p.wand_frames);
    j.Key("coverage").Num(p.Coverage(), "%.4f");
    j.Key("ready").Bool(c < r.camera_ready.size() && r.camera_ready[c]);
    j.Key("cells").Open('[');
    for (int n : p.cells) j.Int(n);
    j.Close(']');
    j.Key("trail").Open('[');
    for (const auto& t : p.trail) j.Open('[').Num(t.x(), "%.1f").Num(t.y(), "%.1f").Close(']');
    j.Close(']');
    if (c < s.cameras.size()) {
      const CameraSyncState& k = s.cameras[c];
      j.Key("dropped").Int(k.dropped);
      j.Key("duplicates").Int(k.duplicates);
      j.Key("late").Int(k.late);
      j.Key("clock_offset_ms");
      if (k.clock_fit) {
        j.Num(k.clock_offset_us / 1000.0, "%.3f");
      } else {
        j.Null();
      }
      j.Key("drift_ppm");
      if (k.clock_fit) {
        j.Num(k.drift_ppm, "%.1f");
      } else {
        j.Null();
      }
    }
    if (c < s.edges.size() && s.edges[c].seen) {
      const EdgeStatus& e = s.edges[c];
      j.Key("edge").Open('{');
      j.Key("state").Str(EdgeState(e.state));
      j.Key("fps").Num(e.fps, "%.1f");
      j.Key("errors").Int(e.errors);
      j.Key("message").Str(e.message);
      j.Key("threshold").Int(e.threshold);
      j.Key("min_area").Int(e.min_area);
      j.Key("max_area").Int(e.max_area);
      j.Key("exposure_us").Int(e.exposure_us);
      j.Key("gain").Num(e.gain);
      j.Key("frame_rate").Num(e.frame_rate);
      j.Key("settings").Str(EdgeSettingsText(e));
      j.Key("config_sequence").Int(e.config_sequence);
      j.Key("configs_applied").Int(e.configs_applied);
      j.Key("configs_refused").Int(e.configs_refused);
      j.Key("configs_malformed").Int(e.configs_malformed);
      j.Key("refused").Str(e.refused);
      j.Close('}');
    }
    j.Close('}');
  }
  j.Close(']');
  j.Key("pairs").Open('[');
  const int m = static_cast<int>(s.progress.size());
  if (s.pair_frames.rows() == m && s.pair_frames.cols() == m)
    for (int a = 0; a < m; ++a)
      for (int b = a + 1; b < m; ++b)
        if (s.pair_frames(a, b) > 0) j.Open('[').Int(a).Int(b).Int(s.pair_frames(a, b)).Close(']');
  j.Close(']');
  j.Key("graph_components").Int(r.graph_components);
  j.Key("hints").Open('[');
  for (const auto& h : r.hints) j.Str(h);
  j.Close(']');
  j.Key("settable").Bool(info.settable);
  j.Key("configs").Open('[');
  for (const SentEdgeConfig& sent : info.configs) {
    j.Open('{');
    j.Key("camera");
    if (sent.camera == kAllCameras) {
      j.Str("all");
    } else {
      j.Int(sent.camera);
    }
    j.Key("sequence").Int(sent.sequence);
    j.Key("fields").Str(EdgeConfigFieldNames(sent.fields));
    j.Key("outcomes").Open('[');
    for (size_t c = 0; c < s.edges.size(); ++c) {
      if (sent.camera != kAllCameras && sent.camera != static_cast<int>(c)) continue;
      const EdgeStatus& e = s.edges[c];
      if (sent.camera == kAllCameras && !e.seen) continue;
      j.Open('{');
      j.Key("camera").Int(static_cast<int64_t>(c));
      switch (OutcomeOf(e, sent.sequence, sent.fields)) {
        case EdgeConfigOutcome::kApplied:
          j.Key("outcome").Str("applied");
          break;
        case EdgeConfigOutcome::kRefused:
          j.Key("outcome").Str("refused");
          j.Key("refused").Str(EdgeConfigFieldNames(e.refused_fields & sent.fields));
          j.Key("reason").Str(e.refused);
          break;
        case EdgeConfigOutcome::kSuperseded:
          j.Key("outcome").Str("superseded");
          break;
        case EdgeConfigOutcome::kPending:
        default:
          j.Key("outcome").Str("pending");
          break;
      }
      j.Close('}');
    }
    j.Close(']');
    j.Close('}');
  }
  j.Close(']');
  j.Key("output").Str(info.output_dir);
  j.Key("end_message").Str(info.end_message);
  j.Key("next").Str(info.next);
  j.Key("calibration").Str(info.calibration);
  j.Key("calibration_verdict").Str(info.calibration_verdict);
  j.Key("calibration_problems").Open('[');
  for (const auto& p : info.calibration_problems) j.Str(p);
  j.Close(']');
  j.Key("report").Str(info.report);
  j.Close('}');
  return j.Take();
}

TrackConsoleState::TrackConsoleState(const std::vector<Camera>& cameras,
                                     const std::vector<Rigid3d>& cam_from_world,
                                     const std::vector<bool>& usable,
                                     std::vector<std::string> body_names, bool live)
    : body_names_(std::move(body_names)), live_(live) {
  for (size_t i = 0; i < cameras.size(); ++i) {
    Cam c;
    c.usable = i < usable.size() && usable[i] && i < cam_from_world.size();
    if (i < cam_from_world.size()) {
      const Eigen::Matrix3d Rt = cam_from_world[i].R().transpose();
      c.centre = -Rt * cam_from_world[i].translation;
      c.axis = Rt * Eigen::Vector3d::UnitZ();
    } else {
      c.centre = c.axis = Eigen::Vector3d::Zero();
    }
    c.width = cameras[i].width;
    c.height = cameras[i].height;
    cams_.push_back(c);
  }
}

void TrackConsoleState::OnFrame(const TrackFrame& frame, const TrackFrameInfo& info,
                                int64_t now_us) {
  ++frames_;
  markers_total_ += static_cast<int64_t>(frame.markers.size());
  last_ = frame;
  last_info_ = info;
  bodies_.bodies.clear();
  recent_.emplace_back(info.t_host_us, info.cameras_present_mask);
  while (recent_.size() > 2 && recent_.back().first - recent_.front().first > 1000000)
    recent_.pop_front();
  if (live_ && info.t_host_us > 0) {
    const double l = static_cast<double>(now_us - info.t_host_us);
    latency_sum_us_ += l;
    latency_max_us_ = std::max(latency_max_us_, l);
    ++latency_n_;
  }
}

void TrackConsoleState::OnBodies(const BodyFrame& frame) {
  bodies_ = frame;
}

bool TrackConsoleState::Due(int64_t now_us, double period_s) {
  if (now_us - last_due_us_ < static_cast<int64_t>(period_s * 1e6)) return false;
  last_due_us_ = now_us;
  return true;
}

std::string TrackConsoleState::Json(const std::vector<CameraSyncState>& sync, bool finished,
                                    const std::vector<CameraCalibStatus>* calib) {
  vsn::Json j;
  j.Open('{');
  j.Key("mode").Str("track");
  j.Key("live").Bool(live_);
  j.Key("finished").Bool(finished);
  j.Key("frames").Int(frames_);
  j.Key("markers_total").Int(markers_total_);
  j.Key("trigger").Int(last_.trigger);
  const double span_s =
      recent_.size() >= 2 ? (recent_.back().first - recent_.front().first) * 1e-6 : 0.0;
  j.Key("rate_hz");
  if (span_s > 0) {
    j.Num(static_cast<double>(recent_.size() - 1) / span_s, "%.1f");
  } else {
    j.Null();
  }
  j.Key("latency_ms");
  if (latency_n_ > 0) {
    j.Num(latency_sum_us_ / latency_n_ / 1000.0, "%.3f");
  } else {
    j.Null();
  }
  j.Key("latency_max_ms");
  if (latency_n_ > 0) {
    j.Num(latency_max_us_ / 1000.0, "%.3f");
  } else {
    j.Null();
  }
  latency_sum_us_ = latency_max_us_ = 0;
  latency_n_ = 0;
  j.Key("cameras").Open('[');
  for (size_t c = 0; c < cams_.size(); ++c) {
    const Cam& k = cams_[c];
    int present = 0;
    for (const auto& r : recent_) present += c < 64 && ((r.second >> c) & 1u);
    const double share = recent_.empty() ? 0.0 : static_cast<double>(present) / recent_.size();
    j.Open('{');
    j.Key("id").Int(static_cast<int64_t>(c));
    j.Key("calibrated").Bool(k.usable);
    j.Key("centre").Open('[').Num(k.centre.x()).Num(k.centre.y()).Num(k.centre.z()).Close(']');
    j.Key("axis").Open('[').Num(k.axis.x()).Num(k.axis.y()).Num(k.axis.z()).Close(']');
    j.Key("present").Num(share, "%.3f");
    j.Key("status").Str(!k.usable         ? "not calibrated"
                        : recent_.empty() ? "waiting"
                        : share >= 0.9    ? "ok"
                        : share > 0       ? "gaps"
                                          : "silent");
    if (calib && c < calib->size()) {  // the calibration monitor: ok/suspect/bumped/recovering
      const CameraCalibStatus& s = (*calib)[c];
      j.Key("calib").Str(CalibStateName(s.state));
      j.Key("rms_px").Num(s.rms_px, "%.3f");
      j.Key("offset_px").Num(s.offset_px, "%.3f");
      j.Key("recoveries").Int(s.recoveries);
    }
    if (c < sync.size()) {
      j.Key("dropped").Int(sync[c].dropped);
      j.Key("late").Int(sync[c].late);
      j.Key("duplicates").Int(sync[c].duplicates);
    }
    j.Close('}');
  }
  j.Close(']');
  j.Key("markers").Open('[');
  for (const TrackedMarker& mk : last_.markers) {
    j.Open('{');
    j.Key("id").Int(mk.id);
    j.Key("p").Open('[');
    j.Num(mk.position.x(), "%.4f").Num(mk.position.y(), "%.4f").Num(mk.position.z(), "%.4f");
    j.Close(']');
    j.Key("cams").Int(static_cast<int64_t>(mk.cameras.size()));
    j.Key("rms_px").Num(mk.rms_px, "%.2f");
    j.Close('}');
  }
  j.Close(']');
  j.Key("bodies").Open('[');
  for (const BodyPose& b : bodies_.bodies) {
    j.Open('{');
    j.Key("name").Str(b.body >= 0 && b.body < static_cast<int>(body_names_.size())
                          ? body_names_[b.body]
                          : std::to_string(b.body));
    j.Key("state").Str(b.measured ? "measured" : (b.flags & kBodyCoasting) ? "coasting" : "lost");
    j.Key("ambiguous").Bool((b.flags & kBodyAmbiguous) != 0);
    const Eigen::Vector3d& t = b.world_from_body.translation;
    j.Key("p").Open('[').Num(t.x(), "%.4f").Num(t.y(), "%.4f").Num(t.z(), "%.4f").Close(']');
    j.Key("std_pos_mm").Num(b.std_pos_mm, "%.2f");
    j.Close('}');
  }
  j.Close(']');
  j.Close('}');
  return j.Take();
}

}  // namespace vsn
