// FFTW's planner (making and destroying plans) is not thread-safe; every
// plan the beat layer makes takes this one lock, files analysed in parallel
// (`-j N`) and a committee's members in their threads alike (not installed).
#pragma once
#include <mutex>

namespace robodance::beat::detail {
std::mutex& fftw_planner_mutex();  ///< defined in stft.cpp
}  // namespace robodance::beat::detail
