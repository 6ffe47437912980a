// Fuzzes the checked decoders of the camera messages, vsn.blob_list_t and
// vsn.edge_status_t, in C and C++ (checked_roundtrip.h), on the same bytes.
#include <cstdint>

#include "proto/vsn_check.h"
#include "tests/fuzz/checked_roundtrip.h"
#include "vsn/blob_list_t.hpp"
#include "vsn/edge_status_t.hpp"
#include "vsn_blob_list_t.h"
#include "vsn_edge_status_t.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > 1 << 16) return 0;
  const int len = static_cast<int>(size);
  const vsn_fuzz::CCodec<vsn_blob_list_t> blobs = {
      vsn_blob_list_decode_checked, vsn_blob_list_t_encoded_size, vsn_blob_list_t_encode,
      vsn_blob_list_t_decode_cleanup};
  const vsn_fuzz::CCodec<vsn_edge_status_t> status = {
      vsn_edge_status_decode_checked, vsn_edge_status_t_encoded_size, vsn_edge_status_t_encode,
      vsn_edge_status_t_decode_cleanup};
  vsn_fuzz::CheckedRoundTrip<vsn::blob_list_t>(blobs, data, len, [](const vsn_blob_list_t&) {});
  vsn_fuzz::CheckedRoundTrip<vsn::edge_status_t>(status, data, len,
                                                 [](const vsn_edge_status_t&) {});
  return 0;
}
