#include "host/lib/console/console_config.h"

#include <civetweb.h>
#include <lcm/lcm.h>

#include <algorithm>
#include <set>

#include "host/lib/util/args.h"
#include "vsn/edge_config_t.hpp"

namespace vsn {
namespace {

std::string FormDecode(const std::string& s) {
  std::string out(s.size() + 1, '\0');
  const int n =
      mg_url_decode(s.data(), static_cast<int>(s.size()), &out[0], static_cast<int>(out.size()), 1);
  out.resize(n < 0 ? 0 : static_cast<size_t>(n));
  return out;
}

}  // namespace

bool ParseConfigForm(const std::string& body, int num_cameras, int* camera,
                     EdgeConfigRequest* request, std::string* error) {
  EdgeConfigRequest r;
  bool have_camera = false;
  int cam = kAllCameras;
  std::set<std::string> seen;
  size_t pos = 0;
  while (pos <= body.size()) {
    size_t amp = body.find('&', pos);
    if (amp == std::string::npos) amp = body.size();
    const std::string pair = body.substr(pos, amp - pos);
    pos = amp + 1;
    if (pair.empty()) continue;
    const size_t eq = pair.find('=');
    const std::string key = FormDecode(pair.substr(0, eq));
    const std::string value = eq == std::string::npos ? "" : FormDecode(pair.substr(eq + 1));
    if (!seen.insert(key).second) {
      *error = "'" + key + "' given twice";
      return false;
    }
    long long i = 0;
    double d = 0;
    auto integer = [&](std::optional<int>* field) {
      if (value.empty()) return true;
      if (!ParseInt64(value, &i)) {
        *error = key + " '" + value + "' is not an integer";
        return false;
      }
      if (i < -(1LL << 31) || i >= (1LL << 31)) {
        *error = key + " " + value + " is out of range";
        return false;
      }
      *field = static_cast<int>(i);
      return true;
    };
    auto real = [&](std::optional<double>* field) {
      if (value.empty()) return true;
      if (!ParseFiniteDouble(value, &d)) {
        *error = key + " '" + value + "' is not a number";
        return false;
      }
      *field = d;
      return true;
    };
    if (key == "camera") {
      if (value == "all") {
        cam = kAllCameras;
      } else if (ParseInt64(value, &i) && i >= 0 && i < num_cameras) {
        cam = static_cast<int>(i);
      } else {
        *error = "camera '" + value + "' is neither `all` nor a camera id 0.." +
                 std::to_string(num_cameras - 1);
        return false;
      }
      have_camera = true;
    } else if (key == "threshold") {
      if (!integer(&r.threshold)) return false;
    } else if (key == "min_area") {
      if (!integer(&r.min_area)) return false;
    } else if (key == "max_area") {
      if (!integer(&r.max_area)) return false;
    } else if (key == "exposure_us") {
      if (!integer(&r.exposure_us)) return false;
    } else if (key == "gain") {
      if (!real(&r.gain)) return false;
    } else if (key == "frame_rate") {
      if (!real(&r.frame_rate)) return false;
    } else if (key == "mask") {
      if (value == "learn") {
        r.mask = edge_config_t::MASK_LEARN;
      } else if (value == "clear") {
        r.mask = edge_config_t::MASK_CLEAR;
      } else if (!value.empty()) {
        *error = "mask '" + value + "' is neither learn nor clear";
        return false;
      }
    } else {
      *error = "unknown setting '" + key + "'";
      return false;
    }
  }
  if (!have_camera) {
    *error = "no camera (camera=ID or camera=all)";
    return false;
  }
  if (r.Fields() == 0) {
    *error = "no setting given";
    return false;
  }
  *camera = cam;
  *request = r;
  return true;
}

ConsoleConfigSender::~ConsoleConfigSender() {
  if (lcm_) lcm_destroy(lcm_);
}

bool ConsoleConfigSender::Open(const std::string& url, int num_cameras, std::string* error) {
  lcm_ = lcm_create(url.empty() ? nullptr : url.c_str());
  if (!lcm_) {
    *error = "cannot open LCM provider '" + (url.empty() ? std::string("(default)") : url) +
             "' to send camera settings";
    return false;
  }
  num_cameras_ = num_cameras;
  return true;
}

int ConsoleConfigSender::Handle(const std::string& body, std::string* reply) {
  int camera = kAllCameras;
  EdgeConfigRequest request;
  std::string error;
  if (!ParseConfigForm(body, num_cameras_, &camera, &request, &error)) {
    *reply = error;
    return 400;
  }
  std::lock_guard<std::mutex> lock(mu_);
  // Increasing even for two posts within a microsecond.
  const int64_t sequence = std::max(EdgeConfigSequenceNow(), last_sequence_ + 1);
  std::vector<uint8_t> bytes;
  if (!EncodeEdgeConfig(request, camera, sequence, &bytes, &error)) {
    *reply = error;
    return 400;
  }
  const std::string channel = EdgeConfigChannel(camera);
  if (!lcm_ ||
      lcm_publish(lcm_, channel.c_str(), bytes.data(), static_cast<unsigned>(bytes.size())) != 0) {
    *reply = "cannot publish on " + channel;
    return 500;
  }
  last_sequence_ = sequence;
  sent_.push_back({camera, sequence, request.Fields()});
  if (sent_.size() > kKept) sent_.erase(sent_.begin());
  *reply =
      "{\"camera\":" + (camera == kAllCameras ? std::string("\"all\"") : std::to_string(camera)) +
      ",\"sequence\":" + std::to_string(sequence) + ",\"fields\":\"" +
      EdgeConfigFieldNames(request.Fields()) + "\"}";
  return 200;
}

std::vector<SentEdgeConfig> ConsoleConfigSender::Sent() const {
  std::lock_guard<std::mutex> lock(mu_);
  return sent_;
}

}  // namespace vsn
