// Fuzzes the checked decoder of vsn.calib_status_t (VSN_CALIB_STATUS), in C and
// C++ (checked_roundtrip.h).
#include <cstdint>

#include "proto/vsn_check_calib_status.h"
#include "tests/fuzz/checked_roundtrip.h"
#include "vsn/calib_status_t.hpp"
#include "vsn_calib_status_t.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > 1 << 16) return 0;
  const vsn_fuzz::CCodec<vsn_calib_status_t> codec = {
      vsn_calib_status_decode_checked, vsn_calib_status_t_encoded_size, vsn_calib_status_t_encode,
      vsn_calib_status_t_decode_cleanup};
  vsn_fuzz::CheckedRoundTrip<vsn::calib_status_t>(
      codec, data, static_cast<int>(size), [](const vsn_calib_status_t& c) {
        vsn_fuzz::Require(c.num_cameras >= 0 && c.num_cameras <= VSN_CALIB_STATUS_T_MAX_CAMERAS);
      });
  return 0;
}
