// Rigid-body layouts, their identifiability and their files; see rigid_body.h.
#include "host/lib/track/rigid_body.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <opencv2/core.hpp>

#include "host/lib/util/io_util.h"
#include "host/lib/util/yaml_util.h"

namespace vsn {

namespace {

constexpr double kMinMarkerSpacingM = 0.01;  // two markers closer than this merge in the images

// Largest side difference (m) between the ordered triangles (i, j, k) of a and
// (x, y, z) of b, given both distance tables.
double TriangleDiff(const Eigen::MatrixXd& da, const Eigen::MatrixXd& db, int i, int j, int k,
                    int x, int y, int z) {
  return std::max({std::abs(da(i, j) - db(x, y)), std::abs(da(i, k) - db(x, z)),
                   std::abs(da(j, k) - db(y, z))});
}

Eigen::MatrixXd Distances(const std::vector<Eigen::Vector3d>& m) {
  const int n = static_cast<int>(m.size());
  Eigen::MatrixXd d(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) d(i, j) = (m[i] - m[j]).norm();
  return d;
}

// The closest ordered triangle of b to an unordered triangle of a (i < j < k),
// skipping the identity when a and b are the same body.
SwapRisk ClosestTriangles(const std::vector<Eigen::Vector3d>& a,
                          const std::vector<Eigen::Vector3d>& b, bool same) {
  SwapRisk risk;
  const int na = static_cast<int>(a.size()), nb = static_cast<int>(b.size());
  if (na < 3 || nb < 3) return risk;
  const Eigen::MatrixXd da = Distances(a), db = Distances(b);
  double best = 1.0;  // m; anything closer replaces it
  for (int i = 0; i < na; ++i)
    for (int j = i + 1; j < na; ++j)
      for (int k = j + 1; k < na; ++k)
        for (int x = 0; x < nb; ++x)
          for (int y = 0; y < nb; ++y) {
            if (y == x || std::abs(da(i, j) - db(x, y)) >= best) continue;
            for (int z = 0; z < nb; ++z) {
              if (z == x || z == y || (same && x == i && y == j && z == k)) continue;
              const double d = TriangleDiff(da, db, i, j, k, x, y, z);
              if (d < best) {
                best = d;
                risk.found = true;
                risk.from[0] = i, risk.from[1] = j, risk.from[2] = k;
                risk.to[0] = x, risk.to[1] = y, risk.to[2] = z;
              }
            }
          }
  risk.distance_difference_mm = best * 1e3;
  return risk;
}

}  // namespace

bool FitRigid(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst,
              Rigid3d* dst_from_src) {
  const int n = static_cast<int>(src.size());
  if (n < 3 || dst.size() != src.size()) return false;
  Eigen::Matrix3Xd s(3, n), d(3, n);
  for (int i = 0; i < n; ++i) {
    s.col(i) = src[i];
    d.col(i) = dst[i];
  }
  // Degenerate: (nearly) collinear points leave a rotation free.
  const Eigen::Matrix3Xd sc = s.colwise() - s.rowwise().mean();
  Eigen::JacobiSVD<Eigen::Matrix3Xd> svd(sc);
  if (!(svd.singularValues()[1] > 1e-6 * std::max(1e-9, svd.singularValues()[0]))) return false;
  const Eigen::Matrix4d T = Eigen::umeyama(s, d, false);
  if (!T.allFinite()) return false;
  *dst_from_src =
      Rigid3d(Eigen::Matrix3d(T.block<3, 3>(0, 0)), Eigen::Vector3d(T.block<3, 1>(0, 3)));
  return true;
}

SwapRisk SelfSwapRisk(const std::vector<Eigen::Vector3d>& markers) {
  SwapRisk risk = ClosestTriangles(markers, markers, true);
  if (!risk.found) return risk;
  // The matcher sees markers `to` and takes them for `from`: the pose it
  // solves maps from onto to.
  std::vector<Eigen::Vector3d> src, dst;
  for (int k = 0; k < 3; ++k) {
    src.push_back(markers[risk.from[k]]);
    dst.push_back(markers[risk.to[k]]);
  }
  Rigid3d wrong;
  if (FitRigid(src, dst, &wrong)) {
    for (const Eigen::Vector3d& m : markers)
      risk.pose_error_mm = std::max(risk.pose_error_mm, (wrong * m - m).norm() * 1e3);
    risk.pose_error_deg = Eigen::AngleAxisd(wrong.rotation).angle() * 180.0 / M_PI;
  }
  return risk;
}

SwapRisk CrossSwapRisk(const std::vector<Eigen::Vector3d>& a,
                       const std::vector<Eigen::Vector3d>& b) {
  return ClosestTriangles(a, b, false);
}

bool CheckLayout(const std::vector<Eigen::Vector3d>& markers, const LayoutOptions& options,
                 std::string* why) {
  const int n = static_cast<int>(markers.size());
  if (n < 3) {
    if (why) *why = std::to_string(n) + " markers: a rigid body needs at least 3";
    return false;
  }
  if (n > kMaxBodyMarkers) {
    if (why) *why = std::to_string(n) + " markers: at most " + std::to_string(kMaxBodyMarkers);
    return false;
  }
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      if ((markers[i] - markers[j]).norm() < kMinMarkerSpacingM) {
        if (why) {
          char buf[160];
          std::snprintf(buf, sizeof buf,
                        "markers %d and %d are %.1f mm apart (at least %.0f mm needed)", i, j,
                        (markers[i] - markers[j]).norm() * 1e3, kMinMarkerSpacingM * 1e3);
          *why = buf;
        }
        return false;
      }
  const SwapRisk r = SelfSwapRisk(markers);
  if (r.distance_difference_mm < options.min_separation_mm) {
    if (why) {
      char buf[400];
      std::snprintf(buf, sizeof buf,
                    "near-symmetric layout: markers %d,%d,%d can be taken for %d,%d,%d, their "
                    "distances differ by only %.2f mm (at least %.1f mm needed to tell them "
                    "apart); such a swap would put the pose off by %.1f mm and %.1f deg",
                    r.from[0], r.from[1], r.from[2], r.to[0], r.to[1], r.to[2],
                    r.distance_difference_mm, options.min_separation_mm, r.pose_error_mm,
                    r.pose_error_deg);
      *why = buf;
    }
    return false;
  }
  return true;
}

bool CheckDistinct(const std::vector<RigidBody>& bodies, const LayoutOptions& options,
                   std::string* why) {
  for (size_t a = 0; a < bodies.size(); ++a)
    for (size_t b = a + 1; b < bodies.size(); ++b) {
      const SwapRisk r = CrossSwapRisk(bodies[a].markers, bodies[b].markers);
      if (r.found && r.distance_difference_mm < options.min_separation_mm) {
        if (why) {
          char buf[400];
          std::snprintf(buf, sizeof buf,
                        "bodies %s and %s can be confused: markers %d,%d,%d of %s match %d,%d,%d "
                        "of %s within %.2f mm (at least %.1f mm needed)",
                        bodies[a].name.c_str(), bodies[b].name.c_str(), r.from[0], r.from[1],
                        r.from[2], bodies[a].name.c_str(), r.to[0], r.to[1], r.to[2],
                        bodies[b].name.c_str(), r.distance_difference_mm,
                        options.min_separation_mm);
          *why = buf;
        }
        return false;
      }
    }
  return true;
}

bool BodyFrameFromMarkers(const std::vector<Eigen::Vector3d>& world, int forward, int up,
                          std::vector<Eigen::Vector3d>* in_body, Rigid3d* world_from_body,
                          std::string* why) {
  const int n = static_cast<int>(world.size());
  auto fail = [&](const std::string& w) {
    if (why) *why = w;
    return false;
  };
  if (n < 3) return fail(std::to_string(n) + " markers: a rigid body needs at least 3");
  if (forward >= n || up >= n)
    return fail("--forward/--up: marker index outside 0.." + std::to_string(n - 1));
  if (forward >= 0 && forward == up) return fail("--forward and --up name the same marker");
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& w : world) c += w;
  c /= n;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& w : world) cov += (w - c) * (w - c).transpose();
  Eigen::Vector3d z;
  if (up >= 0) {
    z = world[up] - c;
    if (z.norm() < 1e-6) return fail("--up marker is at the centroid");
    z.normalize();
  } else {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
    z = eig.eigenvectors().col(0);
    if (z.z() < 0) z = -z;
  }
  int f = forward;
  if (f < 0) {
    f = 0;
    for (int i = 1; i < n; ++i)
      if ((world[i] - c).norm() > (world[f] - c).norm() + 1e-9) f = i;
  }
  Eigen::Vector3d x = world[f] - c;
  x -= x.dot(z) * z;
  if (x.norm() < 1e-4) return fail("the forward marker lies on the up axis: give --forward");
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R;
  R << x, y, z;
  *world_from_body = Rigid3d(R, c);
  in_body->clear();
  for (const Eigen::Vector3d& w : world) in_body->push_back(R.transpose() * (w - c));
  return true;
}

