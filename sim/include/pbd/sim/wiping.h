// pbd/sim/wiping.h -- what a wiping task needs judged: which part of an object's top the
// tool point passed over (the success relation "wiped", world.h).
//
// The top of the object is a grid of kWipeCell-sized cells over its footprint (its box's
// x-y extent in its own frame). A cell counts as wiped once the tool point passed within
// the criterion's radius of its centre (horizontally, in the object's frame) while at most
// `wipe_above` above the top: the width a sponge or cloth in the hand would cover. The
// kinematic world (sim_world.h) marks cells with every integration step; a physics world
// does not track it (a task judged by it needs the kinematic world).
#pragma once

#include <Eigen/Core>

#include "pbd/sim/world.h"

namespace pbd::sim {

inline constexpr double kWipeCell = 0.01;  // m

// Marks the cells of `object` the tool point at `tool` (base_link) wipes now.
void markWiped(WorldObject& object, const Eigen::Vector3d& tool, const SuccessCriterion& criterion);

// The fraction of `object`'s top cells wiped so far (0 when none was marked).
double wipedFraction(const WorldObject& object);

}  // namespace pbd::sim
