// libFuzzer harness: URDF robot descriptions (planning/robot_model.h, urdfdom underneath).
#include "fuzz_input.h"
#include "pbd/planning/robot_model.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  pbd::planning::RobotModel model;
  (void)pbd::planning::RobotModel::fromUrdfString(pbd::fuzz::bytes(data, size), &model);
  return 0;
}
