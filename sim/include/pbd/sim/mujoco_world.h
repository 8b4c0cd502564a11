// pbd/sim/mujoco_world.h -- the simulated world with contact physics (MuJoCo 2.2), the
// second WorldSimulation beside the kinematic SimWorld (world_simulation.h).
//
// The model (MJCF generated from the World, base_link = MuJoCo's world frame, z up):
//   - the floor plane at z = 0 and the table top as a static box;
//   - each object a free body whose mass comes from `density` and its geoms: a box; a
//     cylinder; a cup as a bottom disc plus a ring of `wall_segments` wall boxes; a bowl
//     (and a plate, a shallow bowl) as a flat bottom of half the rim radius plus a ring
//     of wall boxes sloping from it to the rim (a cone standing in for the renderer's
//     spherical cap, depth_camera.cpp);
//   - each PR2 gripper as a free "hand" body (frame = the tool frame: x out of the
//     fingers, the fingers closing along y) with a palm box and two fingers on slide
//     joints along y, each driven by a force-limited position actuator. Dimensions from
//     robots/pr2/pr2.urdf (gripper_v0 collision boxes): palm 96 x 101 x 48.4 mm centred
//     77.4 mm ahead of the wrist (r_gripper_palm_link), i.e. 102.6 mm behind the tool
//     point; finger pads 22.4 mm high (l_finger_tip_link's box along z), reaching
//     19 mm past the tool point (tip box x 0.142 .. 0.199 m from the wrist) and back to
//     the palm face; opening 0 .. 90 mm (the PR2 gripper's range, SimWorldOptions).
//     The fingers are straight slides, not the PR2's four-bar linkage: the pads stay
//     parallel, which is what the linkage is for.
//   - each arm link's collision shapes (robots/pr2/pr2.urdf: boxes, cylinders and
//     capsules from the shoulder to the wrist; the gripper's links are the hand above)
//     as kinematic (mocap) bodies at the arm's forward kinematics, moved with the hands
//     (arm_contact). They push and topple objects (a forearm sweeping through a cup
//     knocks it over); they do not touch the table or floor (MuJoCo computes no
//     contact between mocap bodies and bodies welded to the world: a link reaching
//     into the table top is a kArmInTable event, a geometric check), nor the hands nor
//     each other (MuJoCo's contype/conaffinity bits, mujoco_world/model.h), as the
//     arm's neighbouring links overlap at their joints. Being kinematic, nothing
//     stops an arm link: the physics reports what it hits (a "pushed" event naming the
//     link), it does not hold the arm back. Without arm_contact only the grippers
//     touch the world and a forearm passes through objects.
// Driving the hands: every control step the hand's target is the tool pose the arm's
// forward kinematics gives; a mocap body is put there (interpolated over the substeps)
// and a weld equality constraint pulls the dynamic hand body onto it. Mocap + weld
// rather than moving the hand itself (a mocap body is teleported: it has no velocity,
// so friction could not carry a held object along) or a six-joint position servo
// (the orientation of a ball-joint servo is awkward to command, and a weld needs no
// gains per axis). The hand therefore has real velocities, a grasped object is held by
// friction only, an offset grasp can slip, a released object falls and settles.
// Stepping: SimRobot's motion hook steps control_period (the robot's) of physics in
// substeps of `timestep`; a gripper command steps until the fingers settle (and after
// an opening, until the released object rests, at most `settle_time`).
// Events from the contacts: grasped (both fingers touch the same object after
// closing), grasp missed (otherwise), released (detail: what it rests on by the largest
// contact force: "table", "floor", an object's name or "inside <cup/bowl>"), dropped
// (no finger touched a held object for `drop_time`), pushed (a hand touched a free
// object that moved; an arm link did: the detail names the link, "r_forearm_link").
//
// Joints (the scene's "joint", world.h): a hinged object (a lunchbox lid) is a body
// inside its parent's on a hinge joint (its range, joint_damping, hinge_friction); a
// threaded one (a lid on a jar or bottle) stays a free body, welded while it is on the
// thread to a "nut" that turns and advances in the parent (a hinge plus a slide coupled
// by a joint equality, turn = 2pi/pitch x slide: MuJoCo 2.2 has no helical joint). A
// lid comes onto the thread when it is brought down onto the thread's start on its axis
// and comes off when unscrewed past the start; only the fingers' contact friction turns
// it. world() reports each joint's state (JointState: angle, on the thread, net turn).
//
// Round solids are 12-sided prisms of boxes and container bottoms hexagons (MuJoCo 2.2
// gives a cylinder one contact point on a box, so cans topple); box-box contacts deeper
// than 2 cm are dropped as MuJoCo's known phantom contacts (see mujoco_world/physics.cpp).
// Capacity: 40 contacts per body; beyond that MuJoCo drops contacts (its own warning).
//
// Debugging threads: with the environment variable PBD_MUJOCO_TRACE=<period s> set, every
// threaded lid's state (on the thread or not, its angle, its pose and the right hand's in
// the parent's frame, the parent's pose and contacts) goes to stderr every period of physics.
//
// MuJoCo's headers stay in sim/src: mujoco_world.cpp ties together the pieces in
// sim/src/mujoco_world/ (the model builder, world -> MJCF text; the stepper; the grasp
// bookkeeping; the threads). Built only with PBD_WITH_MUJOCO.
#pragma once

