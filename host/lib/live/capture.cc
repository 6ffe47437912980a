#include "host/lib/live/capture.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <ctime>
#include <numeric>
#include <sstream>

#include "host/lib/util/io_util.h"

namespace vsn {

namespace {

// Union-find over camera indices, for the vision graph's components.
int Find(std::vector<int>* parent, int i) {
  while ((*parent)[i] != i) i = (*parent)[i] = (*parent)[(*parent)[i]];
  return i;
}

}  // namespace

std::string CamerasWithoutFile(const InputStats& input) {
  std::string s;
  for (const auto& e : input.without_camera_file)
    s += (s.empty() ? "cam" : ", cam") + std::to_string(e.first);
  return s;
}

namespace {
std::string MissingCameraFilesHint(const InputStats& input) {
  const size_t n = input.without_camera_file.size();
  return CamerasWithoutFile(input) + (n == 1 ? " publishes" : " publish") +
         " without a camera file: add " + (n == 1 ? "its" : "their") +
         " cam<i>.yaml to --cameras (their messages are skipped)";
}
}  // namespace

double CameraProgress::Coverage() const {
  return CoverageOf(cells);
}

CapturePipeline::CapturePipeline(const std::vector<Camera>& cameras, const WandSpec& wand,
                                 const CaptureOptions& options)
    : cameras_(cameras), wand_(wand), opt_(options), sync_([&] {
        SyncOptions s = options.sync;
        s.num_cameras = static_cast<int>(cameras.size());
        return s;
      }()) {
  opt_.sync.num_cameras = static_cast<int>(cameras.size());
  opt_.grid_cols = std::max(1, opt_.grid_cols);
  opt_.grid_rows = std::max(1, opt_.grid_rows);
  const int m = static_cast<int>(cameras.size());
  stats_.progress.resize(static_cast<size_t>(m));
  for (auto& p : stats_.progress) p.cells.assign(opt_.grid_cols * opt_.grid_rows, 0);
  stats_.pair_frames = Eigen::MatrixXi::Zero(m, m);
  free_.resize(static_cast<size_t>(m));
  stats_.free_running = opt_.unsynchronized;
}

void CapturePipeline::OnFrame(const CameraFrame& frame) {
  if (opt_.unsynchronized) {
    OnFreeRunningFrame(frame);
    return;
  }
  sync_.Add(frame, &ready_);
  Consume();
}

void CapturePipeline::Advance(int64_t now_us) {
  if (opt_.unsynchronized) return;
  sync_.Advance(now_us, &ready_);
  Consume();
}

void CapturePipeline::Finish() {
  if (!opt_.unsynchronized) {
    sync_.Flush(&ready_);
    Consume();
  }
  UpdateClocks();
}

void CapturePipeline::UpdateClocks() {
  stats_.sync = sync_.stats();
  stats_.cameras = sync_.Cameras();
  if (!opt_.unsynchronized) return;
  // Free-running: no trigger to anchor to; messages and repeats per camera.
  for (size_t c = 0; c < stats_.cameras.size() && c < free_.size(); ++c) {
    stats_.cameras[c].messages = free_[c].messages;
    stats_.cameras[c].duplicates = free_[c].repeats;
    stats_.cameras[c].dropped = free_[c].dropped;
  }
}

bool CapturePipeline::ViewProgress(int c, const std::vector<Eigen::Vector2d>& uv) {
  CameraProgress& p = stats_.progress[c];
  ++p.frames;
  if (uv.empty()) return false;
  ++p.blob_frames;
  stats_.blobs += static_cast<int64_t>(uv.size());
  // Is the whole wand (triangle) in this view?
  std::vector<int> idx;
  if (opt_.triangle) {
    std::array<int, 4> t;
    if (IdentifyTriangleInView(cameras_[c], uv, opt_.triangle_spec, opt_.wand_id, &t))
      idx.assign(t.begin(), t.end());
  } else {
    idx = WandMarkersInView(cameras_[c], uv, wand_, opt_.wand_id);
  }
  if (idx.empty()) return false;
  ++p.wand_frames;
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  int used = 0;
  for (int i : idx)
    if (i >= 0 && i < static_cast<int>(uv.size())) {
      ++p.cells[CoverageCell(cameras_[c], uv[i], opt_.grid_cols, opt_.grid_rows)];
      centre += uv[i];
      ++used;
    }
  if (used > 0) {
    p.trail.push_back(centre / used);
    if (p.trail.size() > CameraProgress::kTrailLength) p.trail.pop_front();
  }
  return true;
}

void CapturePipeline::Consume() {
  if (ready_.empty()) return;
  std::vector<int> seen;
  for (SyncedFrame& f : ready_) {
    seen.clear();
    bool any = false;
    for (size_t c = 0; c < f.present.size(); ++c) {
      if (!f.present[c]) continue;
      const auto& uv = f.uv[c];
      any = any || !uv.empty();
      for (const auto& x : uv) {
        BlobObservation b;
        b.frame = f.trigger;
        b.camera = static_cast<int>(c);
        b.uv = x;
        blobs_.push_back(b);
      }
      if (ViewProgress(static_cast<int>(c), uv)) seen.push_back(static_cast<int>(c));
    }
    if (any) ++stats_.frames;
    if (seen.size() >= 2) ++stats_.wand_frames;
    for (size_t i = 0; i < seen.size(); ++i)
      for (size_t j = i + 1; j < seen.size(); ++j) {
        ++stats_.pair_frames(seen[i], seen[j]);
        ++stats_.pair_frames(seen[j], seen[i]);
      }
  }
  ready_.clear();
  stats_.sync = sync_.stats();
}

void CapturePipeline::OnFreeRunningFrame(const CameraFrame& frame) {
  const int c = frame.camera;
  if (c < 0 || c >= static_cast<int>(free_.size())) return;
  FreeCamera& k = free_[c];
  if (!have_origin_) {
    t_origin_us_ = frame.t_realtime_us;
    have_origin_ = true;
  }
  // A repeated or older sequence, or a board clock that did not advance
  // (a step back of its realtime clock): blobs.csv's t must increase with
  // the camera's frame.
  if (k.started && (frame.sequence <= k.last_seq || frame.t_realtime_us <= k.last_t_us)) {
    ++k.repeats;
    return;
  }
  if (!k.started) {
    k.started = true;
    k.seq0 = frame.sequence;
    k.t0_us = frame.t_realtime_us;
  } else {
    k.period_s = 1e-6 * static_cast<double>(frame.t_realtime_us - k.t0_us) /
                 static_cast<double>(frame.sequence - k.seq0);
  }
  k.last_seq = frame.sequence;
  k.last_t_us = frame.t_realtime_us;
  ++k.messages;
  k.dropped += frame.frames_dropped;
  const double t = 1e-6 * static_cast<double>(frame.t_realtime_us - t_origin_us_);
  for (const auto& x : frame.uv) {
    BlobObservation b;
    b.frame = frame.sequence - k.seq0;
    b.camera = c;
    b.uv = x;
    b.t = t;
    blobs_.push_back(b);
  }
  if (!frame.uv.empty()) ++stats_.frames;
  if (!ViewProgress(c, frame.uv)) return;
  // Common wand frames of a pair: the other camera saw the whole wand within
  // half a frame period on the boards' clocks (right when they agree to a
  // frame, e.g. NTP or PTP; calibrate --unsynchronized finds the offsets
  // either way).
  bool any = false;
  for (int d = 0; d < static_cast<int>(free_.size()); ++d) {
    if (d == c || !free_[d].started) continue;
    const double half = 0.5 * std::max(k.period_s, free_[d].period_s);
    if (half > 0 && std::abs(free_[d].last_wand_t - t) <= half) {
      ++stats_.pair_frames(c, d);
      ++stats_.pair_frames(d, c);
      any = true;
    }
  }
  if (any) ++stats_.wand_frames;
  k.last_wand_t = t;
}

Readiness CapturePipeline::Assess() const {
  Readiness r;
  const int m = static_cast<int>(cameras_.size());
  r.camera_ready.assign(m, false);
  if (opt_.triangle) {
    // The static triangle: a few frames in each camera that sees it; two
    // cameras are enough to place it.
    int seeing = 0;
    for (int c = 0; c < m; ++c) {
      r.camera_ready[c] = stats_.progress[c].wand_frames >= opt_.min_triangle_frames;
      seeing += r.camera_ready[c];
      if (!r.camera_ready[c])
        r.hints.push_back("cam " + std::to_string(c) + ": triangle identified in " +
                          std::to_string(stats_.progress[c].wand_frames) + " frames (" +
                          std::to_string(opt_.min_triangle_frames) + " wanted)");
    }
    r.ready = seeing >= 2;
    r.graph_components = 0;
    if (!stats_.input.without_camera_file.empty()) {
      r.ready = false;
      r.hints.push_back(MissingCameraFilesHint(stats_.input));
    }
    return r;
  }
  for (int c = 0; c < m; ++c) {
    const CameraProgress& p = stats_.progress[c];
    const bool enough = p.wand_frames >= opt_.min_wand_frames;
    const bool spread = p.Coverage() >= opt_.min_coverage;
    r.camera_ready[c] = enough && spread;
    if (r.camera_ready[c]) continue;
    // The 3x3 regions of the image with most of their cells still empty.
    const std::vector<std::string> where = EmptyRegions(p.cells, opt_.grid_cols, opt_.grid_rows);
    std::string h = "cam " + std::to_string(c) + ": ";
    if (p.frames == 0) {
      h += "no messages yet";
    } else if (p.wand_frames == 0) {
      h += "has not seen the whole " + std::string(opt_.triangle ? "triangle" : "wand") + " yet";
    } else {
      h += std::to_string(p.wand_frames) + " frames (need " + std::to_string(opt_.min_wand_frames) +
           "), " + std::to_string(static_cast<int>(std::lround(100 * p.Coverage()))) +
           " % of the image covered (need " +
           std::to_string(static_cast<int>(std::lround(100 * opt_.min_coverage))) + " %)";
      if (!where.empty()) {
        h += "; wave in its ";
        for (size_t i = 0; i < where.size(); ++i) h += (i ? ", " : "") + where[i];
      }
    }
    r.hints.push_back(h);
  }
  // Cameras whose frames land near half a period from the others': the
  // grouping may be off by one trigger (latency, or boards far apart).
  for (int c = 0; c < static_cast<int>(stats_.cameras.size()); ++c) {
    const CameraSyncState& s = stats_.cameras[c];
    if (s.anchored && std::fabs(s.anchor_residual) > 0.25)
      r.hints.push_back(
          "cam " + std::to_string(c) + ": its messages arrive " +
          std::to_string(static_cast<int>(std::lround(100 * std::fabs(s.anchor_residual)))) +
          " % of a frame period off the others' (latency?): frames may be grouped one trigger "
          "off; with PTP/NTP-synchronized boards use --sync-clock board");
  }
  // Vision graph: pairs with enough common frames.
  std::vector<int> parent(m);
  std::iota(parent.begin(), parent.end(), 0);
  for (int i = 0; i < m; ++i)
    for (int j = i + 1; j < m; ++j)
      if (stats_.pair_frames(i, j) >= opt_.min_pair_frames)
        parent[Find(&parent, i)] = Find(&parent, j);
  std::vector<int> roots;
  for (int i = 0; i < m; ++i) roots.push_back(Find(&parent, i));
  std::sort(roots.begin(), roots.end());
  r.graph_components = static_cast<int>(std::unique(roots.begin(), roots.end()) - roots.begin());
  if (r.graph_components > 1 && !opt_.triangle) {
    // The best pair across the split: where the wand should go next.
    int bi = -1, bj = -1, best = -1;
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < m; ++j)
        if (Find(&parent, i) != Find(&parent, j) && stats_.pair_frames(i, j) > best) {
          best = stats_.pair_frames(i, j);
          bi = i;
          bj = j;
        }
    if (bi >= 0)
      r.hints.push_back("vision graph: " + std::to_string(r.graph_components) +
                        " parts; wave where cam " + std::to_string(bi) + " and cam " +
                        std::to_string(bj) + " both see the wand (" + std::to_string(best) + "/" +
                        std::to_string(opt_.min_pair_frames) + " common frames)");
  }
  r.ready =
      m > 0 && std::all_of(r.camera_ready.begin(), r.camera_ready.end(), [](bool b) { return b; });
  if (!opt_.triangle) r.ready = r.ready && r.graph_components == 1;
  if (!stats_.input.without_camera_file.empty()) {
    r.ready = false;
    r.hints.insert(r.hints.begin(), MissingCameraFilesHint(stats_.input));
  }
  return r;
}

