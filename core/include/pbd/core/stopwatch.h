// pbd/core/stopwatch.h -- wall time and CPU time of the calling thread over one stretch of
// work, for the latency reports (a stage's CPU time is what it cost; its wall time also
// holds what it waited for: a core on a loaded machine, another thread, a lock).
#pragma once

#include <time.h>

#include <chrono>

namespace pbd {

// CPU time of the calling thread, ms (CLOCK_THREAD_CPUTIME_ID).
inline double threadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

// One stage's cost: wall-clock and calling-thread CPU milliseconds.
struct StageTime {
  double wall_ms = 0.0;
  double cpu_ms = 0.0;
  StageTime& operator+=(const StageTime& other) {
    wall_ms += other.wall_ms;
    cpu_ms += other.cpu_ms;
    return *this;
  }
};

// Started at construction; elapsed() is the time since then on both clocks.
class Stopwatch {
 public:
  Stopwatch() : wall_start_(std::chrono::steady_clock::now()), cpu_start_(threadCpuMs()) {}
  StageTime elapsed() const {
    StageTime t;
    t.wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - wall_start_).count();
    t.cpu_ms = threadCpuMs() - cpu_start_;
    return t;
  }

 private:
  std::chrono::steady_clock::time_point wall_start_;
  double cpu_start_;
};

}  // namespace pbd
