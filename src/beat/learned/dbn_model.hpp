// The beat DBN's state space, shared by the offline Viterbi and the causal
// forward filter (not installed).
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "robodance/beat/learned.hpp"

namespace robodance::beat::detail {

// Two lanes (GCC's and Clang's vector extension; SSE2 on x86) for the loops
// over states GCC would keep scalar: a running maximum, a select.
typedef double Doubles2 __attribute__((vector_size(16)));
typedef std::int64_t Ints2 __attribute__((vector_size(16)));

struct DbnModel {
  std::vector<int> interval;       // beat period of each tempo state [frames], ascending
  std::vector<std::size_t> offset; // first state of each tempo; offset.back() = states
  // The beat region of each tempo, centred on the beat (position 0): the
  // positions p < after[i] and p >= interval[i] - before[i], region[i] in all.
  std::vector<int> region, before, after;
  bool at_beat(std::size_t tempo, int p) const { return p < after[tempo] || p >= interval[tempo] - before[tempo]; }
  std::vector<double> prior;       // per-frame log tempo prior
  std::vector<double> log_trans;   // tempos x tempos, from-major
  // The tempi each tempo i can change to, to_lo[i]..to_hi[i]-1: those whose
  // transition is possible (a contiguous run, the periods being sorted).
  std::vector<std::size_t> to_lo, to_hi;
  explicit DbnModel(const BeatDbnConfig& cfg);
  double bpm(std::size_t tempo, double frame_rate_hz) const;
};

}  // namespace robodance::beat::detail
