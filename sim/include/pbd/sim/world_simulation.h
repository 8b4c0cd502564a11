// pbd/sim/world_simulation.h -- what the simulated robot does to the world of objects,
// behind one interface with two implementations:
//   - SimWorld (sim_world.h): kinematic rules, no physics engine (grasped objects move
//     rigidly with the hand, released ones settle at once);
//   - MujocoWorld (mujoco_world.h, when built with PBD_WITH_MUJOCO): contact physics
//     (objects held by the fingers' friction, falling and settling from contacts).
// apps::SimRig picks one (SimRigOptions::physics); the apps, the head-Kinect renderer
// and `pbd serve` only see this interface.
//
// Thread-safety (both implementations): the world is updated from the robot's
// integration thread through SimRobot's hooks; every method may be called from any
// thread and world() returns a consistent copy.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "pbd/core/action.h"
#include "pbd/core/se3.h"
#include "pbd/core/status.h"
#include "pbd/sim/world.h"

namespace pbd::sim {

// The PR2 gripper facts both world simulations share (robots/pr2/pr2.urdf, gripper_v0):
// the tool point (fingertip centre, {r,l}_gripper_tool_frame) 0.18 m along the wrist roll
// link's x, and the widest opening, 90 mm. The URDF agrees: at the finger joints' upper
// limit (0.548 rad) the finger link (tip joint at x 0.09137, y 0.00495 from a joint 0.01
// off the palm's axis) and the tip pad's box (inner face 0.0158 inside the tip joint) put
// each pad 0.01 + 0.09137 sin 0.548 + 0.00495 cos 0.548 - 0.0158 = 0.046 m from the axis:
// 92 mm apart (and -2 mm, touching, at 0 rad).
inline constexpr double kPr2ToolOffset = 0.18;
inline constexpr double kPr2MaxOpening = 0.09;

// One grasp or release, in order, for reports and for judging a trial ("grasp missed").
struct WorldEvent {
  // kDropped: a held object slipped out of the fingers while the gripper stayed closed
  // (physics only; the kinematic world never drops).
  // kPhysicsUnstable: the physics engine met a NaN, Inf or huge value and reset its state
  // (physics only): what follows says nothing about the task. `arm` is meaningless, detail
  // says what went wrong where.
  // kArmInTable: an arm link reached into the table top (MuJoCo with arm contact only):
  // object "table", detail the link. MuJoCo computes no contact between the kinematic arm
  // links and the table (both are welded to the world), so the arm passes through it and
  // this is a geometric check of each link's shape against the top, not a contact.
  enum class Kind { kGrasped, kReleased, kGraspMissed, kPushed, kDropped, kPhysicsUnstable, kArmInTable };
  Kind kind = Kind::kGrasped;
  Arm arm = Arm::kRight;
  std::string object;  // empty for kGraspMissed
  // kReleased: where it came to rest ("table", "floor", "plate", "inside bowl", ...).
  std::string detail;
};
const char* toString(WorldEvent::Kind kind);
// The detail of the first kPhysicsUnstable event of `events`, if there is one.
std::optional<std::string> firstInstability(const std::vector<WorldEvent>& events);

class WorldSimulation {
 public:
  virtual ~WorldSimulation() = default;

  // A consistent copy of the world now (objects in hand where the hand is).
  virtual World world() const = 0;
  // The object held by `arm`, if any.
  virtual std::optional<std::string> held(Arm arm) const = 0;
  virtual std::vector<WorldEvent> events() const = 0;
  // The tool frame (fingertip centre) of `arm` for joints `q`, in base_link.
  virtual Pose toolPose(Arm arm, const Eigen::VectorXd& q) const = 0;
  // Resets the objects (drops anything held, clears the events) without touching the
  // robot. An error (the world unchanged) when the implementation cannot model it.
  virtual Status setWorld(World world) = 0;
  // Puts the object called `name` at `pose` (base_link), as a person rearranging the
  // table between demonstration and execution; what the grippers hold stays held.
  // An error naming the object when there is none of that name or a gripper holds it;
  // nothing moves then. The caller checks the pose is sensible (rigid, on the table).
  virtual Status moveObject(const std::string& name, const Pose& pose) = 0;
};

}  // namespace pbd::sim
