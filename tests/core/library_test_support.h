// Random actions and exact comparison, shared by the library tests and the crash
// test's writer process (which cannot link GoogleTest: it must stay a plain program).
#pragma once

#include <random>
#include <string>

#include "pbd/core/action.h"

namespace pbd::test {

// A valid action with 0-3 landmarks (objects with up to `max_points` model points,
// markers), 1-6 steps whose frames are random landmarks or the base, random rigid
// poses, random grippers and 0 or 7 joint values per arm state.
Action randomAction(std::mt19937& rng, const std::string& name, int max_points = 64);

// `action` with 1-3 random edits (move a pose, toggle a gripper, change a frame,
// delete or append a step, add a landmark); still valid.
Action randomlyEdited(Action action, std::mt19937& rng);

// Empty when `a` and `b` are equal: name, landmarks (every field, points exactly),
// steps (frame, gripper, joints exactly; poses to `pose_tolerance` per matrix entry,
// 0 for bit-exact). Else a description of the first difference. Ids are compared
// only when `compare_ids`.
std::string differenceBetween(const Action& a, const Action& b, double pose_tolerance = 0.0,
                              bool compare_ids = false);

}  // namespace pbd::test
