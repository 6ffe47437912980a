// Ground truth files of a simulated dataset (DATASET/truth/).
#include <algorithm>
#include <charconv>
#include <cstdio>

#include <opencv2/core.hpp>

#include "host/lib/camera/camera.h"
#include "host/lib/util/io_util.h"
#include "host/lib/util/yaml_util.h"
#include "tools/vsnsim/sim.h"

namespace vsn {
namespace sim {

namespace {

// Appends `,x` with `digits` decimals: std::to_chars is correctly rounded,
// so the text equals printf's "%.*f", at a fraction of its cost (glibc's
// printf dominated writing a 34-million-row truth file).
void AppendFixed(std::string* out, double x, int digits) {
  char buf[64];
  buf[0] = ',';
  const auto r = std::to_chars(buf + 1, buf + sizeof buf, x, std::chars_format::fixed, digits);
  out->append(buf, r.ptr);
}

void AppendInt(std::string* out, long long x) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  out->append(buf, r.ptr);
}

std::string LabelledCsv(const std::vector<Truth::LabelledBlob>& blobs) {
  std::string out = "frame,camera,marker,u,v,u_true,v_true\n";
  out.reserve(blobs.size() * 72 + 64);
  for (const auto& b : blobs) {
    AppendInt(&out, static_cast<long long>(b.frame));
    out += ',';
    AppendInt(&out, b.camera);
    out += ',';
    AppendInt(&out, b.marker);
    AppendFixed(&out, b.uv.x(), 7);
    AppendFixed(&out, b.uv.y(), 7);
    AppendFixed(&out, b.uv_true.x(), 7);
    AppendFixed(&out, b.uv_true.y(), 7);
    out += '\n';
  }
  return out;
}

}  // namespace

bool WriteCameraPoses(const std::string& path, const Scene& scene, int64_t num_frames,
                      std::string* error) {
  std::string out = "trigger,camera,qw,qx,qy,qz,tx,ty,tz\n";
  char buf[256];
  auto row = [&](int64_t k, int c) {
    const Rigid3d p = CameraPoseAt(scene, c, k);
    std::snprintf(buf, sizeof buf, "%lld,%d,%.12f,%.12f,%.12f,%.12f,%.9f,%.9f,%.9f\n",
                  static_cast<long long>(k), c, p.rotation.w(), p.rotation.x(), p.rotation.y(),
                  p.rotation.z(), p.translation.x(), p.translation.y(), p.translation.z());
    out += buf;
  };
  const int M = static_cast<int>(scene.cameras.size());
  for (int c = 0; c < M; ++c) row(0, c);
  const int64_t second = std::max<int64_t>(1, static_cast<int64_t>(scene.fps));
  for (const CameraMotion& m : scene.camera_motions) {
    if (m.camera >= M) continue;
    if (m.deg_per_min == 0) {
      if (m.trigger > 0 && m.trigger < num_frames) row(m.trigger, m.camera);
      continue;
    }
    for (int64_t k = second; k < num_frames; k += second) row(k, m.camera);
    if (num_frames > 1) row(num_frames - 1, m.camera);
  }
  return AtomicWriteFile(path, out, error);
}

bool WriteTruth(const std::string& dir, const Truth& truth, const Scene& scene,
                std::string* error) {
  if (!MakeDirs(dir, error)) return false;
  {
    cv::FileStorage fs(
        ".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    fs << "num_cameras" << static_cast<int>(truth.cam_from_world.size());
    for (size_t i = 0; i < truth.cam_from_world.size(); ++i) {
      const Rigid3d& p = truth.cam_from_world[i];
      fs << ("cam" + std::to_string(i)) << "{";
      if (i < scene.cameras.size()) fs << "name" << scene.cameras[i].name;
      fs << "R" << ToCvMat(p.R());
      fs << "t" << ToCvMat(p.translation);
      fs << "center" << ToCvMat(p.Center());
      fs << "}";
    }
    if (!AtomicWriteFile(dir + "/cameras.yaml", fs.releaseAndGetString(), error)) return false;
  }
  {
    std::string out = "frame,ax,ay,az,bx,by,bz";
    if (scene.wand.markers == 3) out += ",cx,cy,cz";
    out += "\n";
    out.reserve(truth.wand_frames.size() * 128 + 64);
    for (size_t i = 0; i < truth.wand_frames.size(); ++i) {
      AppendInt(&out, static_cast<long long>(truth.wand_frames[i]));
      for (const auto& m : truth.wand_markers[i])
        for (int a = 0; a < 3; ++a) AppendFixed(&out, m[a], 9);
      out += '\n';
    }
    if (!AtomicWriteFile(dir + "/wand.csv", out, error)) return false;
  }
  if (!MakeDirs(dir + "/cameras", error)) return false;
  for (size_t i = 0; i < truth.cameras.size(); ++i)
    if (!WriteCameraFile(dir + "/cameras/cam" + std::to_string(i) + ".yaml", truth.cameras[i],
                         error))
      return false;
  if (!truth.points.empty()) {
    std::string out = "point,x,y,z\n";
    for (size_t i = 0; i < truth.points.size(); ++i) {
      AppendInt(&out, static_cast<long long>(i));
      for (int a = 0; a < 3; ++a) AppendFixed(&out, truth.points[i][a], 9);
      out += '\n';
    }
    if (!AtomicWriteFile(dir + "/points.csv", out, error)) return false;
  }
  if (!AtomicWriteFile(dir + "/blobs_labelled.csv", LabelledCsv(truth.blobs), error)) return false;
  if (scene.has_triangle &&
      !AtomicWriteFile(dir + "/triangle_labelled.csv", LabelledCsv(truth.triangle_blobs), error))
    return false;
  {
    std::string out = "frame,camera\n";
    char buf[64];
    for (const auto& f : truth.dropped_frames) {
      std::snprintf(buf, sizeof buf, "%lld,%d\n", static_cast<long long>(f.frame), f.camera);
      out += buf;
    }
    if (!AtomicWriteFile(dir + "/dropped_frames.csv", out, error)) return false;
  }
  if (!truth.clocks.empty()) {
    // Board time = (1 + rate) * true time + offset; frame 0 at true time phase.
    std::string out = "camera,offset_s,rate_ppm,phase_s\n";
    char buf[128];
    for (size_t c = 0; c < truth.clocks.size(); ++c) {
      const Truth::Clock& k = truth.clocks[c];
      std::snprintf(buf, sizeof buf, "%zu,%.12g,%.9g,%.12g\n", c, k.offset_s, k.rate * 1e6,
                    k.phase_s);
      out += buf;
    }
    if (!AtomicWriteFile(dir + "/clocks.csv", out, error)) return false;
  }
  if (!scene.camera_motions.empty() &&
      !WriteCameraPoses(dir + "/camera_poses.csv", scene, scene.num_frames, error))
    return false;
  return WriteScene(dir + "/scene.yaml", scene, error);
}

}  // namespace sim
}  // namespace vsn
