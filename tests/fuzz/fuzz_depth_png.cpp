// libFuzzer harness: 16-bit depth PNGs (perception/image.h readDepthPng, OpenCV's decoder).
#include "fuzz_input.h"
#include "pbd/perception/image.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  pbd::perception::DepthImage depth;
  (void)pbd::perception::readDepthPng(pbd::fuzz::inputFile(data, size, ".png"), &depth);
  return 0;
}