#include "pbd/sim/config.h"

#if !PBD_WITH_MUJOCO
#error "pbd was configured with PBD_WITH_MUJOCO=OFF: the MuJoCo world is not built"
#endif

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "pbd/sim/sim_robot.h"
#include "pbd/sim/world_simulation.h"

namespace pbd::sim {

struct MujocoWorldOptions {
  // Tool point along the wrist roll link's x, m (r_gripper_tool_frame). Default 0.18.
  double tool_offset = kPr2ToolOffset;
  // Physics step, s. Default 0.002. Measured (tests/sim/mujoco_world_test.cpp,
  // MujocoTimestep): grasp, lift, carry and release behave the same at 1, 2 and 4 ms; at
  // 8 ms the released box lands on its side. 2 ms leaves a factor of two.
  double timestep = 0.002;
  // Object density, kg/m^3 (mass = density x geom volume). Default 500: light
  // packaging and plastic between cardboard boxes (~200) and wood (~700); the pick-
  // and-place snack box (10 x 4.5 x 8 cm) weighs 180 g.
  double density = 500.0;
  // Sliding friction coefficients. MuJoCo uses the larger of the two geoms' values.
  // Defaults: objects 0.6, table 0.5, the fingers' rubber pads 1.0.
  double object_friction = 0.6;
  double table_friction = 0.5;
  double finger_friction = 1.0;
  // The fingers' squeeze, N per finger (the force limit of each position actuator).
  // Default 30 N, our choice: 2 x 30 N x friction 1.0 = 60 N holds 6 kg, above the
  // PR2 arm's 1.8 kg payload (Willow Garage's PR2 specification). Lower it to make
  // grasps slip (the tests use 5 N).
  double grip_force = 30.0;
  // Gain of the finger position actuators, N/m. Default 3000 (30 N at 1 cm).
  double finger_gain = 3000.0;
  // Speed of each finger's commanded position, m/s. Default 0.09: the 90 mm opening in
  // 0.5 s (each finger travels 45 mm), SimRobotOptions::gripper_motion_time's default.
  // Commanding the end position at once instead kicks a released object sideways
  // (measured: 2.5 cm off after a 15 cm drop).
  double finger_speed = 0.09;
  // Widest opening, m (PR2: 90 mm). Default 0.09.
  double max_opening = kPr2MaxOpening;
  // Hand (palm) mass, kg; each finger 1/10 of it. Default 0.5.
  double hand_mass = 0.5;
  // Weld time constant, s (MuJoCo solref): how fast the hand follows its target.
  // Default 0.01 (5 physics steps).
  double weld_time_constant = 0.01;
  // Walls of a cup or bowl ring. Default 16.
  int wall_segments = 16;
  // At most this long, simulated s, after a gripper command for the fingers (and a
  // released object) to settle. Default 1.5.
  double settle_time = 1.5;
  // A held object no finger touched this long, s, is dropped. Default 0.1.
  double drop_time = 0.1;
  // At creation, setWorld and moveObject the objects settle this long at most, s
  // (an object given in the air falls). Default 1.0.
  double initial_settle = 1.0;
  // Joints (scene "joint": a lunchbox lid's hinge, a lid's thread). Viscous damping of
  // every hinge and thread, N m s/rad. Default 0.01: light; a 0.3 kg lid swinging at
  // 1 rad/s loses 0.01 N m, a twentieth of its weight's torque.
  double joint_damping = 0.01;
  // Dry friction of a hinge, N m (MuJoCo frictionloss). Default 0.03, our choice for a
  // plastic box's pin hinge: an open lid standing past upright stays where it is left
  // (its weight's torque there is ~0.02 N m), while a lid tipped towards closing falls
  // shut.
  double hinge_friction = 0.03;
  // Dry friction of a thread while the lid runs on it, N m. Default 0.02, our choice: a
  // cap running loose on its thread before seating turns with a few hundredths of a N m
  // (far below the ~1.5 N m a 30 N grip on a 5 cm cap transmits, and below the ~0.06 N m
  // a 0.4 kg jar's table friction resists with: more and the jar turns with its lid,
  // measured), and it keeps a lid from screwing itself down under its weight (a thread
  // is self-locking).
  double thread_friction = 0.02;
  // A free lid catches its thread within this distance of the thread's axis, m. Default
  // 0.004: a cap's chamfer and the neck's lead-in centre it by a few mm.
  double thread_capture = 0.004;
  // Whether the arm links (shoulder to wrist) touch objects (see the model above). Default
  // true: the real arm's forearm knocks over what it sweeps through. MuJoCo makes no
  // contact between these kinematic links and the fixed table, so a link reaching into
  // the table top is reported as a kArmInTable event instead. Off, only the grippers
  // touch the world (the model before whole-arm contact, for comparison).
  bool arm_contact = true;

