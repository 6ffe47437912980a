// The verdict of a calibration (verdict.h).
#include "host/lib/verdict.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>

#include "host/lib/bundle.h"
#include "host/lib/standardized_residuals.h"
#include "host/lib/statistics.h"

namespace vsn {

// What the user typed against what the data say:
//   - a 3-marker wand's AB:BC ratio: B triangulated freely between A and C
//     (the overall length sets the scale and cannot be checked);
//   - a camera whose pairwise fits are all far above the others' (a
//     mistyped focal length or the wrong camera file);
//   - per camera, its RMS against the median (flags relative to the noise).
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
