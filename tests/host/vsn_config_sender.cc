// Publishes vsn.edge_config_t messages to one edge, for
// tests/host/test_cameras_live.sh:
//   vsn_config_sender URL CAMERA_ID
//     hostile ones: wrong size, wrong fingerprint, values out of range,
//     unknown field bits, another camera's id, garbage. The edge must count
//     each as malformed and apply none. Prints the number sent.
//   vsn_config_sender URL CAMERA_ID --replay SEQUENCE THRESHOLD
//     one valid config setting the threshold, with the sequence given (a
//     repeat or an old one: the edge must ignore it).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <lcm/lcm.h>

#include "vsn/edge_config_t.hpp"

namespace {

std::vector<uint8_t> Encode(const vsn::edge_config_t& m) {
  std::vector<uint8_t> b(static_cast<size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3 && !(argc == 6 && std::string(argv[3]) == "--replay")) {
    std::fprintf(stderr, "usage: vsn_config_sender URL CAMERA_ID [--replay SEQUENCE THRESHOLD]\n");
    return 2;
  }
  const int cam = std::atoi(argv[2]);
  lcm_t* lcm = lcm_create(argv[1]);
  if (!lcm) {
    std::fprintf(stderr, "vsn_config_sender: cannot open %s\n", argv[1]);
    return 1;
  }
  // A config that would be applied (threshold 1, every blob in view), each
  // copy spoiled in one way. Sequences far in the future: if one slipped
  // through, the edge would ignore every later good config, which the test sees.
  vsn::edge_config_t good{};
  good.camera_id = static_cast<int16_t>(cam);
  good.sequence = 4102444800000000LL;  // 2100-01-01
  good.fields = vsn::edge_config_t::FIELD_THRESHOLD;
  good.threshold = 1;
  if (argc == 6) {
    vsn::edge_config_t r = good;
    r.sequence = std::atoll(argv[4]);
    r.threshold = static_cast<int16_t>(std::atoi(argv[5]));
    const std::vector<uint8_t> b = Encode(r);
    const std::string channel = "VSN_CONFIG_" + std::to_string(cam);
    const int rc = lcm_publish(lcm, channel.c_str(), b.data(), static_cast<unsigned>(b.size()));
    lcm_destroy(lcm);
    std::printf("%d\n", rc == 0 ? 1 : 0);
    return rc == 0 ? 0 : 1;
  }
  std::vector<std::vector<uint8_t>> bad;
  std::vector<std::string> channels;
  const std::string ch = "VSN_CONFIG_" + std::to_string(cam);
  auto add = [&](const std::vector<uint8_t>& b, const std::string& c) {
    bad.push_back(b);
    channels.push_back(c);
  };
  std::vector<uint8_t> b = Encode(good);
  add(std::vector<uint8_t>(b.begin(), b.end() - 1), ch);  // truncated
  std::vector<uint8_t> longer = b;
  longer.push_back(0);
  add(longer, ch);  // a byte too many
  std::vector<uint8_t> fp = b;
  fp[0] ^= 0x5a;
  add(fp, ch);  // wrong fingerprint
  vsn::edge_config_t m = good;
  m.threshold = 999;
  add(Encode(m), ch);  // out of range
  m = good;
  m.fields = 1 << 20;
  add(Encode(m), ch);  // unknown field bit
  m = good;
  m.fields = 0;
  add(Encode(m), ch);  // no field
  m = good;
  m.sequence = -1;
  add(Encode(m), ch);  // bad sequence
  m = good;
  m.fields = vsn::edge_config_t::FIELD_GAIN;
  m.gain = std::nanf("");
  add(Encode(m), ch);  // NaN
  m = good;
  m.camera_id = static_cast<int16_t>(cam + 1);
  add(Encode(m), ch);  // another camera's id on this camera's channel
  m = good;
  add(Encode(m), "VSN_CONFIG_all");         // this camera's id on the broadcast channel
  add(std::vector<uint8_t>(46, 0xff), ch);  // garbage of the right size
  add(std::vector<uint8_t>(3, 0x00), ch);   // garbage, short
  int sent = 0;
  for (size_t i = 0; i < bad.size(); ++i)
    if (lcm_publish(lcm, channels[i].c_str(), bad[i].data(),
                    static_cast<unsigned>(bad[i].size())) == 0)
      sent++;
  lcm_destroy(lcm);
  std::printf("%d\n", sent);
  return sent == static_cast<int>(bad.size()) ? 0 : 1;
}
