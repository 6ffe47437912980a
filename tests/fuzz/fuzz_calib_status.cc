// Fuzzes the checked decoder of vsn.calib_status_t (VSN_CALIB_STATUS), in C and C++:
// a buffer that passes vsn_calib_status_check() must decode with both
// generated decoders and re-encode to exactly the same bytes; anything else
// must be refused.
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "proto/vsn_check_calib_status.h"
#include "vsn/calib_status_t.hpp"
#include "vsn_calib_status_t.h"

namespace {

void Require(bool ok) {
  if (!ok) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > 1 << 16) return 0;
  const int len = static_cast<int>(size);
  char err[128];
  vsn_calib_status_t c;
  if (vsn_calib_status_decode_checked(data, len, &c, err, sizeof err) != 0) return 0;
  Require(c.num_cameras >= 0 && c.num_cameras <= VSN_CALIB_STATUS_T_MAX_CAMERAS);
  std::vector<uint8_t> out(static_cast<size_t>(vsn_calib_status_t_encoded_size(&c)));
  Require(static_cast<int>(out.size()) == len);
  Require(vsn_calib_status_t_encode(out.data(), 0, len, &c) == len);
  Require(std::memcmp(out.data(), data, static_cast<size_t>(len)) == 0);
  vsn_calib_status_t_decode_cleanup(&c);
  vsn::calib_status_t cpp;
  Require(cpp.decode(data, 0, len) == len);
  Require(cpp.getEncodedSize() == len);
  Require(cpp.encode(out.data(), 0, len) == len);
  Require(std::memcmp(out.data(), data, static_cast<size_t>(len)) == 0);
  return 0;
}
