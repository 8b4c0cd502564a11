// The thread bookkeeping: which threaded lids are on their threads (the nut-lid weld
// "o<i>:on" active, model.h), how far each has turned, and moving a free object with the
// lids on its threads. Internal to pbd::sim.
#pragma once

#include <cstddef>

#include "mujoco_world/physics.h"

namespace pbd::sim::mujoco {

// A free threaded lid i catches its thread when it is on the axis (within `capture` m),
// upright on it (within 10 deg), and at or past the thread's start (a lid comes down onto
// a neck until its thread meets the neck's; the lid's chamfer centres it). It catches at
// the angle its height says, its own turn about the axis kept (the weld's relative pose
// in the model's eq_data): the nut's turn and advance are set there, at rest, and the
// weld activated. Otherwise nothing changes.
void catchThread(Physics& p, std::size_t i, double capture);

// After each physics step, for every threaded lid: on the thread, its turn is added to
// ObjectIds::turned and it comes off once unscrewed kThreadRelease past the start; off
// it, it may catch it (catchThread).
void updateThreads(Physics& p, double capture);

// A debugging aid (off unless PBD_MUJOCO_TRACE is set): on stderr per threaded lid: the
// parent's pose and contacts (the table's, a finger's), the thread's state, the lid and
// the right hand (its mocap target and the hand body) in the parent's frame at the
// thread's start (mm, deg; yaw about the axis, tilt from it), the finger opening. It
// shows whether a hand turning a lid follows it up the thread, slips on it, pulls it
// sideways or turns the parent with it (task 10's failure).
void traceThreads(const Physics& p);

// Puts free object i at `pose`, at rest. A lid moved by itself leaves its thread (it may
// catch it again where it lands); a lid on the thread of the moved object goes along.
// Ends with mj_forward.
void moveFreeObject(Physics& p, std::size_t i, const Pose& pose);

}  // namespace pbd::sim::mujoco
