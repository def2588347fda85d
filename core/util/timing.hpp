#pragma once
// Wall-clock milliseconds for the timings the reports carry.
#include <chrono>

namespace graft {

inline double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace graft