void CapturePipeline::BuildDataset(Dataset* out) const {
  out->cameras = cameras_;
  out->wand = wand_;
  out->has_time = opt_.unsynchronized;
  int64_t first = 0;
  if (!blobs_.empty() && !opt_.unsynchronized) {  // (free-running: each camera's own counter)
    first = blobs_[0].frame;
    for (const auto& b : blobs_) first = std::min(first, b.frame);
  }
  std::vector<BlobObservation> rows = blobs_;
  for (auto& b : rows) b.frame -= first;
  SortByCameraFrame(&rows);
  if (opt_.triangle) {
    out->has_triangle = true;
    out->triangle = opt_.triangle_spec;
    out->triangle_blobs = std::move(rows);
  } else {
    out->blobs = std::move(rows);
  }
}

bool RunCapture(const CaptureRun& run, const std::vector<Camera>& cameras,
                CapturePipeline* pipeline, std::string* error) {
  LcmInput input;
  int64_t first_recv = 0;
  bool log_done = false;  // a log's duration reached (in log time, exactly)
  const int64_t duration_us = static_cast<int64_t>(run.duration_s * 1e6);
  input.on_frame = [&](const CameraFrame& f) {
    if (first_recv == 0) first_recv = f.recv_us;
    if (!run.live && duration_us > 0 && f.recv_us - first_recv >= duration_us) log_done = true;
    if (log_done) return;
    pipeline->OnFrame(f);
  };
  LcmInputOptions io;
  io.url = run.url;
  io.keep_log_path = run.keep_log_path;
  if (!input.Open(io, cameras, error)) return false;
  // The live clock (monotonic): the same clock as live receive times.
  const int64_t start = LiveClockUs();
  int64_t last_refresh = 0;
  bool lcm_failed = false;
  for (;;) {
    if (run.stop && run.stop->load()) {
      // Ctrl-C: keep what has already arrived. Messages LCM still holds
      // (a busy host lags behind the edges) are handled before finishing.
      for (int i = 0; i < 100000 && input.Poll(0) > 0; ++i) {
      }
      break;
    }
    const int r = input.Poll(run.live ? 20 : 0);
    const int64_t now = LiveClockUs();
    if (r < 0) {
      lcm_failed = run.live;
      break;
    }
    // The host clock may only close frames when the input is idle: while
    // messages are still queued (a busy host falls behind), their receive
    // times (LCM's recv_utime) drive the reorder window, and closing frames
    // by the wall clock would turn queued on-time messages into "late" ones.
    if (run.live && r == 0) pipeline->Advance(now);
    if (log_done || (run.live && duration_us > 0 && now - start >= duration_us)) break;
    if (run.on_refresh && now - last_refresh >= static_cast<int64_t>(run.refresh_s * 1e6)) {
      last_refresh = now;
      pipeline->UpdateClocks();
      pipeline->mutable_stats()->input = input.stats();
      pipeline->mutable_stats()->edges = input.statuses();
      run.on_refresh(*pipeline);
    }
  }
  pipeline->Finish();
  pipeline->mutable_stats()->input = input.stats();
  pipeline->mutable_stats()->edges = input.statuses();
  std::string close_error;
  if (!input.Close(&close_error)) {
    *error = close_error;
    return false;
  }
  if (lcm_failed) {
    *error = "LCM failed while receiving from '" + run.url + "'";
    return false;
  }
  return true;
}

