#include "host/lib/calib/pair_init.h"

#include <algorithm>
#include <cmath>
#include <map>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "host/lib/geometry/triangulation.h"

namespace vsn {

namespace {

struct FullView {
  std::vector<Eigen::Vector2d> uv;   // per marker
  std::vector<Eigen::Vector3d> ray;  // unit bearings
};

bool Normalised(const Eigen::Vector3d& b, cv::Point2d* p) {
  if (!(b.z() > 0.05)) return false;
  *p = cv::Point2d(b.x() / b.z(), b.y() / b.z());
  return true;
}

}  // namespace

std::vector<PairCalibration> InitialPairs(const Dataset& ds, const WandObservations& views,
                                          const PairInitOptions& opt) {
  const int m = static_cast<int>(ds.cameras.size());
  const int nm = views.num_markers;
  const std::vector<double> offsets = ds.wand.Offsets();
  const double L = ds.wand.Length();
  // frame -> camera -> view
  std::map<int64_t, std::map<int, FullView>> by_frame;
  for (const MarkerObservation& o : views.obs) {
    if (o.camera < 0 || o.camera >= m || o.marker < 0 || o.marker >= nm) continue;
    FullView& v = by_frame[o.frame][o.camera];
    v.uv.resize(nm);
    v.ray.resize(nm, Eigen::Vector3d::Zero());
    v.uv[o.marker] = o.uv;
    const auto r = ds.cameras[o.camera].CamFromImg(o.uv);
    if (r) v.ray[o.marker] = *r;
  }
  // Frames per pair.
  std::map<std::pair<int, int>, std::vector<int64_t>> common;
  for (const auto& [f, cams] : by_frame) {
    for (auto a = cams.begin(); a != cams.end(); ++a) {
      auto b = a;
      for (++b; b != cams.end(); ++b) common[{a->first, b->first}].push_back(f);
    }
  }
  cv::setRNGSeed(static_cast<int>(opt.seed));
  std::vector<PairCalibration> out;
  for (const auto& [ab, frames] : common) {
    if (!opt.only.empty() && std::find(opt.only.begin(), opt.only.end(), ab) == opt.only.end())
      continue;
    PairCalibration p;
    p.cam_a = ab.first;
    p.cam_b = ab.second;
    p.num_common_frames = static_cast<int>(frames.size());
    if (p.num_common_frames < opt.min_common_frames) {
      p.why = std::to_string(p.num_common_frames) + " common frames (need " +
              std::to_string(opt.min_common_frames) + ")";
      out.push_back(p);
      continue;
    }
    const Camera& ca = ds.cameras[p.cam_a];
    const Camera& cb = ds.cameras[p.cam_b];
    // Evenly spread subset of the frames.
    std::vector<int64_t> use;
    const size_t step = std::max<size_t>(1, frames.size() / opt.max_frames);
    for (size_t i = 0; i < frames.size(); i += step) use.push_back(frames[i]);
    std::vector<cv::Point2d> pa, pb;
    std::vector<std::pair<int64_t, int>> who;  // (frame, marker) of each correspondence
    for (int64_t f : use) {
      const FullView& va = by_frame[f][p.cam_a];
      const FullView& vb = by_frame[f][p.cam_b];
      for (int k = 0; k < nm; ++k) {
        cv::Point2d qa, qb;
        if (Normalised(va.ray[k], &qa) && Normalised(vb.ray[k], &qb)) {
          pa.push_back(qa);
          pb.push_back(qb);
          who.emplace_back(f, k);
        }
      }
    }
    if (pa.size() < 8) {
      p.why = "too few correspondences in front of both cameras";
      out.push_back(p);
      continue;
    }
    const double focal = 0.5 * (ca.MeanFocal() + cb.MeanFocal());
    cv::Mat mask;
    cv::Mat E = cv::findEssentialMat(pa, pb, cv::Mat::eye(3, 3, CV_64F), cv::RANSAC, 0.999,
                                     opt.ransac_threshold_px / focal, 2000, mask);
    if (E.rows != 3 || E.cols != 3) {
      p.why = "essential matrix RANSAC failed";
      out.push_back(p);
      continue;
    }
    cv::Mat R, t;
    const int good = cv::recoverPose(E, pa, pb, cv::Mat::eye(3, 3, CV_64F), R, t, mask);
    if (good < 8) {
      p.why = "no decomposition with the points in front of both cameras";
      out.push_back(p);
      continue;
    }
    Eigen::Matrix3d Re;
    Eigen::Vector3d te;
    for (int i = 0; i < 3; ++i) {
      te[i] = t.at<double>(i);
      for (int j = 0; j < 3; ++j) Re(i, j) = R.at<double>(i, j);
    }
    Rigid3d b_from_a(Re, te);
    // 2-marker wand: each view's A/B is the blob order; per frame take the
    // assignment with the smaller epipolar error under E.
    std::map<int64_t, bool> swapped;
    if (views.labels_ambiguous && nm == 2) {
      Eigen::Matrix3d Ee;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) Ee(i, j) = E.at<double>(i, j);
      for (int64_t f : use) {
        const FullView& va = by_frame[f][p.cam_a];
        const FullView& vb = by_frame[f][p.cam_b];
        double e[2] = {0, 0};
        for (int s = 0; s < 2; ++s)
          for (int k = 0; k < 2; ++k) e[s] += std::abs(vb.ray[s ? 1 - k : k].dot(Ee * va.ray[k]));
        swapped[f] = e[1] < e[0];
      }
    }
    auto uv_b = [&](int64_t f, int k) -> const Eigen::Vector2d& {
      const FullView& vb = by_frame[f][p.cam_b];
      return vb.uv[swapped.count(f) && swapped[f] ? nm - 1 - k : k];
    };
    // Scale from the wand: median reconstructed length at unit baseline.
    const std::vector<const Camera*> cams = {&ca, &cb};
    std::vector<double> lengths;
    for (int64_t f : use) {
      const FullView& va = by_frame[f][p.cam_a];
      Eigen::Vector3d X0, X1;
      if (TriangulatePoint(cams, {Rigid3d(), b_from_a}, {va.uv[0], uv_b(f, 0)}, &X0, 0) &&
          TriangulatePoint(cams, {Rigid3d(), b_from_a}, {va.uv[nm - 1], uv_b(f, nm - 1)}, &X1, 0))
        lengths.push_back((X1 - X0).norm());
    }
    if (lengths.size() < 5) {
      p.why = "wand frames could not be triangulated";
      out.push_back(p);
      continue;
    }
    std::nth_element(lengths.begin(), lengths.begin() + lengths.size() / 2, lengths.end());
    const double scale = L / lengths[lengths.size() / 2];
    b_from_a.translation *= scale;
    // Two-view RMS of the frames whose length is within 1 %.
    double sum = 0;
    int n = 0, used = 0;
    for (int64_t f : use) {
      const FullView& va = by_frame[f][p.cam_a];
      std::vector<Eigen::Vector3d> X(nm);
      bool ok = true;
      for (int k = 0; k < nm && ok; ++k)
        ok = TriangulatePoint(cams, {Rigid3d(), b_from_a}, {va.uv[k], uv_b(f, k)}, &X[k], 0);
      if (!ok || std::abs((X[nm - 1] - X[0]).norm() - L) > 0.01 * L) continue;
      ++used;
      for (int k = 0; k < nm; ++k) {
        const auto qa = Project(ca, Rigid3d(), X[k]);
        const auto qb = Project(cb, b_from_a, X[k]);
        if (!qa || !qb) continue;
        sum += (*qa - va.uv[k]).squaredNorm() + (*qb - uv_b(f, k)).squaredNorm();
        n += 2;
      }
    }
    if (n == 0) {
      p.why = "no frame with a consistent wand length";
      out.push_back(p);
      continue;
    }
    p.b_from_a = b_from_a;
    p.rms_px = std::sqrt(sum / n);
    p.num_used_frames = used;
    p.ok = true;
    out.push_back(p);
  }
  return out;
}

}  // namespace vsn
