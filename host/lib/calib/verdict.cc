// The verdict of a calibration (verdict.h).
#include "host/lib/calib/verdict.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>

#include "host/lib/optim/bundle.h"
#include "host/lib/calib/coverage.h"
#include "host/lib/calib/metrics.h"
#include "host/lib/optim/standardized_residuals.h"
#include "host/lib/util/statistics.h"

namespace vsn {

namespace {

constexpr double kPositionSigmaRatio = 4.0;  // see JudgePositionSigma
constexpr int kMinBlindWands = 10;           // see JudgeCoverage
constexpr double kMinBlindFraction = 0.1;    // ... of the grid

// Sets camera c's verdict to warn with `next` unless it already has one.
void Warn(CalibrationResult* R, int c, const std::string& next) {
  if (R->verdict[c] != "pass") return;
  R->verdict[c] = "warn";
  R->next_step[c] = next;
}

// Per camera, the wand frames it sees triangulated freely (from the cameras
// that did not fail) against the wand's length, relative to each frame's own
// predicted standard deviation (the pixel noise through the triangulation):
// k = sqrt(mean (error / sd)^2) is ~1 when the camera's model and pose fit.
// Warns when k is significant for its count (chi-square, z > 5), and
// practically large: over 1.5, and 1.25x the median camera's (a bad camera
// raises its partners' frames too; the worst stands out).
void JudgeWandLength(const Dataset& ds, CalibrationResult* R) {
  const int m = R->num_cameras;
  const double sigma = R->sigma_px > 0 ? R->sigma_px : R->reprojection_rms_coord;
  if (sigma <= 0 || R->state.frames.empty()) return;
  std::vector<char> use(m, 0);
  for (int c = 0; c < m; ++c) use[c] = R->cameras[c].calibrated && R->verdict[c] != "fail";
  const double L = ds.wand.Length();
  std::vector<double> chi2(m, 0), sum_e(m, 0), sum_e2(m, 0), sum_sd2(m, 0);
  std::vector<int> n(m, 0);
  for (const WandLengthError& e : WandLengthErrors(R->state, L, sigma, use)) {
    if (e.predicted_sd <= 0) continue;
    const double z = e.error / e.predicted_sd;
    for (int c : e.cameras) {
      chi2[c] += z * z;
      sum_e[c] += e.error;
      sum_e2[c] += e.error * e.error;
      sum_sd2[c] += e.predicted_sd * e.predicted_sd;
      ++n[c];
    }
  }
  std::vector<double> k(m, 0), ks;
  for (int c = 0; c < m; ++c)
    if (use[c] && n[c] >= 20) {
      k[c] = std::sqrt(chi2[c] / n[c]);
      ks.push_back(k[c]);
    }
  const double med_k = Median(ks);
  char buf[320];
  for (int c = 0; c < m; ++c) {
    if (!use[c] || n[c] < 20 || ks.size() < 3) continue;
    const double zc = (k[c] * k[c] - 1) * std::sqrt(n[c] / 2.0);
    if (zc > 5 && k[c] > 1.5 && k[c] > 1.25 * med_k) {
      std::snprintf(buf, sizeof buf,
                    "wand length off by %.1f mm RMS (mean %+.1f mm) in the %d frames it sees, "
                    "%.1fx its predicted %.1f mm: re-check its intrinsics (cameras/cam%d.yaml)",
                    1e3 * std::sqrt(sum_e2[c] / n[c]), 1e3 * sum_e[c] / n[c], n[c], k[c],
                    1e3 * std::sqrt(sum_sd2[c] / n[c]), c);
      Warn(R, c, buf);
    }
  }
}

// Per camera, the standard deviation of its centre (|position_std|, from the
// covariance) against the median camera's: cameras far from the wand or
// seeing few frames are placed less well. Warns above kPositionSigmaRatio
// times the median (the reference camera of a reference-camera world frame,
// at 0, is left out).
void JudgePositionSigma(CalibrationResult* R) {
  const int m = R->num_cameras;
  std::vector<double> s(m, 0), all;
  for (int c = 0; c < m; ++c) {
    if (!R->cameras[c].calibrated) continue;
    s[c] = R->cameras[c].position_std.norm();
    if (s[c] > 0) all.push_back(s[c]);
  }
  const double med = Median(all);
  if (all.size() < 3 || med <= 0) return;
  char buf[320];
  for (int c = 0; c < m; ++c) {
    if (s[c] <= kPositionSigmaRatio * med) continue;
    std::snprintf(buf, sizeof buf,
                  "position sigma %.1f mm, %.1fx the median camera's %.1f mm: few or far wand "
                  "frames: wave nearer to cam%d",
                  1e3 * s[c], s[c] / med, 1e3 * med, c);
    Warn(R, c, buf);
  }
}

// Per camera, the fraction of its image (capture's grid) the identified
// wand's markers cover, as capture and the report count it. The coverage a
// scene allows depends on its walls and floor (paper8's cam2 reaches 12 % in
// 1500 frames, 38 % in 6000), so a low coverage alone is no fault: it warns
// when under capture's min_coverage (30 %) while the wand frames the network
// triangulated passed, whole and in front of it, through cells of its image
// where it saw no wand at all ("blind" cells: kMinBlindWands such wands or
// more in a cell; with its detection rate over its other cells, ~0.95, seeing
// none of 10 has a probability below 1e-12), on kMinBlindFraction of the grid
// or more and on half of the cells the wand reached (seen or blind) or more.
// Walls hide parts of some views by design: paper8's clean 1500-frame scenes
// have up to 6 blind cells, 38 % of those reached; one quadrant kept of a
// ring camera's blobs leaves 8 of 14 (57 %).
void JudgeCoverage(const Dataset& ds, CalibrationResult* R) {
  const int gc = kCoverageGridCols, gr = kCoverageGridRows;
  const std::vector<std::vector<int>> seen = WandCoverageCells(ds, gc, gr, WandIdOptions());
  const BundleState& st = R->state;
  const int m = std::min<int>(
      {R->num_cameras, static_cast<int>(seen.size()), static_cast<int>(st.cameras.size())});
  const int nm = static_cast<int>(st.offsets.size());
  for (int c = 0; c < m; ++c) {
    if (!R->cameras[c].calibrated) continue;
    const double cov = CoverageOf(seen[c]);
    if (cov >= kMinCoverage) continue;
    // whole wands the network placed in front of camera c, per cell
    const Camera& cam = st.cameras[c];
    std::vector<int> passed(gc * gr, 0);
    for (size_t f = 0; f < st.frames.size(); ++f) {
      if (!st.frames[f].active || st.frames[f].is_point) continue;
      std::vector<int> cells;
      for (int k = 0; k < nm; ++k) {
        const Eigen::Vector3d x = st.cam_from_ref[c] * st.Marker(static_cast<int>(f), k);
        Eigen::Vector2d uv;
        if (x.z() <= 0 || !cam.ImgFromCam(x, &uv) || uv.x() < 0 || uv.y() < 0 ||
            uv.x() > cam.width - 1 || uv.y() > cam.height - 1)
          break;
        cells.push_back(CoverageCell(cam, uv, gc, gr));
      }
      if (static_cast<int>(cells.size()) == nm)
        for (int cell : cells) ++passed[cell];
    }
    // cells to blame: blind ones; the others count as covered
    std::vector<int> blame(gc * gr, 1);
    int blind = 0, reached = 0;
    for (int i = 0; i < gc * gr; ++i) {
      reached += seen[c][i] > 0 || passed[i] >= kMinBlindWands;
      if (seen[c][i] == 0 && passed[i] >= kMinBlindWands) {
        blame[i] = 0;
        ++blind;
      }
    }
    if (blind < kMinBlindFraction * gc * gr || 2 * blind < reached) continue;
    std::string next = "wand seen in " + std::to_string(static_cast<int>(std::lround(100 * cov))) +
                       " % of its image, none in " + std::to_string(blind) + " of the " +
                       std::to_string(reached) +
                       " cells of it the others saw the wand pass through";
    const std::vector<std::string> where = EmptyRegions(blame, gc, gr);
    next += where.empty() ? ": check what hides its view" : ": wave in its ";
    for (size_t i = 0; i < where.size(); ++i) next += (i ? ", " : "") + where[i];
    if (!where.empty()) next += " (and check nothing hides it there)";
    Warn(R, c, next);
  }
}

}  // namespace

// What the user typed against what the data say:
//   - a 3-marker wand's AB:BC ratio: B triangulated freely between A and C
//     (the overall length sets the scale and cannot be checked);
//   - a camera whose pairwise fits are all far above the others' (a
//     mistyped focal length or the wrong camera file);
//   - per camera, its RMS against the median (flags relative to the noise),
//     then its wand-length error, its position sigma and its coverage
//     (JudgeWandLength, JudgePositionSigma, JudgeCoverage).
void JudgeCalibration(const Dataset& ds, const std::vector<PairCalibration>& pairs,
                      CalibrationResult* R) {
  const int m = R->num_cameras;
  R->verdict.assign(m, "pass");
  R->next_step.assign(m, "");
  // Pairwise RMS per camera against the median over all pairs.
  std::vector<double> all;
  std::vector<std::vector<double>> per(m);
  std::vector<int> partner(m, -1);  // the partner of its best pair
  std::vector<double> best_rms(m, HUGE_VAL);
  for (const PairCalibration& p : pairs) {
    if (!p.ok || p.cam_a < 0 || p.cam_b < 0 || p.cam_a >= m || p.cam_b >= m) continue;
    all.push_back(p.rms_px);
    per[p.cam_a].push_back(p.rms_px);
    per[p.cam_b].push_back(p.rms_px);
    for (const auto& [c, o] : {std::pair{p.cam_a, p.cam_b}, std::pair{p.cam_b, p.cam_a}})
      if (p.rms_px < best_rms[c]) {
        best_rms[c] = p.rms_px;
        partner[c] = o;
      }
  }
  const double med_pair = Median(all);
  char buf[320];
  for (int c = 0; c < m && med_pair > 0; ++c) {
    if (per[c].empty()) continue;
    const double lo = *std::min_element(per[c].begin(), per[c].end());
    const double hi = *std::max_element(per[c].begin(), per[c].end());
    if (lo > 1.8 * med_pair && lo > 0.5 && (per[c].size() < 2 || lo <= 3 * med_pair)) {
      // Pairs well above the others but not a wrong file: few, far or
      // degenerate common frames; the pose chained from them may be a wrong
      // solution that the bundle adjustment cannot leave.
      std::snprintf(buf, sizeof buf,
                    "its pairwise fits are at %.2f-%.2f px against a median of %.2f: its pose may "
                    "be a wrong solution; wave nearer to cam%d and cam%d where both see the wand",
                    lo, hi, med_pair, c, partner[c]);
      R->verdict[c] = "warn";
      R->next_step[c] = buf;
    }
    if (per[c].size() >= 2 && lo > 3 * med_pair && lo > 0.5) {
      std::snprintf(buf, sizeof buf,
                    "pairwise RMS %.2f-%.2f px against a median of %.2f: check "
                    "cameras/cam%d.yaml (a mistyped focal length or another camera's file)",
                    lo, hi, med_pair, c);
      R->verdict[c] = "fail";
      R->next_step[c] = buf;
      if (!R->cameras[c].calibrated) R->cameras[c].reason += std::string("; ") + buf;
    }
  }
  // Per camera, the RMS of its leverage-standardised residuals
  // (standardized_residuals.h: every camera at sigma when its model fits,
  // whatever its geometry) against the median camera's: 12 % above (25 %
  // when another camera fails) and significant for its count (chi-square,
  // z > 5) warns, 80 % above fails.
  std::vector<double> zsum(m, 0);
  std::vector<int> zdof(m, 0);
  if (!R->state.obs.empty()) {
    const std::vector<StandardizedResidual> z = StandardizeResiduals(R->state);
    for (size_t i = 0; i < z.size(); ++i) {
      const BundleObservation& o = R->state.obs[i];
      if (!z[i].valid || !R->state.Used(o) || o.camera < 0 || o.camera >= m) continue;
      zsum[o.camera] += z[i].d2;
      zdof[o.camera] += z[i].dof;
    }
  }
  std::vector<double> zrms(m, 0), calibrated_zrms;
  for (int c = 0; c < m; ++c) {
    if (zdof[c] > 0) zrms[c] = std::sqrt(zsum[c] / zdof[c]);
    if (R->cameras[c].calibrated && zdof[c] > 0) calibrated_zrms.push_back(zrms[c]);
  }
  const double med_z = Median(calibrated_zrms);
  // A camera that fails distorts its neighbours' fits: with one, the others
  // are warned only from 25 % up (judge them again once it is fixed).
  bool any_fail = false;
  for (int c = 0; c < m; ++c)
    any_fail = any_fail || R->verdict[c] == "fail" ||
               (R->cameras[c].calibrated && med_z > 0 && zrms[c] > 1.8 * med_z);
  const double warn_k = any_fail ? 1.25 : 1.12;
  for (int c = 0; c < m; ++c) {
    const auto& cc = R->cameras[c];
    if (!cc.calibrated) {
      R->verdict[c] = "fail";
      if (R->next_step[c].empty()) R->next_step[c] = cc.reason;
      continue;
    }
    if (R->verdict[c] != "pass" || med_z <= 0 || calibrated_zrms.size() < 3 || zdof[c] == 0)
      continue;
    const double k = zrms[c] / med_z;
    const double z = (k * k - 1) * std::sqrt(zdof[c] / 2.0);
    if ((k > warn_k && z > 5) || k > 1.8) {
      std::snprintf(buf, sizeof buf,
                    "RMS %.2f px, %.2fx the others' relative to the noise: re-check its "
                    "intrinsics (cameras/cam%d.yaml)",
                    cc.rms_px, k, c);
      R->verdict[c] = k > 1.8 ? "fail" : "warn";
      R->next_step[c] = buf;
    }
  }
  JudgeWandLength(ds, R);
  JudgePositionSigma(R);
  JudgeCoverage(ds, R);
  // The wand's AB:BC ratio, from freely triangulated frames.
  if (ds.wand.markers == 3 && !R->state.frames.empty()) {
    const BundleState& s = R->state;
    std::vector<std::vector<std::vector<int>>> by(s.frames.size(),
                                                  std::vector<std::vector<int>>(3));
    for (size_t i = 0; i < s.obs.size(); ++i) {
      const BundleObservation& o = s.obs[i];
      if (s.Used(o) && !s.frames[o.frame_index].is_point && o.marker >= 0 && o.marker < 3)
        by[o.frame_index][o.marker].push_back(static_cast<int>(i));
    }
    std::vector<double> ratios;
    for (size_t f = 0; f < s.frames.size(); ++f) {
      Eigen::Vector3d X[3];
      bool ok = true;
      for (int k = 0; k < 3 && ok; ++k) {
        std::vector<const Camera*> cams;
        std::vector<Rigid3d> poses;
        std::vector<Eigen::Vector2d> uv;
        for (int i : by[f][k]) {
          cams.push_back(&s.cameras[s.obs[i].camera]);
          poses.push_back(s.cam_from_ref[s.obs[i].camera]);
          uv.push_back(s.obs[i].uv);
        }
        // three views at least: two can bend a frame to a wrong relative
        // pose (a 2-camera network is not checked)
        ok = cams.size() >= 3 && TriangulatePoint(cams, poses, uv, &X[k], 2);
      }
      const double bc = ok ? (X[2] - X[1]).norm() : 0;
      if (ok && bc > 0) ratios.push_back((X[1] - X[0]).norm() / bc);
    }
    if (ratios.size() >= 10) {
      R->observed_ab_bc = Median(ratios);
      const double spec = ds.wand.L_AB / ds.wand.L_BC;
      if (std::abs(std::log(R->observed_ab_bc / spec)) > 0.05) {
        std::snprintf(buf, sizeof buf,
                      "observed AB:BC = %.2f, wand.yaml says %.2f: check wand.yaml (its L_AB and "
                      "L_BC; the overall length sets the scale and cannot be checked)",
                      R->observed_ab_bc, spec);
        R->input_error = buf;
      }
    }
  }
}

}  // namespace vsn
