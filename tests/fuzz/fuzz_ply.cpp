// libFuzzer harness: PLY files (perception/cloud.h loadPly).
#include "fuzz_input.h"
#include "pbd/perception/cloud.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  pbd::perception::PointCloud cloud;
  (void)pbd::perception::loadPly(pbd::fuzz::inputFile(data, size, ".ply"), &cloud);
  return 0;
}
