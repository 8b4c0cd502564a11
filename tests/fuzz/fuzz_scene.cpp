// libFuzzer harness: scene JSON (sim/world.h parseWorld).
#include "fuzz_input.h"
#include "pbd/sim/world.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  pbd::sim::World world;
  (void)pbd::sim::parseWorld(pbd::fuzz::bytes(data, size), "fuzz.json", &world);
  return 0;
}
