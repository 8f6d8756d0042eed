// The libFuzzer entry of one harness (ROBODANCE_FUZZ_HARNESS names it; see
// fuzz/CMakeLists.txt). A refusal with robodance::Error is a normal outcome;
// any other exception escapes, aborts, and libFuzzer keeps the input.
#include <cstddef>
#include <cstdint>

#include "harness.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  robodance::fuzz::ROBODANCE_FUZZ_HARNESS(robodance::fuzz::Bytes(data, size));
  return 0;
}
