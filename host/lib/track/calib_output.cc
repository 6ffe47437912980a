// The calibration monitor's outputs; see calib_output.h.
#include "host/lib/track/calib_output.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "host/lib/io/calibration_io.h"
#include "host/lib/util/io_util.h"
#include "host/lib/util/path_util.h"

namespace vsn {

const char* CalibStatusCsvHeader() {
  return "t_realtime_us,camera,state,rms_px,offset_px,correction_deg,correction_mm\n";
}

std::string CalibStatusCsvRows(const std::vector<CameraCalibStatus>& status, int64_t t_us) {
  std::string out;
  char buf[256];
  for (size_t c = 0; c < status.size(); ++c) {
    const CameraCalibStatus& s = status[c];
    if (s.state == CalibState::kUnused) continue;
    char rms[32] = "", off[32] = "";
    if (s.samples > 0) {
      std::snprintf(rms, sizeof rms, "%.4f", s.rms_px);
      std::snprintf(off, sizeof off, "%.4f", s.offset_px);
    }
    std::snprintf(buf, sizeof buf, "%lld,%zu,%s,%s,%s,%.4f,%.3f\n", static_cast<long long>(t_us), c,
                  CalibStateName(s.state), rms, off, s.correction_deg, s.correction_mm);
    out += buf;
  }
  return out;
}

void ToCalibStatusMessage(const CalibMonitor& monitor, int generation, int64_t trigger,
                          int64_t t_us, int64_t t_host_us, calib_status_t* msg) {
  msg->trigger = trigger;
  msg->t_realtime_us = t_us;
  msg->t_host_us = t_host_us;
  msg->generation = generation;
  msg->sigma_px = static_cast<float>(monitor.sigma_px());
  msg->false_alarms_per_hour = static_cast<float>(monitor.options().false_alarms_per_hour);
  const std::vector<CameraCalibStatus>& st = monitor.status();
  const size_t n = std::min<size_t>(st.size(), calib_status_t::MAX_CAMERAS);
  msg->cameras.resize(n);
  for (size_t c = 0; c < n; ++c) {
    const CameraCalibStatus& s = st[c];
    calib_camera_status_t& o = msg->cameras[c];
    o.camera = static_cast<int16_t>(c);
    o.state = static_cast<int8_t>(s.state);
    o.rms_px = static_cast<float>(s.samples > 0 ? s.rms_px : -1);
    o.offset_px = static_cast<float>(s.samples > 0 ? s.offset_px : -1);
    o.correction_deg = static_cast<float>(s.correction_deg);
    o.correction_mm = static_cast<float>(s.correction_mm);
    o.samples = s.samples;
    o.state_since_us = s.state_since_us;
  }
  msg->num_cameras = static_cast<int16_t>(n);
}

int NextCalibrationNumber(const std::string& dir) {
  int next = 1;
  for (const std::string& name : ListFolder(dir)) {
    const char* p = name.c_str();
    if (std::strncmp(p, "calibration-", 12) != 0) continue;
    char* end = nullptr;
    const long k = std::strtol(p + 12, &end, 10);
    if (end == p + 12 || std::strcmp(end, ".yaml") != 0 || k < 0 || k > 100000000) continue;
    next = std::max(next, static_cast<int>(k) + 1);
  }
  return next;
}

bool WriteCalibrationGeneration(const std::string& dir, const CalibrationResult& calib,
                                int64_t t_realtime_us, const std::vector<int>& changed, int* number,
                                std::string* path, std::string* error) {
  int k = std::max(*number, 1);
  char name[64];
  for (;; ++k) {
    std::snprintf(name, sizeof name, "/calibration-%04d.yaml", k);
    if (!FileExists(dir + name)) break;
  }
  CalibrationGeneration gen;
  gen.generation = k;
  gen.t_realtime_us = t_realtime_us;
  gen.changed_cameras = changed;
  std::string text;
  try {
    text = CalibrationToYaml(calib, &gen);
  } catch (const std::exception& e) {
    *error = dir + name + ": " + e.what();
    return false;
  }
  if (!AtomicWriteFile(dir + name, text, error)) return false;
  *number = k;
  *path = dir + name;
  return true;
}

std::string CalibHistoryText(const CalibMonitor& monitor, int64_t t0_us) {
  std::string out;
  char buf[256];
  for (const CalibEvent& e : monitor.history()) {
    if (e.refined) {
      std::snprintf(buf, sizeof buf,
                    "  cam%d refined at trigger %lld (t %+.2f s), correction %.4f deg, %.2f mm "
                    "(rotation sd %.4f deg)\n",
                    e.camera, static_cast<long long>(e.trigger),
                    static_cast<double>(e.t_us - t0_us) * 1e-6, e.correction_deg, e.correction_mm,
                    e.sd_deg);
      out += buf;
      continue;
    }
    int n = std::snprintf(buf, sizeof buf, "  cam%d %s -> %s at trigger %lld (t %+.2f s)", e.camera,
                          CalibStateName(e.from), CalibStateName(e.to),
                          static_cast<long long>(e.trigger),
                          static_cast<double>(e.t_us - t0_us) * 1e-6);
    if (e.to == CalibState::kRecovering && n > 0 && n < static_cast<int>(sizeof buf))
      std::snprintf(buf + n, sizeof buf - n, ", correction %.3f deg, %.1f mm", e.correction_deg,
                    e.correction_mm);
    out += buf;
    out += '\n';
  }
  return out;
}

}  // namespace vsn