bool DatasetFromLog(const std::string& log_path, const std::vector<Camera>& cameras,
                    const WandSpec& wand, Dataset* out, CaptureStats* stats, std::string* error) {
  return DatasetFromLog(log_path, cameras, wand, CaptureOptions{}, out, stats, error);
}

bool DatasetFromLog(const std::string& log_path, const std::vector<Camera>& cameras,
                    const WandSpec& wand, const CaptureOptions& options, Dataset* out,
                    CaptureStats* stats, std::string* error) {
  if (!FileExists(log_path)) {
    *error = log_path + ": no such log";
    return false;
  }
  CapturePipeline pipeline(cameras, wand, options);
  CaptureRun run;
  run.url = LogUrl(log_path);
  run.live = false;
  if (!RunCapture(run, cameras, &pipeline, error)) return false;
  if (stats) *stats = pipeline.stats();
  if (pipeline.stats().input.blob_lists == 0) {
    const InputStats& in = pipeline.stats().input;
    *error = log_path + ": no valid vsn.blob_list_t message (" + std::to_string(in.messages) +
             " messages, " + std::to_string(in.Bad()) + " bad" +
             (in.last_bad.empty() ? "" : ", last: " + in.last_bad) + ")";
    return false;
  }
  pipeline.BuildDataset(out);
  return true;
}

