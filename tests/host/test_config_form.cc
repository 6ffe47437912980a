// The live page's camera settings (host/lib/console/console_config.h): POST /config
// bodies parsed into an edge config request or refused with a one-line
// reason, and a sender on memq:// publishing them with increasing sequence
// numbers (no network).
#include <string>
#include <vector>

#include "host/lib/console/console_config.h"
#include "vsn/edge_config_t.hpp"
#include "tests/cmocka_cxx.h"

using vsn::EdgeConfigRequest;
using vsn::ParseConfigForm;

namespace {

void test_parses_settings(void**) {
  int cam = -2;
  EdgeConfigRequest r;
  std::string e;
  assert_true(ParseConfigForm("camera=3&threshold=60&exposure_us=400", 8, &cam, &r, &e));
  assert_int_equal(cam, 3);
  assert_int_equal(*r.threshold, 60);
  assert_int_equal(*r.exposure_us, 400);
  assert_false(r.gain.has_value());
  assert_int_equal(r.Fields(),
                   vsn::edge_config_t::FIELD_THRESHOLD | vsn::edge_config_t::FIELD_EXPOSURE);

  r = EdgeConfigRequest();
  assert_true(ParseConfigForm("camera=all&mask=learn&gain=1.5&frame_rate=90&min_area=2&max_area=0",
                              8, &cam, &r, &e));
  assert_int_equal(cam, vsn::kAllCameras);
  assert_int_equal(r.mask, vsn::edge_config_t::MASK_LEARN);
  assert_true(*r.gain == 1.5 && *r.frame_rate == 90.0);
  assert_int_equal(*r.min_area, 2);
  assert_int_equal(*r.max_area, 0);

  // Percent-encoding, and the form's blank fields ignored.
  r = EdgeConfigRequest();
  assert_true(ParseConfigForm("camera=%30&threshold=6%30&gain=&mask=&", 8, &cam, &r, &e));
  assert_int_equal(cam, 0);
  assert_int_equal(*r.threshold, 60);
  assert_int_equal(r.Fields(), vsn::edge_config_t::FIELD_THRESHOLD);
}

void test_refuses_bad_bodies(void**) {
  const struct {
    const char* body;
    const char* reason;
  } kBad[] = {
      {"", "no camera"},
      {"threshold=60", "no camera"},
      {"camera=0", "no setting given"},
      {"camera=0&threshold=&gain=", "no setting given"},
      {"camera=8&threshold=60", "camera '8' is neither `all` nor a camera id 0..7"},
      {"camera=-1&threshold=60", "camera '-1'"},
      {"camera=x&threshold=60", "camera 'x'"},
      {"camera=0&threshold=abc", "threshold 'abc' is not an integer"},
      {"camera=0&threshold=6.5", "threshold '6.5' is not an integer"},
      {"camera=0&exposure_us=99999999999", "exposure_us 99999999999 is out of range"},
      {"camera=0&gain=nan", "gain 'nan' is not a number"},
      {"camera=0&brightness=3", "unknown setting 'brightness'"},
      {"camera=0&threshold=1&threshold=2", "'threshold' given twice"},
      {"camera=0&mask=forget", "mask 'forget' is neither learn nor clear"},
  };
  for (const auto& b : kBad) {
    int cam = 5;
    EdgeConfigRequest r;
    std::string e;
    assert_false(ParseConfigForm(b.body, 8, &cam, &r, &e));
    if (e.find(b.reason) == std::string::npos || e.find('\n') != std::string::npos)
      fail_msg("'%s': reason '%s', want '%s'", b.body, e.c_str(), b.reason);
    assert_int_equal(cam, 5);  // untouched
  }
}

void test_sender(void**) {
  vsn::ConsoleConfigSender unopened;
  std::string reply;
  assert_int_equal(unopened.Handle("camera=0", &reply), 400);
  assert_int_equal(unopened.Handle("camera=all&threshold=60", &reply), 500);
  assert_string_equal(reply.c_str(), "cannot publish on VSN_CONFIG_all");
  assert_true(unopened.Sent().empty());

  vsn::ConsoleConfigSender s;
  std::string e;
  assert_true(s.Open("memq://", 4, &e));
  // Out of range: refused by the edge's own check, before anything is sent.
  assert_int_equal(s.Handle("camera=1&threshold=300", &reply), 400);
  assert_string_equal(reply.c_str(), "threshold 300 is not in 0..255");
  assert_true(s.Sent().empty());
  for (size_t i = 0; i < vsn::ConsoleConfigSender::kKept + 2; ++i)
    assert_int_equal(s.Handle("camera=all&threshold=60", &reply), 200);
  assert_int_equal(s.Handle("camera=2&gain=2", &reply), 200);
  assert_true(reply.find("\"camera\":2,") != std::string::npos);
  assert_true(reply.find("\"fields\":\"gain\"") != std::string::npos);
  const std::vector<vsn::SentEdgeConfig> sent = s.Sent();
  assert_int_equal(sent.size(), vsn::ConsoleConfigSender::kKept);
  for (size_t i = 1; i < sent.size(); ++i) assert_true(sent[i].sequence > sent[i - 1].sequence);
  assert_int_equal(sent.back().camera, 2);
  assert_int_equal(sent.back().fields, vsn::edge_config_t::FIELD_GAIN);
  assert_int_equal(sent.front().camera, vsn::kAllCameras);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_parses_settings),
      cmocka_unit_test(test_refuses_bad_bodies),
      cmocka_unit_test(test_sender),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