  bool IsValid(std::string* error) const;
};

class MujocoWorld : public WorldSimulation {
 public:
  // Hooks into `robot` (which must outlive the world; the hooks are removed on
  // destruction). An error when the options are invalid or MuJoCo rejects the model.
  static Status create(SimRobot& robot, World world, const MujocoWorldOptions& options,
                       std::unique_ptr<MujocoWorld>* out);
  ~MujocoWorld() override;
  MujocoWorld(const MujocoWorld&) = delete;
  MujocoWorld& operator=(const MujocoWorld&) = delete;

  // WorldSimulation.
  World world() const override;
  std::optional<std::string> held(Arm arm) const override;
  std::vector<WorldEvent> events() const override;
  Pose toolPose(Arm arm, const Eigen::VectorXd& q) const override;
  // An error (nothing changed) when MuJoCo rejects the new model.
  Status setWorld(World world) override;
  Status moveObject(const std::string& name, const Pose& pose) override;

  // The finger opening of `arm` now (distance between the pads), m.
  double fingerOpening(Arm arm) const;
  // The hand body's pose (the tool frame as simulated, lagging its target a little).
  Pose handPose(Arm arm) const;
  // Simulated physics time, s, and the number of physics steps so far.
  double physicsTime() const;
  long physicsSteps() const;
  // The generated model (MJCF text), for inspection.
  std::string modelXml() const;
  // Steps the physics with the hands where they are (what a person waiting sees).
  void step(double seconds);

 private:
  struct Impl;
  explicit MujocoWorld(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace pbd::sim
