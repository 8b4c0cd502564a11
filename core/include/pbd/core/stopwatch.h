// pbd/core/stopwatch.h -- wall time and CPU time of the calling thread over one stretch of
// work, for the latency reports (a stage's CPU time is what it cost; its wall time also
// holds what it waited for: a core on a loaded machine, another thread, a lock).
#pragma once

#include <chrono>

namespace pbd {

// CPU time of the calling thread, ms (POSIX CLOCK_THREAD_CPUTIME_ID; defined in
// stopwatch.cpp so that the public header needs the standard library only).
double threadCpuMs();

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
