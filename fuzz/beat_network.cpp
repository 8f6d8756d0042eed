// The learned beat model's weights file (src/beat/learned/network_file.cpp).
// Its last 8 bytes are a checksum of the rest, which a mutation almost never
// keeps right: each input is loaded as given (the checksum check) and again
// with the checksum recomputed, so the fuzzer reaches the header and tensor
// checks behind it.
#include <cstring>
#include <vector>

#include "harness.hpp"
#include "robodance/beat/learned.hpp"

namespace robodance::fuzz {
namespace {

std::uint64_t fnv1a(const std::uint8_t* p, std::size_t n) {  // the file format's checksum
  std::uint64_t h = 1469598103934665603ull;
  for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

}  // namespace

bool beat_network(Bytes data) {
  quiet_warnings();
  bool ok = accepts([&] { beat::BeatNetwork::load_bytes("net.rdnn", data); });
  if (data.size() >= 24) {
    std::vector<std::uint8_t> fixed(data.begin(), data.end());
    const std::uint64_t h = fnv1a(fixed.data(), fixed.size() - 8);
    std::memcpy(fixed.data() + fixed.size() - 8, &h, sizeof h);
    ok = accepts([&] { beat::BeatNetwork::load_bytes("net.rdnn", fixed); }) || ok;
  }
  return ok;
}

}  // namespace robodance::fuzz
