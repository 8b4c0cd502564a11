// libFuzzer harness: PCD bytes (ascii, binary, binary_compressed; perception/cloud.h parsePcd).
#include "fuzz_input.h"
#include "pbd/perception/cloud.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  pbd::perception::PointCloud cloud;
  (void)pbd::perception::parsePcd(pbd::fuzz::bytes(data, size), "fuzz.pcd", &cloud);
  return 0;
}