namespace {
std::string Fmt(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string Fmt(const char* fmt, ...) {
  char buf[512];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(buf, sizeof(buf), fmt, ap);
  va_end(ap);
  return buf;
}
char CellChar(int n) {
  return n == 0 ? '.' : n < 5 ? 'o' : '#';
}
}  // namespace

std::string SummaryLine(const CaptureStats& s) {
  int64_t dropped = 0, dup = 0, late = 0;
  for (const auto& c : s.cameras) {
    dropped += c.dropped;
    dup += c.duplicates;
    late += c.late;
  }
  const std::string damage = LogDamageText(s.input);
  const std::string frames =
      s.free_running
          ? Fmt("camera-frames with blobs %lld (free-running)", static_cast<long long>(s.frames))
          : Fmt("frames %lld (complete %lld)", static_cast<long long>(s.sync.frames),
                static_cast<long long>(s.sync.complete_frames));
  return Fmt("%s, wand frames %lld, blobs %lld; messages %lld, bad %lld, "
             "dropped %lld, duplicates %lld, late %lld%s%s",
             frames.c_str(), static_cast<long long>(s.wand_frames), static_cast<long long>(s.blobs),
             static_cast<long long>(s.input.messages), static_cast<long long>(s.input.Bad()),
             static_cast<long long>(dropped), static_cast<long long>(dup),
             static_cast<long long>(late), damage.empty() ? "" : "; ", damage.c_str()) +
         (s.input.without_camera_file.empty()
              ? ""
              : "; publishing without a camera file: " + CamerasWithoutFile(s.input));
}

std::string RenderProgress(const CaptureStats& s, const Readiness& r, const CaptureOptions& opt) {
  std::ostringstream o;
  const int m = static_cast<int>(s.progress.size());
  const char* what = opt.triangle ? "triangle" : "wand";
  o << Fmt("vsncal capture (%s)   frames %lld   %s frames %lld   messages %lld   bad %lld   %s\n",
           what, static_cast<long long>(s.sync.frames), what, static_cast<long long>(s.wand_frames),
           static_cast<long long>(s.input.messages), static_cast<long long>(s.input.Bad()),
           r.ready ? "READY TO CALIBRATE" : "keep waving");
  if (!s.input.without_camera_file.empty())
    o << "  PUBLISHING WITHOUT A CAMERA FILE: " << CamerasWithoutFile(s.input) << "\n";
  if (s.input.Bad() > 0) o << "  last bad message: " << s.input.last_bad << "\n";
  o << Fmt("\n cam   frames  %8s  cover  ready   dropped  dup  late  clock offset   drift\n", what);
  for (int c = 0; c < m; ++c) {
    const CameraProgress& p = s.progress[c];
    o << Fmt(" %3d %8lld %9lld  %4d%%  %-5s", c, static_cast<long long>(p.frames),
             static_cast<long long>(p.wand_frames),
             static_cast<int>(std::lround(100 * p.Coverage())),
             c < static_cast<int>(r.camera_ready.size()) && r.camera_ready[c] ? "yes" : "no");
    if (c < static_cast<int>(s.cameras.size())) {
      const CameraSyncState& k = s.cameras[c];
      o << Fmt("  %8lld %4lld %5lld", static_cast<long long>(k.dropped),
               static_cast<long long>(k.duplicates), static_cast<long long>(k.late));
      if (k.clock_fit) o << Fmt("  %+10.3f ms %+7.1f ppm", k.clock_offset_us / 1000.0, k.drift_ppm);
    }
    o << "\n";
  }
  // Coverage grids, side by side ('.' empty, 'o' a few markers, '#' many).
  const int per_band = std::max(1, 72 / (opt.grid_cols + 3));
  for (int b0 = 0; b0 < m; b0 += per_band) {
    const int b1 = std::min(m, b0 + per_band);
    o << "\n";
    for (int c = b0; c < b1; ++c) o << Fmt(" cam%-*d", opt.grid_cols + 2 - 4 + 1, c);
    o << "\n";
    for (int gy = 0; gy < opt.grid_rows; ++gy) {
      for (int c = b0; c < b1; ++c) {
        o << " |";
        for (int gx = 0; gx < opt.grid_cols; ++gx)
          o << CellChar(s.progress[c].cells[gy * opt.grid_cols + gx]);
        o << "|";
      }
      o << "\n";
    }
  }
  if (!opt.triangle && m >= 2 && s.pair_frames.rows() == m) {
    o << "\n common " << what << " frames per pair (need " << opt.min_pair_frames << ")\n     ";
    const int shown = std::min(m, 16);
    for (int j = 0; j < shown; ++j) o << Fmt("%6d", j);
    o << "\n";
    for (int i = 0; i < shown; ++i) {
      o << Fmt(" %3d ", i);
      for (int j = 0; j < shown; ++j) {
        if (j == i) {
          o << "     -";
        } else {
          const int n = s.pair_frames(i, j);
          o << (n >= 100000 ? Fmt("%5dk", n / 1000) : Fmt("%6d", n));
        }
      }
      o << "\n";
    }
    if (m > shown) o << " (" << m - shown << " more cameras not shown)\n";
    o << " vision graph: " << r.graph_components << " connected part"
      << (r.graph_components == 1 ? "" : "s") << "\n";
  }
  o << "\n";
  static const char* kState[] = {"streaming", "reconnecting", "stopped"};
  for (size_t c = 0; c < s.edges.size(); ++c) {
    const EdgeStatus& e = s.edges[c];
    if (!e.seen || (e.state == 0 && e.message.empty())) continue;
    o << Fmt(" edge %zu: %s, %.1f fps, %lld errors%s%s\n", c,
             e.state >= 0 && e.state <= 2 ? kState[e.state] : "unknown state", e.fps,
             static_cast<long long>(e.errors), e.message.empty() ? "" : ": ", e.message.c_str());
  }
  for (const auto& h : r.hints) o << " " << h << "\n";
  if (r.ready) o << " every camera and the vision graph have enough: Ctrl-C to stop and save\n";
  return o.str();
}

}  // namespace vsn