uint32_t BodyNameHash(const std::string& name) {
  uint32_t h = 2166136261u;
  for (unsigned char ch : name) {
    h ^= ch;
    h *= 16777619u;
  }
  return h;
}

bool ReadRigidBody(const std::string& path, RigidBody* body, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = path + ": " + why;
    return false;
  };
  cv::FileStorage fs;
  if (!OpenStorageFile(path, &fs, error)) return false;
  RigidBody b;
  try {
    if (!fs.root().isMap()) return fail("not a map of keys");
    const cv::FileNode name = fs["name"];
    if (!name.isString() || name.string().empty()) return fail("name: missing or not a string");
    b.name = name.string();
    if (b.name.find_first_of(",\n\r\"") != std::string::npos)
      return fail("name: no commas, quotes or line breaks");
    cv::Mat m;
    std::string w;
    if (!ReadSmallMatrix(fs["markers"], kMaxBodyMarkers, 3, &m, &w)) return fail("markers: " + w);
    if (m.cols != 3) return fail("markers: " + std::to_string(m.cols) + " columns, need 3 (x y z)");
    if (m.rows < 3)
      return fail("markers: " + std::to_string(m.rows) + " rows: a rigid body needs at least 3");
    for (int i = 0; i < m.rows; ++i)
      b.markers.emplace_back(m.at<double>(i, 0), m.at<double>(i, 1), m.at<double>(i, 2));
    for (const Eigen::Vector3d& p : b.markers)
      if (p.norm() > 10) return fail("markers: a marker more than 10 m from the origin");
    double v = 0;
    if (ReadNumber(fs["frames"], &v)) b.frames = static_cast<int>(v);
    if (ReadNumber(fs["marker_std_mm"], &v)) b.marker_std_mm = v;
    if (ReadNumber(fs["min_distance_difference_mm"], &v)) b.min_distance_difference_mm = v;
    if (ReadNumber(fs["swap_error_mm"], &v)) b.swap_error_mm = v;
    if (ReadNumber(fs["swap_error_deg"], &v)) b.swap_error_deg = v;
  } catch (const std::exception& e) {
    if (error) *error = StorageError(e, path);
    return false;
  }
  *body = std::move(b);
  return true;
}

bool WriteRigidBody(const std::string& path, const RigidBody& body, std::string* error) {
  std::string text;
  try {
    cv::FileStorage fs(
        ".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    fs << "name" << body.name;
    cv::Mat m(static_cast<int>(body.markers.size()), 3, CV_64F);
    for (int i = 0; i < m.rows; ++i)
      for (int k = 0; k < 3; ++k) m.at<double>(i, k) = body.markers[i][k];
    fs << "markers" << m;
    fs << "frames" << body.frames;
    fs << "marker_std_mm" << body.marker_std_mm;
    fs << "min_distance_difference_mm" << body.min_distance_difference_mm;
    fs << "swap_error_mm" << body.swap_error_mm;
    fs << "swap_error_deg" << body.swap_error_deg;
    text = fs.releaseAndGetString();
  } catch (const std::exception& e) {
    if (error) *error = path + ": " + e.what();
    return false;
  }
  return AtomicWriteFile(path, text, error);
}

}  // namespace vsn
