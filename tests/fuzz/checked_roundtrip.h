// What every fuzzer of a checked LCM decoder (proto/vsn_check*.h) asserts: a
// buffer the checked decoder accepts satisfies the message's ranges, re-encodes
// with the generated C encoder to exactly the same bytes, and decodes and
// re-encodes with the generated C++ type to them too; anything else is refused
// (and must not crash or read past the buffer: libFuzzer's buffer is exactly
// `size` bytes, so ASan sees any overread).
#pragma once

#include <cstdint>
#include <cstring>
#include <vector>

#include "tests/fuzz/fuzz_require.h"

namespace vsn_fuzz {

// The generated C functions of one message type C (and its checked decoder).
template <typename C>
struct CCodec {
  int (*decode_checked)(const void* buf, int len, C* msg, char* err, int errlen);
  int (*encoded_size)(const C* msg);
  int (*encode)(void* buf, int offset, int maxlen, const C* msg);
  int (*decode_cleanup)(C* msg);
};

// The property above for data[0, len): check(const C&) asserts the message's
// ranges (Require). Returns whether the checked decoder accepted the buffer.
template <typename Cpp, typename C, typename Check>
bool CheckedRoundTrip(const CCodec<C>& codec, const uint8_t* data, int len, Check check) {
  char err[128];
  C c;
  if (codec.decode_checked(data, len, &c, err, sizeof err) != 0) return false;
  check(c);
  std::vector<uint8_t> out(static_cast<size_t>(codec.encoded_size(&c)));
  Require(static_cast<int>(out.size()) == len);
  Require(codec.encode(out.data(), 0, len, &c) == len);
  Require(std::memcmp(out.data(), data, static_cast<size_t>(len)) == 0);
  codec.decode_cleanup(&c);
  Cpp cpp;
  Require(cpp.decode(data, 0, len) == len);
  Require(cpp.getEncodedSize() == len);
  Require(cpp.encode(out.data(), 0, len) == len);
  Require(std::memcmp(out.data(), data, static_cast<size_t>(len)) == 0);
  return true;
}

}  // namespace vsn_fuzz
