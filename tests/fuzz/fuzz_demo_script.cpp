// libFuzzer harness: demonstration scripts (apps/sim_pipeline.h runDemoScript), run against
// a session over the simulated PR2 in the shipped tabletop scene, as `pbd demo-script`
// does. The rig (robot, world, head Kinect, executor) is made once: a new one per input
// would spend the run rendering; each input gets a fresh session and an empty library, so
// the actions of one input do not reach the next (the arms stay where the last one left them).
//
// Inputs of more than 8 lines or 2 KB are skipped: every RECORD OBJECT POSES renders and
// segments a frame (about a second under ASan), and a long script would pass the hang
// limit without any hang (scripts/fuzz.sh gives this harness 60 s: an 8-line seed took
// 5.8 CPU s, 21 s wall on a loaded machine).
#include <algorithm>
#include <cstdio>
#include <memory>

#include "fuzz_input.h"
#include "pbd/core/action_library.h"
#include "pbd/core/session.h"
#include "pbd/sim/world.h"
#include "sim_pipeline.h"

namespace {

pbd::apps::SimRig& rig() {
  static std::unique_ptr<pbd::apps::SimRig> made = [] {
    pbd::sim::World world;
    std::unique_ptr<pbd::apps::SimRig> r;
    if (!pbd::sim::loadWorld(pbd::sim::defaultScenePath(), &world).ok() ||
        !pbd::apps::SimRig::create(world, pbd::apps::SimRigOptions{}, &r).ok())
      std::abort();  // the shipped scene must load: nothing to fuzz otherwise
    return r;
  }();
  return *made;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 2048 || std::count(data, data + size, '\n') > 8) return 0;
  pbd::apps::SimRig& r = rig();
  const std::string path = "/dev/shm/pbd-fuzz-demo-" + std::to_string(getpid()) + ".db";
  for (const char* suffix : {"", "-wal", "-shm"}) std::remove((path + suffix).c_str());
  pbd::ActionLibrary library = pbd::ActionLibrary::open(path);
  pbd::Session session(r.robot(), r.landmarks(), r.executor(), nullptr, library);
  (void)pbd::apps::runDemoScript(pbd::fuzz::bytes(data, size), "fuzz.txt", session, r);
  return 0;
}
