// Re-initialising cameras the bundle adjustment lost; see camera_recovery.h.
#include "host/lib/calib/camera_recovery.h"

#include <algorithm>
#include <cstdio>
#include <utility>

#include "host/lib/calib/frame_init.h"
#include "host/lib/estimators/resection.h"

namespace vsn {

// Cameras that the robust pass could not reconcile (typically a wrong
// pairwise pose chained in): most of their observations came out as
// outliers. They are re-initialised by resection, PnP RANSAC on the wand
// markers that the other cameras determine; returns how many.
int ResectLostCameras(const CalibrateOptions& opt, double sigma, const std::vector<char>& reachable,
                      BundleState* st) {
  const int m = static_cast<int>(st->cameras.size());
  std::vector<int> n_all(m, 0), n_in(m, 0);
  for (const BundleObservation& o : st->obs) {
    if (o.partial || !st->frames[o.frame_index].active) continue;
    ++n_all[o.camera];
    if (o.inlier && st->camera_active[o.camera]) ++n_in[o.camera];
  }
  int fixed = 0;
  for (int c = 0; c < m; ++c) {
    if (st->PoseFixed(c) || !reachable[c] || n_all[c] < opt.min_camera_observations) continue;
    if (n_in[c] >= 0.5 * n_all[c]) continue;
    std::vector<Eigen::Vector3d> X;
    std::vector<Eigen::Vector2d> uv;
    std::vector<int> which;
    for (size_t i = 0; i < st->obs.size(); ++i) {
      const BundleObservation& o = st->obs[i];
      if (o.camera != c || o.partial || !st->frames[o.frame_index].active) continue;
      const auto ray = st->cameras[c].CamFromImg(o.uv);
      if (!ray || !(ray->z() > 0.05)) continue;
      X.push_back(st->Marker(o.frame_index, o.marker));
      uv.push_back(o.uv);
      which.push_back(static_cast<int>(i));
    }
    if (X.size() < 12) continue;
    ResectionOptions ro;
    ro.threshold_px = 4 * std::max(sigma, 0.5);
    ro.max_trials = 500;
    ro.min_inliers = opt.min_camera_observations;
    Rigid3d pose;
    if (!ResectCamera(st->cameras[c], X, uv, ro, &pose)) continue;
    st->cam_from_ref[c] = pose;
    st->camera_active[c] = 1;
    for (int i : which) st->obs[i].inlier = true;
    ++fixed;
  }
  return fixed;
}

// The registration's items: every frame's full views, every unpaired point.
std::vector<RegistrationItem> RegistrationItems(const WandObservations& full_views,
                                                const std::vector<UnpairedObservation>& points,
                                                int m, int nm) {
  std::vector<RegistrationItem> items;
  for (auto& [f, views] : GroupFullViews(full_views, m, nm)) {
    (void)f;
    if (views.size() < 2) continue;
    RegistrationItem item;
    item.views = std::move(views);
    items.push_back(std::move(item));
  }
  for (size_t i = 0; i < points.size();) {
    RegistrationItem item;
    item.is_point = true;
    size_t j = i;
    for (; j < points.size() && points[j].point == points[i].point; ++j)
      item.views.push_back(RegistrationView{points[j].camera, {points[j].uv}});
    if (item.views.size() >= 2) items.push_back(std::move(item));
    i = j;
  }
  return items;
}

// Cameras that have an initial pose (or none) but are out of the problem:
// registered again by resection on what the active cameras triangulate
// (registration.h); their observations become inliers again. Returns how
// many came back.
int RecoverCameras(const CalibrateOptions& opt, const WandObservations& full_views,
                   const Dataset& ds, std::vector<std::optional<Rigid3d>>& initial, double sigma,
                   BundleState* st, CalibrationResult* R) {
  const int m = static_cast<int>(st->cameras.size());
  if (st->NumActiveCameras() < 2) return 0;
  std::vector<std::optional<Rigid3d>> poses(m);
  bool any = false;
  for (int c = 0; c < m; ++c) {
    if (st->camera_active[c])
      poses[c] = st->cam_from_ref[c];
    else
      any = true;
  }
  if (!any) return 0;
  RegistrationOptions ro;
  ro.pixel_sigma = std::max(sigma, 0.3);
  ro.labels_ambiguous = full_views.labels_ambiguous;
  ro.seed = opt.seed;
  const RegistrationResult rr =
      RegisterCameras(st->cameras, RegistrationItems(full_views, ds.points, m, ds.wand.markers),
                      st->offsets, st->reference, poses, ro);
  int n = 0;
  for (int c = 0; c < m; ++c) {
    if (st->camera_active[c] || !rr.cam_from_ref[c]) continue;
    st->cam_from_ref[c] = *rr.cam_from_ref[c];
    st->camera_active[c] = 1;
    for (BundleObservation& o : st->obs)
      if (o.camera == c) o.inlier = true;
    R->cameras[c].init = (initial[c] ? "recovered: " : "") + rr.how[c];
    initial[c] = rr.cam_from_ref[c];
    ++n;
  }
  if (opt.verbose && n > 0)
    std::fprintf(stderr, "calibrate: %d camera(s) registered again by resection\n", n);
  return n;
}

}  // namespace vsn
