// Scene files (YAML or JSON through cv::FileStorage). Format: README
// "## vsnsim (simulator)".
#include <climits>
#include <cmath>

#include <opencv2/core.hpp>

#include "host/lib/util/io_util.h"
#include "host/lib/util/yaml_util.h"
#include "tools/vsnsim/sim.h"

namespace vsn {
namespace sim {

namespace {

// Errors of one file: "PATH: KEY: why".
struct Reader {
  std::string path;
  std::string* error;
  bool Fail(const std::string& key, const std::string& why) const {
    if (error) *error = path + ": " + key + ": " + why;
    return false;
  }
  // A number (int or real). Absent: keeps *v unless required.
  bool Number(const cv::FileNode& n, const std::string& key, double* v, bool required) const {
    if (n.empty() || n.isNone()) return required ? Fail(key, "missing (a number)") : true;
    if (!n.isReal() && !n.isInt()) return Fail(key, "must be a number");
    const double x = static_cast<double>(n);
    if (!std::isfinite(x)) return Fail(key, "must be finite");
    *v = x;
    return true;
  }
  bool Int(const cv::FileNode& n, const std::string& key, int* v, bool required) const {
    if (n.empty() || n.isNone()) return required ? Fail(key, "missing (an integer)") : true;
    if (!n.isInt()) return Fail(key, "must be an integer");
    *v = static_cast<int>(n);
    return true;
  }
  // A sequence of numbers (or an !!opencv-matrix) of `count` values (-1: any).
  bool Numbers(const cv::FileNode& n, const std::string& key, int count, std::vector<double>* v,
               bool required) const {
    if (n.empty() || n.isNone()) return required ? Fail(key, "missing") : true;
    std::vector<double> out;
    if (n.isMap()) {
      // The bounded reader: rows x cols must match the values the file holds.
      cv::Mat m;
      std::string why;
      if (!ReadSmallMatrix(n, INT_MAX, INT_MAX, &m, &why))
        return Fail(key, "must be a sequence of numbers or an !!opencv-matrix (" + why + ")");
      for (int r = 0; r < m.rows; ++r)
        for (int c = 0; c < m.cols; ++c) out.push_back(m.at<double>(r, c));
    } else if (n.isSeq()) {
      for (const auto& e : n) {
        if (!e.isReal() && !e.isInt()) return Fail(key, "must hold numbers only");
        out.push_back(static_cast<double>(e));
      }
    } else {
      return Fail(key, "must be a sequence of numbers");
    }
    for (double x : out)
      if (!std::isfinite(x)) return Fail(key, "must be finite");
    if (count >= 0 && static_cast<int>(out.size()) != count)
      return Fail(key, "expected " + std::to_string(count) + " numbers, found " +
                           std::to_string(out.size()));
    *v = out;
    return true;
  }
  bool Vec3(const cv::FileNode& n, const std::string& key, Eigen::Vector3d* v,
            bool required) const {
    std::vector<double> x;
    if (!Numbers(n, key, 3, &x, required)) return false;
    if (!x.empty()) *v = Eigen::Vector3d(x[0], x[1], x[2]);
    return true;
  }
};

bool ReadCamera(const Reader& rd, const cv::FileNode& n, int index, SimCamera* out) {
  const std::string key = "cameras[" + std::to_string(index) + "]";
  if (!n.isMap()) return rd.Fail(key, "must be a map");
  SimCamera c;
  c.name =
      n["name"].isString() ? static_cast<std::string>(n["name"]) : "cam" + std::to_string(index);
  if (!n["model"].isString()) return rd.Fail(key + ".model", "missing (kb9, fisheye or plumb_bob)");
  const std::string model = static_cast<std::string>(n["model"]);
  int w = 0, h = 0;
  if (!rd.Int(n["width"], key + ".width", &w, true) ||
      !rd.Int(n["height"], key + ".height", &h, true))
    return false;
  if (w <= 0 || h <= 0 || w > 32767 || h > 32767)
    return rd.Fail(key + ".width", "image size must be in 1..32767");
  std::vector<double> p;
  c.camera.width = w;
  c.camera.height = h;
  if (model == "kb9") {
    if (!rd.Numbers(n["params"], key + ".params", 9, &p, true)) return false;
    if (p[0] == 0) return rd.Fail(key + ".params", "k1 must not be 0");
    Eigen::Matrix<double, 9, 1> pp;
    for (int i = 0; i < 9; ++i) pp[i] = p[i];
    const Eigen::Matrix<double, 8, 1> f = PaperToFisheye(pp);
    c.camera.model = CameraModelId::kFisheye;
    c.camera.params.assign(f.data(), f.data() + 8);
  } else if (model == "fisheye" || model == "plumb_bob") {
    c.camera.model = *CameraModelFromName(model);
    const int np = CameraModelNumParams(c.camera.model);
    if (!rd.Numbers(n["params"], key + ".params", np, &p, true)) return false;
    c.camera.params = p;
  } else {
    return rd.Fail(key + ".model", "unknown model '" + model + "' (kb9, fisheye or plumb_bob)");
  }
  if (!(c.camera.params[0] > 0) || !(c.camera.params[1] > 0))
    return rd.Fail(key + ".params", "focal lengths must be positive");
  // Pose: position + look_at (+ roll_deg), or R + t.
  if (!n["position"].empty()) {
    Eigen::Vector3d pos, target;
    double roll_deg = 0;
    if (!rd.Vec3(n["position"], key + ".position", &pos, true) ||
        !rd.Vec3(n["look_at"], key + ".look_at", &target, true) ||
        !rd.Number(n["roll_deg"], key + ".roll_deg", &roll_deg, false))
      return false;
    if ((target - pos).norm() < 1e-9) return rd.Fail(key + ".look_at", "equals position");
    c.cam_from_world = LookAt(pos, target, roll_deg * M_PI / 180.0);
  } else if (!n["R"].empty()) {
    std::vector<double> r, t;
    if (!rd.Numbers(n["R"], key + ".R", 9, &r, true) ||
        !rd.Numbers(n["t"], key + ".t", 3, &t, true))
      return false;
    Eigen::Matrix3d R;
    R << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
    if ((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0)
      return rd.Fail(key + ".R", "not a rotation matrix");
    c.cam_from_world = Rigid3d(R, Eigen::Vector3d(t[0], t[1], t[2]));
  } else {
    return rd.Fail(key, "needs a pose: position + look_at [+ roll_deg], or R + t");
  }
  *out = c;
  return true;
}

}  // namespace

bool LoadScene(const std::string& path, Scene* scene, std::string* error) {
  Reader rd{path, error};
  cv::FileStorage fs;
  if (!OpenStorageFile(path, &fs, error)) return false;
  try {
    Scene s;
    s.name = fs["name"].isString() ? static_cast<std::string>(fs["name"]) : path;
    double seed = 1;
    if (!rd.Number(fs["seed"], "seed", &seed, false)) return false;
    if (seed < 0) return rd.Fail("seed", "must be >= 0");
    s.seed = static_cast<uint64_t>(seed);
    if (!rd.Int(fs["frames"], "frames", &s.num_frames, true) ||
        !rd.Number(fs["fps"], "fps", &s.fps, false) ||
        !rd.Vec3(fs["volume_min"], "volume_min", &s.volume_min, true) ||
        !rd.Vec3(fs["volume_max"], "volume_max", &s.volume_max, true) ||
        !rd.Number(fs["max_range"], "max_range", &s.max_range_m, false) ||
        !rd.Number(fs["min_range"], "min_range", &s.min_range_m, false) ||
        !rd.Number(fs["marker_radius"], "marker_radius", &s.marker_radius_m, false) ||
        !rd.Number(fs["wand_speed"], "wand_speed", &s.wand_speed, false) ||
        !rd.Int(fs["max_blobs"], "max_blobs", &s.max_blobs, false) ||
        !rd.Int(fs["points"], "points", &s.num_points, false))
      return false;
    int free_running = 0, write_time = 0;
    if (!rd.Int(fs["free_running"], "free_running", &free_running, false) ||
        !rd.Int(fs["write_time"], "write_time", &write_time, false))
      return false;
    if (free_running < 0 || free_running > 1 || write_time < 0 || write_time > 1)
      return rd.Fail("free_running", "free_running and write_time must be 0 or 1");
    s.free_running = free_running != 0;
    s.write_time = write_time != 0;
    if (s.num_points < 0 || s.num_points > 1000000) return rd.Fail("points", "must be in 0..10^6");
    const cv::FileNode cams = fs["cameras"];
    if (!cams.isSeq() || cams.size() == 0)
      return rd.Fail("cameras", "missing (a sequence of cameras)");
    int i = 0;
    for (const auto& c : cams) {
      SimCamera sc;
      if (!ReadCamera(rd, c, i++, &sc)) return false;
      s.cameras.push_back(sc);
    }
    const cv::FileNode occ = fs["occluders"];
    if (!occ.empty() && !occ.isNone()) {
      if (!occ.isSeq()) return rd.Fail("occluders", "must be a sequence of {min, max} boxes");
      int k = 0;
      for (const auto& o : occ) {
        const std::string key = "occluders[" + std::to_string(k++) + "]";
        Box b;
        if (!rd.Vec3(o["min"], key + ".min", &b.min, true) ||
            !rd.Vec3(o["max"], key + ".max", &b.max, true))
          return false;
        for (int a = 0; a < 3; ++a)
          if (b.max[a] < b.min[a]) return rd.Fail(key, "max below min");
        s.occluders.push_back(b);
      }
    }
    const cv::FileNode wand = fs["wand"];
    if (!wand.isMap()) return rd.Fail("wand", "missing ({markers, L_AB, L_BC})");
    if (!rd.Int(wand["markers"], "wand.markers", &s.wand.markers, false) ||
        !rd.Number(wand["L_AB"], "wand.L_AB", &s.wand.L_AB, true) ||
        !rd.Number(wand["L_BC"], "wand.L_BC", &s.wand.L_BC, s.wand.markers == 3))
      return false;
    if (s.wand.markers != 2 && s.wand.markers != 3)
      return rd.Fail("wand.markers", "must be 2 or 3");
    const cv::FileNode path_node = fs["wand_path"];
    if (!path_node.empty() && !path_node.isNone()) {
      // Flat: per frame the markers' x, y, z (A, B[, C]), world metres.
      const int per = 3 * s.wand.markers;
      std::vector<double> v;
      if (!rd.Numbers(path_node, "wand_path", per * s.num_frames, &v, true)) return false;
      for (int f = 0; f < s.num_frames; ++f) {
        std::vector<Eigen::Vector3d> mk;
        for (int k = 0; k < s.wand.markers; ++k)
          mk.emplace_back(v[per * f + 3 * k], v[per * f + 3 * k + 1], v[per * f + 3 * k + 2]);
        s.wand_path.push_back(mk);
      }
    }
    const cv::FileNode tri = fs["triangle"];
    if (!tri.empty() && !tri.isNone()) {
      std::vector<double> m;
      if (!rd.Numbers(tri["markers"], "triangle.markers", 12, &m, true) ||
          !rd.Int(tri["frames"], "triangle.frames", &s.triangle_frames, false))
        return false;
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 3; ++c) s.triangle.markers(r, c) = m[3 * r + c];
      const Eigen::Vector3d e = s.triangle.markers.row(0), f = s.triangle.markers.row(1),
                            g = s.triangle.markers.row(2), d = s.triangle.markers.row(3);
      const Eigen::Vector3d dir = (g - e).normalized();
      if ((f - e).cross(dir).norm() > 1e-3)
        return rd.Fail("triangle.markers", "E, F, G must be collinear");
      if ((d - e).cross(dir).norm() < 1e-2)
        return rd.Fail("triangle.markers", "D must be off the E-G line");
      s.has_triangle = true;
    }
    const cv::FileNode imp = fs["imperfections"];
    if (!imp.empty() && !imp.isNone()) {
      Imperfections& p = s.imperfections;
      if (!rd.Number(imp["pixel_noise"], "imperfections.pixel_noise", &p.pixel_noise, false) ||
          !rd.Number(imp["spurious_rate"], "imperfections.spurious_rate", &p.spurious_rate,
                     false) ||
          !rd.Number(imp["drop_rate"], "imperfections.drop_rate", &p.drop_rate, false) ||
          !rd.Number(imp["merge_distance_px"], "imperfections.merge_distance_px",
                     &p.merge_distance_px, false) ||
          !rd.Numbers(imp["clock_offset_s"], "imperfections.clock_offset_s",
                      static_cast<int>(s.cameras.size()), &p.clock_offset_s, false) ||
          !rd.Number(imp["jitter_s"], "imperfections.jitter_s", &p.jitter_s, false) ||
          !rd.Number(imp["frame_drop_rate"], "imperfections.frame_drop_rate", &p.frame_drop_rate,
                     false) ||
          !rd.Number(imp["duplicate_rate"], "imperfections.duplicate_rate", &p.duplicate_rate,
                     false) ||
          !rd.Number(imp["reorder_rate"], "imperfections.reorder_rate", &p.reorder_rate, false) ||
          !rd.Number(imp["misplaced_rate"], "imperfections.misplaced_rate", &p.misplaced_rate,
                     false) ||
          !rd.Number(imp["intrinsics_error"], "imperfections.intrinsics_error", &p.intrinsics_error,
                     false) ||
          !rd.Numbers(imp["phase_s"], "imperfections.phase_s", static_cast<int>(s.cameras.size()),
                      &p.phase_s, false) ||
          !rd.Numbers(imp["rate_ppm"], "imperfections.rate_ppm", static_cast<int>(s.cameras.size()),
                      &p.rate_ppm, false))
        return false;
      double noise_seed = 0;
      if (!rd.Number(imp["noise_seed"], "imperfections.noise_seed", &noise_seed, false))
        return false;
      if (!(noise_seed >= 0) || noise_seed != std::floor(noise_seed) || noise_seed > 9.0e15)
        return rd.Fail("imperfections.noise_seed", "must be a whole number >= 0");
      p.noise_seed = static_cast<uint64_t>(noise_seed);
    }
    std::string why;
    if (!ValidateScene(s, &why)) {
      if (error) *error = path + ": " + why;
      return false;
    }
    *scene = std::move(s);
    return true;
  } catch (const std::exception& e) {
    if (error) *error = StorageError(e, path);
    return false;
  }
}

namespace {

void WriteNumbers(cv::FileStorage& fs, const std::string& key, const double* v, int n) {
  fs << key << "[:";
  for (int i = 0; i < n; ++i) fs << v[i];
  fs << "]";
}

}  // namespace

bool WriteScene(const std::string& path, const Scene& s, std::string* error) {
  const bool json = path.size() > 5 && path.substr(path.size() - 5) == ".json";
  cv::FileStorage fs(json ? ".json" : ".yaml",
                     cv::FileStorage::WRITE | cv::FileStorage::MEMORY |
                         (json ? cv::FileStorage::FORMAT_JSON : cv::FileStorage::FORMAT_YAML));
  fs << "name" << s.name;
  fs << "seed" << static_cast<double>(s.seed);
  fs << "frames" << s.num_frames;
  fs << "fps" << s.fps;
  WriteNumbers(fs, "volume_min", s.volume_min.data(), 3);
  WriteNumbers(fs, "volume_max", s.volume_max.data(), 3);
  fs << "max_range" << s.max_range_m << "min_range" << s.min_range_m;
  fs << "marker_radius" << s.marker_radius_m << "wand_speed" << s.wand_speed;
  fs << "max_blobs" << s.max_blobs;
  if (s.num_points > 0) fs << "points" << s.num_points;
  fs << "wand"
     << "{"
     << "markers" << s.wand.markers << "L_AB" << s.wand.L_AB;
  if (s.wand.markers == 3) fs << "L_BC" << s.wand.L_BC;
  fs << "}";
  if (s.has_triangle) {
    double m[12];
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 3; ++c) m[3 * r + c] = s.triangle.markers(r, c);
    fs << "triangle"
       << "{";
    WriteNumbers(fs, "markers", m, 12);
    fs << "frames" << s.triangle_frames << "}";
  }
  const Imperfections& p = s.imperfections;
  fs << "imperfections"
     << "{"
     << "pixel_noise" << p.pixel_noise << "spurious_rate" << p.spurious_rate << "drop_rate"
     << p.drop_rate << "merge_distance_px" << p.merge_distance_px << "jitter_s" << p.jitter_s
     << "frame_drop_rate" << p.frame_drop_rate << "duplicate_rate" << p.duplicate_rate
     << "reorder_rate" << p.reorder_rate << "misplaced_rate" << p.misplaced_rate
     << "intrinsics_error" << p.intrinsics_error;
  if (p.noise_seed) fs << "noise_seed" << static_cast<double>(p.noise_seed);
  if (!p.clock_offset_s.empty())
    WriteNumbers(fs, "clock_offset_s", p.clock_offset_s.data(),
                 static_cast<int>(p.clock_offset_s.size()));
  if (!p.phase_s.empty())
    WriteNumbers(fs, "phase_s", p.phase_s.data(), static_cast<int>(p.phase_s.size()));
  if (!p.rate_ppm.empty())
    WriteNumbers(fs, "rate_ppm", p.rate_ppm.data(), static_cast<int>(p.rate_ppm.size()));
  fs << "}";
  if (s.free_running) fs << "free_running" << 1;
  if (s.write_time) fs << "write_time" << 1;
  if (!s.wand_path.empty()) {
    std::vector<double> flat;
    for (const auto& mk : s.wand_path)
      for (const auto& m : mk) flat.insert(flat.end(), m.data(), m.data() + 3);
    WriteNumbers(fs, "wand_path", flat.data(), static_cast<int>(flat.size()));
  }
  fs << "cameras"
     << "[";
  for (const SimCamera& c : s.cameras) {
    fs << "{"
       << "name" << c.name << "model" << CameraModelName(c.camera.model) << "width"
       << c.camera.width << "height" << c.camera.height;
    WriteNumbers(fs, "params", c.camera.params.data(), static_cast<int>(c.camera.params.size()));
    Eigen::Matrix<double, 3, 3, Eigen::RowMajor> R = c.cam_from_world.R();
    WriteNumbers(fs, "R", R.data(), 9);
    WriteNumbers(fs, "t", c.cam_from_world.translation.data(), 3);
    fs << "}";
  }
  fs << "]";
  fs << "occluders"
     << "[";
  for (const Box& b : s.occluders) {
    fs << "{";
    WriteNumbers(fs, "min", b.min.data(), 3);
    WriteNumbers(fs, "max", b.max.data(), 3);
    fs << "}";
  }
  fs << "]";
  return AtomicWriteFile(path, fs.releaseAndGetString(), error);
}

}  // namespace sim
}  // namespace vsn
