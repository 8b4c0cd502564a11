// tests/fuzz/fuzz_input.h -- what the libFuzzer harnesses share.
//
// A parser's contract under fuzzing: any bytes give a Status (or the parser's documented
// exception), never a crash, a sanitizer report, a hang or a leak. Parsers that only read
// files get the bytes through a file of this process in /dev/shm (memory, not disk).
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <fstream>
#include <string>

namespace pbd::fuzz {

inline std::string bytes(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

// Writes the input to /dev/shm/pbd-fuzz-<pid><suffix> (the parser chooses the format by
// suffix) and returns the path; the same path is rewritten by every run.
inline std::string inputFile(const std::uint8_t* data, std::size_t size, const std::string& suffix) {
  const std::string path = "/dev/shm/pbd-fuzz-" + std::to_string(getpid()) + suffix;
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data),
                                                               static_cast<std::streamsize>(size));
  return path;
}

}  // namespace pbd::fuzz
