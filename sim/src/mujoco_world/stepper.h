// The stepper: the hands' and arm links' targets and the grippers, and the physics
// stepped towards them (control, stepping, timing). Every physics step of
// options.timestep: the mocap bodies move along the segment (slerp for the rotation) from
// where the hands and arm links were to their targets, each finger actuator's target slews towards its goal at finger_speed, MuJoCo
// steps, an unstable step is reported (grasps.unstable), the threads are updated
// (threads.h) and, with a trace period, traced. After each advance the grasp bookkeeping
// sees the contacts (grasps.afterSteps; pushes not while a gripper is settling).
// Internal to pbd::sim; not thread-safe (MujocoWorld holds its mutex around every use).
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <vector>

#include "mujoco_world/grasps.h"
#include "mujoco_world/physics.h"
#include "pbd/sim/mujoco_world.h"

namespace pbd::sim::mujoco {

// Where the kinematically driven bodies are (or are headed): the hands' tool poses
// (indexed by Arm) and the arm link shapes' poses (parallel to the model's arm links,
// model.h ArmLinks; empty without arm contact).
struct DrivenPoses {
  std::array<Pose, 2> hands = {Pose::Identity(), Pose::Identity()};
  std::vector<Pose> arm_links;
};

class Stepper {
 public:
  // `control_period`: the robot's, s (one followHands). `trace_period`: s of physics
  // between thread traces (traceThreads), 0 for none. The options are assumed valid.
  Stepper(const MujocoWorldOptions& options, double control_period, double trace_period, Physics& physics,
          Grasps& grasps)
      : options_(options), control_period_(control_period), trace_period_(trace_period), p_(physics), grasps_(grasps) {}

  // The hands' state survives a new model. Where hand `a` is headed (its tool pose) and
  // its gripper's state; set before the first model is built (the model puts the hands
  // at their targets).
  void setHand(std::size_t a, const Pose& target, GripperState gripper);
  // Where the arm links are headed; set before a model is built (the model puts them
  // there).
  void setArmLinks(std::vector<Pose> targets) { target_.arm_links = std::move(targets); }
  const DrivenPoses& targets() const { return target_; }

  // After Physics::load: each finger at its gripper's position (open: half the widest
  // opening; closed: 0), its actuator at its target, the mocap bodies (hands and arm
  // links) at the targets;
  // the trace starts again.
  void placeHands();
  // Steps `seconds` of physics (whole timesteps, at least one), the mocap bodies moving
  // from `from` to the targets.
  void advance(double seconds, const DrivenPoses& from);
  // One control period with the hands and arm links moving from their targets to `to`,
  // the new targets.
  void followArms(const DrivenPoses& to);
  // Commands gripper `a` to `state`, then steps with the hands still until the fingers
  // stop and their actuators reach their goals (and `watch`, when given, rests), at
  // least 0.1 s and at most settle_time. No pushes are counted meanwhile: the fingers
  // moving an object then is the squeeze or the letting go.
  void moveGripper(std::size_t a, GripperState state, std::optional<std::size_t> watch);
  // Steps with the hands still until every object rests, at most `limit` s.
  void settleObjects(double limit);
  // Physics steps since creation.
  long steps() const { return steps_; }

 private:
  // The finger actuators' target for a gripper state.
  double fingerTarget(GripperState s) const;
  // Reports an unstable step (MuJoCo reset the simulation) to the grasp bookkeeping.
  void checkStable();
  // Steps with the hands still, in 20 ms chunks, until `done` (checked from `min_time`
  // on) or `limit` s have passed.
  template <typename Done>
  void stepUntil(double min_time, double limit, Done done);

  const MujocoWorldOptions options_;
  const double control_period_;
  const double trace_period_;
  Physics& p_;
  Grasps& grasps_;
  long steps_ = 0;
  double next_trace_ = 0.0;
  DrivenPoses target_;
  std::array<GripperState, 2> gripper_ = {GripperState::kOpen, GripperState::kOpen};
  // Where each hand's finger actuators are headed; their targets move there at
  // finger_speed (a slewed command, as the PR2's gripper controller does not jump).
  std::array<double, 2> finger_goal_ = {0.0, 0.0};
  bool gripper_settling_ = false;
};

}  // namespace pbd::sim::mujoco
