// apps/serve_sim_world.h -- the world `pbd serve` shows: the simulated tabletop of sim/.
//
// A WorldProvider over a SimRig (apps/sim_pipeline.h): the objects of a scene file
// (sim/world.h) with grasping and pushing (sim/sim_world.h); RECORD OBJECT POSES and
// EXECUTE ACTION perceive it through the real perception on the simulated head Kinect
// (the rig's FrameLandmarkSource, paper Sec. II-D step 1); moving or shuffling objects
// from the page moves them in the simulated world.
//
// Snapshot (serve_world.h's document, plus two fields per object):
//   "table": { "pose": top centre, "size": [depth, width, height of the top above the floor] }
//   "objects": [ { "name", "pose" (centre), "size" (box extent, m), "shape" ("box", "cup",
//                  "plate", ... the scene file's word), "held_by": "right" | "left" | null } ]
// A held object's pose is where the hand carries it now.
#pragma once

#include <string>

#include "pbd/sim/world.h"
#include "serve_world.h"

namespace pbd::apps {
class SimRig;
}

namespace pbd::serve {

class SimServeWorld : public WorldProvider {
 public:
  // `rig` must outlive this.
  // The rig's world as it is now is the nominal scene: shuffles draw about its poses.
  explicit SimServeWorld(apps::SimRig& rig);

  std::string snapshotJson() const override;
  // Refused (nothing moves) for an unknown object, an object in a gripper, a
  // pose that is not rigid, not over the table top, or below it.
  Status moveObject(const std::string& name, const Pose& pose) override;
  LandmarkSource& landmarkSource() override;
  // sim::varyWorld on the nominal scene: a new situation as `pbd trial` draws them. Held
  // objects refuse (they are in a hand).
  Status drawSituation(std::uint64_t seed, std::vector<std::pair<std::string, Pose>>* poses,
                       std::string* sentence) const override;
  // sim::judgeSuccess of the scene's "success" on the world now; nullopt without one.
  std::optional<Status> judgeSuccessNow() const override;

 private:
  apps::SimRig& rig_;
  sim::World nominal_;
};

}  // namespace pbd::serve
