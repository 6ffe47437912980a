// The fuzzers' assertion: a property that does not hold aborts, which
// libFuzzer reports as a crash with the input that broke it.
#pragma once

#include <cstdlib>

namespace vsn_fuzz {

inline void Require(bool ok) {
  if (!ok) std::abort();
}

}  // namespace vsn_fuzz
