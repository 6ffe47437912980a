// Fuzzes the checked decoder of vsn.rigid_body_t (VSN_BODIES), in C and C++
// (checked_roundtrip.h).
#include <cstdint>

#include "proto/vsn_check_rigid_body.h"
#include "tests/fuzz/checked_roundtrip.h"
#include "vsn/rigid_body_t.hpp"
#include "vsn_rigid_body_t.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > 1 << 16) return 0;
  const vsn_fuzz::CCodec<vsn_rigid_body_t> codec = {
      vsn_rigid_body_decode_checked, vsn_rigid_body_t_encoded_size, vsn_rigid_body_t_encode,
      vsn_rigid_body_t_decode_cleanup};
  vsn_fuzz::CheckedRoundTrip<vsn::rigid_body_t>(
      codec, data, static_cast<int>(size), [](const vsn_rigid_body_t& c) {
        vsn_fuzz::Require(c.num_bodies >= 0 && c.num_bodies <= VSN_RIGID_BODY_T_MAX_BODIES);
      });
  return 0;
}
