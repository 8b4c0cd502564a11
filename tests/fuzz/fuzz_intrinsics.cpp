// libFuzzer harness: camera intrinsics, JSON and ROS camera_info YAML (perception/camera_model.h
// loadIntrinsics). The first byte chooses the format.
#include "fuzz_input.h"
#include "pbd/perception/camera_model.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string suffix = data[0] & 1 ? ".yaml" : ".json";
  pbd::perception::CameraIntrinsics k;
  (void)pbd::perception::loadIntrinsics(pbd::fuzz::inputFile(data + 1, size - 1, suffix), &k);
  return 0;
}
