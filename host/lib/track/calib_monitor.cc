// Calibration monitoring while tracking; see calib_monitor.h.
#include "host/lib/track/calib_monitor.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include "host/lib/estimators/resection.h"

namespace vsn {

namespace {

constexpr double kGate = 4.0;  // |w| beyond this: an outlier (w clipped to it)
const double kGateTail = std::exp(-0.5 * kGate * kGate);  // P(|w| > kGate | H0) = e^-8
constexpr double kStrayTauS = 60;  // the stray blobs' counts are forgotten with this (s)
// Decisions at the end of suspect / recovering: p = 1e-6 per test.
const double kOffsetChi2 = 2 * std::log(1e6);  // chi^2(2) upper 1e-6 point
constexpr double kScaleZ = 4.75;               // normal upper 1e-6 point
constexpr int kMinDecisionSamples = 10;
constexpr int kLooBudget = 24;      // leave-one-out triangulations per frame (all cameras)
constexpr size_t kMaxPairs = 1000;  // pairs kept for the re-estimation (a uniform sample)
constexpr size_t kRansacPairs = 300;

// Page's CUSUM increment: the log-likelihood ratio of Exp(theta) against
// Exp(1) for an Exp(1) variable e under H0.
double Llr(double e, double theta) {
  return -std::log(theta) + e * (1 - 1 / theta);
}

}  // namespace

const char* CalibStateName(CalibState s) {
  switch (s) {
    case CalibState::kOk:
      return "ok";
    case CalibState::kSuspect:
      return "suspect";
    case CalibState::kBumped:
      return "bumped";
    case CalibState::kRecovering:
      return "recovering";
    case CalibState::kUnused:
      break;
  }
  return "unused";
}

CalibMonitor::CalibMonitor(Tracker* tracker, const CalibrationResult& calib,
                           const CalibMonitorOptions& options)
    : tracker_(tracker), calib_(calib), opt_(options) {
  const int M = tracker_->num_cameras();
  cams_status_.resize(M);
  cams_.resize(M);
  for (int c = 0; c < M; ++c)
    cams_status_[c].state = tracker_->usable(c) ? CalibState::kOk : CalibState::kUnused;
  sigma_ = opt_.sigma_px > 0 ? opt_.sigma_px : (calib.sigma_px > 0 ? calib.sigma_px : 0.0);
  const double arl0 =
      3600.0 * std::max(opt_.fps, 1.0) / std::max(opt_.false_alarms_per_hour, 1e-12);
  h_offset_ = std::log(3 * arl0);
  h_scale_ = std::log(3.0 * kMaxSamples * arl0);
  h_outlier_ = h_scale_;
  pose_version_.assign(M, 0);
  if (opt_.refine_continuously) {
    std::vector<Camera> cams;
    std::vector<Eigen::Vector3d> centres;
    std::vector<char> in_gauge;
    for (int c = 0; c < M; ++c) {
      cams.push_back(tracker_->camera(c));
      centres.push_back(tracker_->pose(c).Center());
      in_gauge.push_back(tracker_->usable(c) ? 1 : 0);
    }
    refiner_ = std::make_unique<CalibRefiner>(cams, centres, in_gauge, opt_.refine);
  }
}

bool CalibMonitor::Whiten(int c, const Eigen::Vector3d& X, const Eigen::Matrix3d& cov,
                          const Eigen::Vector2d& uv, Sample* s) const {
  Eigen::Vector2d r;
  Eigen::Matrix<double, 2, 3> J;
  if (!tracker_->Residual(c, X, uv, &r, &J)) return false;
  const Eigen::Matrix2d S = Eigen::Matrix2d::Identity() + J * cov * J.transpose();
  const Eigen::LLT<Eigen::Matrix2d> llt(S);
  if (llt.info() != Eigen::Success) return false;
  Eigen::Vector2d w = llt.matrixL().solve(r) / (sigma_ > 0 ? sigma_ : 1.0);
  if (!w.allFinite()) return false;
  s->outlier = sigma_ > 0 && w.norm() > kGate;
  if (s->outlier) w *= kGate / w.norm();
  s->r = r;
  s->w = w;
  s->found = true;
  return true;
}

int CalibMonitor::NearestBlob(int c, const Eigen::Vector2d& pred,
                              const std::vector<Eigen::Vector2d>& blobs,
                              const std::vector<Eigen::Vector2d>& others) const {
  (void)c;
  int best = -1;
  double d1 = opt_.search_gate_px * opt_.search_gate_px, d2 = 1e300;
  for (size_t b = 0; b < blobs.size(); ++b) {
    const double d = (blobs[b] - pred).squaredNorm();
    if (d < d1) {
      d2 = d1;
      d1 = d;
      best = static_cast<int>(b);
    } else if (d < d2) {
      d2 = d;
    }
  }
  if (best < 0 || d2 < 2.25 * d1) return -1;  // the second nearest must be 1.5x as far
  // Mutual: no other marker's projection is nearer to that blob.
  for (const Eigen::Vector2d& o : others)
    if ((o - pred).squaredNorm() > 1e-12 && (blobs[best] - o).squaredNorm() < d1) return -1;
  return best;
}

void CalibMonitor::Residuals(int c, const TrackFrame& frame, const std::vector<uint8_t>& present,
                             const std::vector<std::vector<Eigen::Vector2d>>& uv, int max_loo,
                             std::vector<Sample>* out, std::vector<Pair>* pairs) {
  out->clear();
  if (c >= static_cast<int>(present.size()) || !present[c] || c >= static_cast<int>(uv.size()))
    return;
  const Eigen::Vector2d shift = cams_[c].shift;
  // Where every marker falls in c (shifted by the expected residual).
  std::vector<Eigen::Vector2d> proj;
  for (const TrackedMarker& m : frame.markers) {
    Eigen::Vector2d p;
    if (tracker_->Project(c, m.position, &p)) proj.push_back(p - shift);
  }
  CountStray(c, proj, uv[c]);
  std::vector<PointObservation> obs;
  std::vector<int> kept;
  // The leave-one-out triangulations are the cost: at most max_loo per
  // camera and frame, starting at a marker that rotates with the trigger.
  int loo = 0;
  const size_t nm = frame.markers.size();
  const size_t first = nm ? static_cast<size_t>(frame.trigger + c) % nm : 0;
  for (size_t mi = 0; mi < nm; ++mi) {
    const TrackedMarker& m = frame.markers[(first + mi) % nm];
    const bool full = static_cast<int>(out->size()) >= kMaxSamples;  // attempts in the tests
    if (full && !pairs) break;
    const auto it = std::find(m.cameras.begin(), m.cameras.end(), c);
    Sample s;
    if (it != m.cameras.end()) {
      // c took part: the point again without it.
      if (m.cameras.size() < 3 || loo >= max_loo || (full && !pairs)) continue;
      loo++;
      obs.clear();
      for (size_t k = 0; k < m.cameras.size(); ++k) {
        if (m.cameras[k] == c) continue;
        PointObservation o;
        o.camera = m.cameras[k];
        o.uv = m.uv[k];
        if (!tracker_->Ray(o.camera, o.uv, &o.ray)) continue;
        obs.push_back(o);
      }
      Eigen::Vector3d X;
      Eigen::Matrix3d cov;
      double rms;
      if (!tracker_->Triangulate(obs, &X, &rms, &cov, &kept)) continue;
      const Eigen::Vector2d& uvc = m.uv[it - m.cameras.begin()];
      if (pairs) pairs->push_back({X, uvc, cov});
      if (!full && Whiten(c, X, cov, uvc, &s)) out->push_back(s);
      continue;
    }
    // c did not take part: its blob near the point's projection (an attempt
    // whether or not one is found).
    if (m.cameras.size() < 2) continue;
    Eigen::Vector2d p;
    if (!tracker_->Project(c, m.position, &p)) continue;
    const int b = NearestBlob(c, p - shift, uv[c], proj);
    if (b >= 0 && pairs) pairs->push_back({m.position, uv[c][b], m.cov_per_px2});
    if (full) continue;
    if (b < 0 || !Whiten(c, m.position, m.cov_per_px2, uv[c][b], &s)) s = Sample();
    out->push_back(s);
  }
}

void CalibMonitor::CountStray(int c, const std::vector<Eigen::Vector2d>& proj,
                              const std::vector<Eigen::Vector2d>& blobs) {
  // The blobs no marker can explain, over the image outside the markers'
  // search discs: the spurious blobs' density (see the header).
  Cam& k = cams_[c];
  const Camera& camera = tracker_->camera(c);
  const double R2 = opt_.search_gate_px * opt_.search_gate_px;
  const double image = static_cast<double>(camera.width) * camera.height;
  if (!(image > 0)) return;
  int stray = 0;
  for (const Eigen::Vector2d& b : blobs) {
    bool near = false;
    for (const Eigen::Vector2d& p : proj)
      if ((b - p).squaredNorm() < R2) {
        near = true;
        break;
      }
    stray += near ? 0 : 1;
  }
  const double area = std::max(0.5 * image, image - static_cast<double>(proj.size()) * M_PI * R2);
  const double keep = std::exp(-1.0 / (kStrayTauS * std::max(opt_.fps, 1.0)));
  k.stray = keep * k.stray + stray;
  k.stray_area = keep * k.stray_area + area;
}

double CalibMonitor::OutlierP0(const Cam& k) const {
  // Poisson upper bound of the stray density (about 3 sd), then the chance
  // that one falls within the search gate of a projection.
  if (!(k.stray_area > 0)) return 1.0;
  const double lambda = (k.stray + 3 * std::sqrt(k.stray) + 3) / k.stray_area;
  return std::min(1.0, kGateTail + lambda * M_PI * opt_.search_gate_px * opt_.search_gate_px);
}

void CalibMonitor::Accumulate(Cam* k, const std::vector<Sample>& samples) {
  for (const Sample& s : samples) {
    k->attempts++;
    if (!s.found) continue;
    k->n_found++;
    k->sum_r += s.r;
    if (s.outlier) {
      k->outliers++;
      continue;
    }
    k->n++;
    k->sum_w += s.w;
    k->sum_w2 += s.w.squaredNorm();
  }
}

void CalibMonitor::AddPairs(Cam* k, const std::vector<Pair>& pairs) {
  // A uniform sample (reservoir) of all the pairs since the bump: the
  // points spread over the image as the markers moved, not only the latest.
  for (const Pair& p : pairs) {
    k->seen++;
    if (k->pairs.size() < kMaxPairs) {
      k->pairs.push_back(p);
      continue;
    }
    k->lcg = k->lcg * 6364136223846793005ULL + 1442695040888963407ULL;
    const uint64_t j = (k->lcg >> 11) % static_cast<uint64_t>(k->seen);
    if (j < kMaxPairs) k->pairs[j] = p;
  }
}

bool CalibMonitor::Significant(const Cam& k) const {
  if (k.n > 0) {
    const double N = static_cast<double>(k.n);
    if (k.sum_w.squaredNorm() / N > kOffsetChi2 || (k.sum_w2 - 2 * N) / std::sqrt(4 * N) > kScaleZ)
      return true;
  }
  // The outliers: P(Binomial(A, p0) >= O) <= exp(-A KL(O/A || p0)) (Chernoff).
  if (k.attempts <= 0 || k.outliers <= 0) return false;
  const double A = static_cast<double>(k.attempts), q = static_cast<double>(k.outliers) / A;
  const double p0 = OutlierP0(k);
  if (!(q > p0) || p0 >= 1) return false;
  const double kl = q * std::log(q / p0) + (q < 1 ? (1 - q) * std::log((1 - q) / (1 - p0)) : 0.0);
  return A * kl > std::log(1e6);
}

void CalibMonitor::SetState(int c, CalibState s, int64_t trigger, int64_t t_us) {
  CameraCalibStatus& st = cams_status_[c];
  CalibEvent e;
  e.trigger = trigger;
  e.t_us = t_us;
  e.camera = c;
  e.from = st.state;
  e.to = s;
  if (s == CalibState::kRecovering) {
    e.correction_deg = st.correction_deg;
    e.correction_mm = st.correction_mm;
  }
  history_.push_back(e);
  st.state = s;
  st.state_since_us = t_us;
  st.state_since_trigger = trigger;
  Cam& k = cams_[c];
  k.n = k.n_found = k.attempts = k.outliers = 0;
  k.sum_w.setZero();
  k.sum_r.setZero();
  k.sum_w2 = 0;
  if (s == CalibState::kOk) st.cusum_offset = st.cusum_scale = st.cusum_outlier = 0;
}

void CalibMonitor::Learn(const std::vector<double>& q) {
  std::vector<double> v = q;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  // r^T S^-1 r / sigma^2 is chi^2(2): its median is 2 ln 2.
  const double med = v[v.size() / 2];
  if (med > 0) sigma_ = std::sqrt(med / (2 * std::log(2.0)));
}

bool CalibMonitor::Recover(int c, bool refit) {
  Cam& k = cams_[c];
  CameraCalibStatus& st = cams_status_[c];
  const Camera& camera = tracker_->camera(c);
  const double sigma = sigma_ > 0 ? sigma_ : 1.0;
  ResectionOptions ro;
  ro.threshold_px = std::max(2.0, 6 * sigma);
  ro.max_trials = 300;
  Rigid3d pose = tracker_->pose(c);
  if (!refit) {
    std::vector<Eigen::Vector3d> X;
    std::vector<Eigen::Vector2d> uv;
    const size_t step = std::max<size_t>(1, k.pairs.size() / kRansacPairs);
    for (size_t i = 0; i < k.pairs.size(); i += step) {
      X.push_back(k.pairs[i].X);
      uv.push_back(k.pairs[i].uv);
    }
    if (!ResectCamera(camera, X, uv, ro, &pose)) {
      k.pairs.erase(k.pairs.begin(), k.pairs.begin() + static_cast<long>(k.pairs.size() / 2));
      return false;
    }
  }
  // All pairs, weighted by their points' uncertainty; inliers at 5 sigma,
  // twice (RANSAC's pose, then the refined one).
  std::vector<Eigen::Vector3d> Xi;
  std::vector<Eigen::Vector2d> uvi;
  std::vector<Eigen::Matrix2d> info;
  Eigen::Matrix<double, 6, 6> cov;
  double rms = 0;
  for (int pass = 0; pass < 2; ++pass) {
    Xi.clear();
    uvi.clear();
    info.clear();
    const Eigen::Matrix3d R = pose.R();
    for (const Pair& p : k.pairs) {
      Eigen::Vector2d proj;
      Eigen::Matrix<double, 2, 3> d;
      const Eigen::Vector3d pc = pose * p.X;
      if (!(pc.z() > 0.05) || !camera.ImgFromCam(pc, &proj, &d)) continue;
      const Eigen::Matrix<double, 2, 3> Jx = d * R;
      const Eigen::Matrix2d S = Eigen::Matrix2d::Identity() + Jx * p.cov_per_px2 * Jx.transpose();
      const Eigen::Matrix2d W = S.inverse();
      const Eigen::Vector2d r = proj - p.uv;
      const double gate = pass == 0 ? std::max(ro.threshold_px, 5 * sigma) : 5 * sigma;
      if (!(r.dot(W * r) < gate * gate)) continue;
      Xi.push_back(p.X);
      uvi.push_back(p.uv);
      info.push_back(W);
    }
    if (static_cast<int>(Xi.size()) < opt_.min_resection_points / 2 ||
        !RefineCameraPose(camera, Xi, uvi, &info, &pose, &cov, &rms)) {
      if (!refit)
        k.pairs.erase(k.pairs.begin(), k.pairs.begin() + static_cast<long>(k.pairs.size() / 2));
      return false;
    }
  }
  const Rigid3d& old = k.base;  // the pose before the bump
  const Eigen::AngleAxisd dr(pose.rotation * old.rotation.conjugate());
  st.correction_deg = std::abs(dr.angle()) * 180 / M_PI;
  st.correction_mm = (pose.Center() - old.Center()).norm() * 1000;
  st.recovered_pose = pose;
  st.recovered_cov = sigma * sigma * cov;
  st.recovered_points = Xi;
  st.recovered_uv = uvi;
  if (!refit) st.recoveries++;
  tracker_->SetCameraPose(c, pose);
  pose_version_[c]++;
  k.shift.setZero();
  return true;
}

void CalibMonitor::CommitPose(int c, int64_t trigger, int64_t t_us) {
  // The new generation of the calibration.
  CameraCalibration& cc = calib_.cameras[c];
  cc.cam_from_world = tracker_->pose(c);
  const Eigen::Matrix3d Rt = cc.cam_from_world.R().transpose();
  const Eigen::Matrix3d cov_c =
      Rt * cams_status_[c].recovered_cov.bottomRightCorner<3, 3>() * Rt.transpose();
  cc.position_std = cov_c.diagonal().cwiseMax(0).cwiseSqrt();
  changed_.push_back(c);
  generation_++;
  // The recovered camera's centre holds the refinement's gauge from now on,
  // and its drift filter restarts there: recovered_cov is in (w, v) with t'
  // = exp(w) t + v, the filter's tangent (w, dt = t' - t = -[t]x w + v).
  if (refiner_) {
    refiner_->SetGaugeCentre(c, cc.cam_from_world.Center());
    const Eigen::Vector3d t = cc.cam_from_world.translation;
    Eigen::Matrix<double, 6, 6> J = Eigen::Matrix<double, 6, 6>::Identity();
    J.bottomLeftCorner<3, 3>() << 0, t.z(), -t.y(), -t.z(), 0, t.x(), t.y(), -t.x(), 0;
    refiner_->ResetCamera(c, cc.cam_from_world, J * cams_status_[c].recovered_cov * J.transpose());
  }
  if (on_change) on_change(calib_, changed_, trigger, t_us);
  changed_.clear();
}

void CalibMonitor::ApplyRefinement(const RefineResult& r, int64_t trigger, int64_t t_us) {
  if (on_refine) on_refine(r);
  if (!r.ok) return;
  const int M = tracker_->num_cameras();
  for (int c = 0; c < M && c < static_cast<int>(r.active.size()); ++c) {
    CameraCalibStatus& st = cams_status_[c];
    // Only a camera the monitor left alone since the job was taken.
    if (!r.active[c] || st.state != CalibState::kOk || cams_[c].settle_until > 0 ||
        r.versions[c] != pose_version_[c])
      continue;
    // The drift filter's estimate now against the pose in use.
    if (c >= static_cast<int>(r.filtered_poses.size())) continue;
    const Rigid3d& pose = r.filtered_poses[c];
    const Eigen::Matrix<double, 6, 6>& cov = r.filtered_cov[c];
    const Rigid3d old = tracker_->pose(c);
    if (!RefineSignificant(old, pose, cov, opt_.refine.significance_chi2))
      continue;  // within its noise: kept
    const Eigen::Matrix<double, 6, 1> d = PoseTangent(old, pose);
    tracker_->SetCameraPose(c, pose);
    pose_version_[c]++;
    CameraCalibration& cc = calib_.cameras[c];
    cc.cam_from_world = pose;
    // Centre C = -R^T t: dC = -R^T [t]x w - R^T dt.
    const Eigen::Matrix3d Rt = pose.R().transpose();
    const Eigen::Vector3d t = pose.translation;
    Eigen::Matrix3d tx;
    tx << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
    Eigen::Matrix<double, 3, 6> J;
    J << -Rt * tx, -Rt;
    cc.position_std = (J * cov * J.transpose()).diagonal().cwiseMax(0).cwiseSqrt();
    st.correction_deg = d.head<3>().norm() * 180 / M_PI;
    st.correction_mm = (pose.Center() - old.Center()).norm() * 1000;
    // Its residuals so far were against the old pose.
    st.cusum_offset = st.cusum_scale = st.cusum_outlier = 0;
    CalibEvent e;
    e.trigger = trigger;
    e.t_us = t_us;
    e.camera = c;
    e.correction_deg = st.correction_deg;
    e.correction_mm = st.correction_mm;
    e.sd_deg = std::sqrt(std::max(cov.topLeftCorner<3, 3>().trace(), 0.0)) * 180 / M_PI;
    e.refined = true;
    history_.push_back(e);
    refinements_++;
    changed_.push_back(c);
  }
  if (changed_.empty()) return;
  generation_++;
  if (on_change) on_change(calib_, changed_, trigger, t_us);
  changed_.clear();
}

void CalibMonitor::Process(const TrackFrame& frame, const std::vector<uint8_t>& present,
                           const std::vector<std::vector<Eigen::Vector2d>>& uv, int64_t t_us) {
  const int M = tracker_->num_cameras();
  const int64_t trigger = frame.trigger;
  if (t_us == 0) t_us = static_cast<int64_t>(static_cast<double>(trigger) * 1e6 / opt_.fps);
  frames_++;
  const double fps = std::max(opt_.fps, 1.0);
  const int64_t window = std::max<int64_t>(1, std::llround(opt_.window_s * fps));
  bool changed = false;
  std::vector<Sample> samples;
  std::vector<Pair> new_pairs;
  int cameras_on = 0;
  for (int c = 0; c < M; ++c) cameras_on += cams_status_[c].state != CalibState::kUnused;
  const int max_loo = std::max(1, kLooBudget / std::max(1, cameras_on));
  int alarm = -1;
  double alarm_score = 0;
  std::vector<Sample> alarm_samples;
  for (int c = 0; c < M; ++c) {
    CameraCalibStatus& st = cams_status_[c];
    if (st.state == CalibState::kUnused) continue;
    Cam& k = cams_[c];
    const bool bumped = st.state == CalibState::kBumped || st.state == CalibState::kRecovering ||
                        (st.state == CalibState::kOk && k.settle_until > trigger);
    new_pairs.clear();
    Residuals(c, frame, present, uv, max_loo, &samples, bumped ? &new_pairs : nullptr);
    // The window of the reported statistics.
    WindowFrame wf{trigger, 0, Eigen::Vector2d::Zero(), 0};
    for (const Sample& s : samples) {
      if (!s.found) continue;
      wf.n++;
      wf.sum_r += s.r;
      wf.sum_r2 += s.r.squaredNorm();
    }
    if (wf.n > 0) k.window.push_back(wf);
    size_t drop = 0;
    while (drop < k.window.size() && k.window[drop].trigger <= trigger - window) drop++;
    k.window.erase(k.window.begin(), k.window.begin() + static_cast<long>(drop));
    int n = 0;
    Eigen::Vector2d sr = Eigen::Vector2d::Zero();
    double sr2 = 0;
    for (const WindowFrame& f : k.window) n += f.n, sr += f.sum_r, sr2 += f.sum_r2;
    st.samples = n;
    st.rms_px = n ? std::sqrt(sr2 / n) : -1;
    st.offset = n ? Eigen::Vector2d(sr / n) : Eigen::Vector2d::Zero();
    st.offset_px = n ? st.offset.norm() : -1;

    if (sigma_ <= 0) {  // learning sigma: the residuals' q with sigma = 1
      for (const Sample& s : samples)
        if (s.found) learn_q_.push_back(s.w.squaredNorm());
      continue;
    }
    st.outlier_p0 = OutlierP0(k);
    const int64_t since = trigger - st.state_since_trigger;
    switch (st.state) {
      case CalibState::kOk: {
        if (k.settle_until > 0) {  // recovered: refined once more on more of the image
          AddPairs(&k, new_pairs);
          if (trigger >= k.settle_until) {
            k.settle_until = 0;
            if (Recover(c, true)) {
              CommitPose(c, trigger, t_us);
              changed = true;
            }
            k.pairs.clear();
            k.seen = 0;
          }
        }
        if (samples.empty()) break;
        // The inliers' Gaussian tests; every attempt in the outlier test.
        const double p0 = st.outlier_p0, p1 = opt_.design_outlier_rate;
        const bool outlier_test = p0 < p1;
        const double l_out = outlier_test ? std::log(p1 / p0) : 0.0;
        const double l_in = outlier_test ? std::log((1 - p1) / (1 - p0)) : 0.0;
        Eigen::Vector2d sw = Eigen::Vector2d::Zero();
        int inliers = 0;
        for (const Sample& s : samples) {
          if (outlier_test)
            st.cusum_outlier = std::max(0.0, st.cusum_outlier + (s.outlier ? l_out : l_in));
          if (!s.found || s.outlier) continue;
          inliers++;
          sw += s.w;
          st.cusum_scale =
              std::max(0.0, st.cusum_scale + Llr(0.5 * s.w.squaredNorm(), opt_.design_theta));
        }
        if (inliers > 0) {
          const double y = sw.squaredNorm() / inliers;
          st.cusum_offset = std::max(0.0, st.cusum_offset + Llr(0.5 * y, opt_.design_theta));
        }
        const double score = std::max({st.cusum_offset / h_offset_, st.cusum_scale / h_scale_,
                                       st.cusum_outlier / h_outlier_});
        if (score >= 1 && k.settle_until > trigger) {
          // Settling after a recovery: the pose is refitted on the pairs so
          // far (more of the image than at the recovery), not flagged again.
          if (Recover(c, true)) CommitPose(c, trigger, t_us);
          st.cusum_offset = st.cusum_scale = st.cusum_outlier = 0;
          changed = true;
          break;
        }
        if (score >= 1 && score > alarm_score) {  // the strongest alarm of the frame
          alarm = c;
          alarm_score = score;
          alarm_samples = samples;
        }
        break;
      }
      case CalibState::kSuspect:
        Accumulate(&k, samples);
        if (since >= std::llround(opt_.confirm_s * fps) && k.n_found >= kMinDecisionSamples) {
          if (Significant(k)) {
            k.shift = k.n_found ? Eigen::Vector2d(k.sum_r / static_cast<double>(k.n_found))
                                : Eigen::Vector2d::Zero();
            k.pairs.clear();
            k.seen = 0;
            k.base = tracker_->pose(c);
            SetState(c, CalibState::kBumped, trigger, t_us);
          } else {
            tracker_->SetCameraEnabled(c, true);
            SetState(c, CalibState::kOk, trigger, t_us);
          }
          changed = true;
        }
        break;
      case CalibState::kBumped:
        AddPairs(&k, new_pairs);
        if (since >= std::llround(opt_.collect_s * fps) &&
            static_cast<int>(k.pairs.size()) >= opt_.min_resection_points && Recover(c, false)) {
          SetState(c, CalibState::kRecovering, trigger, t_us);
          changed = true;
        }
        break;
      case CalibState::kRecovering:
        Accumulate(&k, samples);
        AddPairs(&k, new_pairs);
        if (since >= std::llround(opt_.verify_s * fps) && k.n_found >= kMinDecisionSamples) {
          if (Significant(k)) {
            // Still off: back to collecting (the pairs so far stay: the camera has not moved).
            k.shift = k.n_found ? Eigen::Vector2d(k.sum_r / static_cast<double>(k.n_found))
                                : Eigen::Vector2d::Zero();
            SetState(c, CalibState::kBumped, trigger, t_us);
          } else {
            Recover(c, true);  // the final fit on all the pairs (else the verified pose stands)
            k.settle_until = trigger + std::llround(opt_.settle_s * fps);
            tracker_->SetCameraEnabled(c, true);
            SetState(c, CalibState::kOk, trigger, t_us);
            CommitPose(c, trigger, t_us);
          }
          changed = true;
        }
        break;
      case CalibState::kUnused:
        break;
    }
  }
  // A camera whose pose changed biases the points it takes part in, and so
  // the other cameras' residuals: of the cameras alarming in a frame only the
  // strongest goes to suspect (and out of triangulation at once); the
  // others' CUSUMs restart (a second moved camera alarms again, unbiased).
  if (alarm >= 0) {
    for (int c = 0; c < M; ++c)
      if (cams_status_[c].state == CalibState::kOk && c != alarm)
        cams_status_[c].cusum_offset = cams_status_[c].cusum_scale = cams_status_[c].cusum_outlier =
            0;
    tracker_->SetCameraEnabled(alarm, false);
    SetState(alarm, CalibState::kSuspect, trigger, t_us);
    Accumulate(&cams_[alarm], alarm_samples);
    changed = true;
  }
  if (sigma_ <= 0) {
    learn_frames_++;
    if (learn_frames_ >= std::llround(opt_.learn_s * fps) && learn_q_.size() >= 200) {
      Learn(learn_q_);
      learn_q_.clear();
      learn_q_.shrink_to_fit();
    }
  }
  if (refiner_ && sigma_ > 0) {
    // The sliding window of the ok cameras' markers; a job's result when due.
    std::vector<char> use(M, 0);
    for (int c = 0; c < M; ++c)
      use[c] = cams_status_[c].state == CalibState::kOk && cams_[c].settle_until == 0 &&
               tracker_->enabled(c);
    refiner_->Add(frame, use, t_us);
    std::vector<Rigid3d> poses(M);
    for (int c = 0; c < M; ++c) poses[c] = tracker_->pose(c);
    RefineResult rr;
    if (refiner_->Step(trigger, t_us, poses, pose_version_, sigma_, &rr)) {
      const size_t before = history_.size();
      ApplyRefinement(rr, trigger, t_us);
      changed = changed || history_.size() != before;
    }
  }
  bool tick = false;
  if (last_tick_us_ < 0) {
    last_tick_us_ = t_us;
  } else if (t_us - last_tick_us_ >= 1000000) {
    last_tick_us_ += (t_us - last_tick_us_) / 1000000 * 1000000;
    tick = true;
  }
  if ((tick || changed) && on_status) on_status(cams_status_, trigger, t_us, tick);
}

}  // namespace vsn
