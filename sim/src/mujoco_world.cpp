#include "pbd/sim/mujoco_world.h"

#include <algorithm>
#include <cstdlib>
#include <mutex>

#include "mujoco_world/arm_links.h"
#include "mujoco_world/grasps.h"
#include "mujoco_world/model.h"
#include "mujoco_world/physics.h"
#include "mujoco_world/stepper.h"
#include "mujoco_world/threads.h"
#include "pbd/core/option_check.h"
#include "pbd/planning/kinematics.h"

// MujocoWorld ties the pieces under mujoco_world/ to the robot: the model builder
// (model.h), the compiled physics (physics.h), the stepper (stepper.h), the grasp
// bookkeeping (grasps.h) and the threads (threads.h). It owns the mutex every public call
// and robot hook holds.

namespace pbd::sim {

bool MujocoWorldOptions::IsValid(std::string* error) const {
  if (!(tool_offset >= 0.0 && tool_offset < 0.5)) return optionInvalid(error, "tool_offset must be in [0, 0.5) m");
  if (!(timestep > 0.0 && timestep <= 0.01)) return optionInvalid(error, "timestep must be in (0, 0.01] s");
  if (!(density > 0.0 && density < 1e5)) return optionInvalid(error, "density must be in (0, 1e5) kg/m^3");
  if (!(object_friction > 0.0 && table_friction > 0.0 && finger_friction > 0.0))
    return optionInvalid(error, "object_friction, table_friction and finger_friction must be positive");
  if (!(grip_force > 0.0)) return optionInvalid(error, "grip_force must be positive (N)");
  if (!(finger_gain > 0.0)) return optionInvalid(error, "finger_gain must be positive (N/m)");
  if (!(max_opening > 0.0 && max_opening < 0.5)) return optionInvalid(error, "max_opening must be in (0, 0.5) m");
  if (!(hand_mass > 0.0)) return optionInvalid(error, "hand_mass must be positive (kg)");
  if (!(weld_time_constant >= 2.0 * timestep))
    return optionInvalid(error, "weld_time_constant must be at least 2 timesteps");
  if (!(wall_segments >= 6 && wall_segments <= 64)) return optionInvalid(error, "wall_segments must be in [6, 64]");
  if (!(settle_time > 0.0 && settle_time <= 10.0)) return optionInvalid(error, "settle_time must be in (0, 10] s");
  if (!(drop_time >= 0.0)) return optionInvalid(error, "drop_time must be >= 0 s");
  if (!(finger_speed > 0.0)) return optionInvalid(error, "finger_speed must be positive (m/s)");
  if (!(initial_settle >= 0.0 && initial_settle <= 10.0))
    return optionInvalid(error, "initial_settle must be in [0, 10] s");
  if (!(joint_damping >= 0.0)) return optionInvalid(error, "joint_damping must be >= 0 (N m s/rad)");
  if (!(hinge_friction >= 0.0 && thread_friction >= 0.0))
    return optionInvalid(error, "hinge_friction and thread_friction must be >= 0 (N m)");
  if (!(thread_capture > 0.0 && thread_capture < 0.05))
    return optionInvalid(error, "thread_capture must be in (0, 0.05) m");
  return true;
}

struct MujocoWorld::Impl {
  Impl(SimRobot& r, const MujocoWorldOptions& o, double trace_period)
      : robot(r),
        options(o),
        grasps(o.drop_time),
        stepper(o, r.options().control_period, trace_period, physics, grasps) {}

  SimRobot& robot;
  const MujocoWorldOptions options;
  mutable std::mutex mutex;
  mujoco::Physics physics;
  mujoco::Grasps grasps;
  mujoco::Stepper stepper;
  // The arm link shapes in the model (none without options.arm_contact).
  std::vector<mujoco::ArmLinkShape> arm_shapes;

  Pose tool(Arm arm, const Eigen::VectorXd& q) const {
    const planning::ChainModel& chain = robot.armChain(arm);
    planning::ChainData data(chain);
    planning::forwardKinematics(chain, data, q);
    return robot.torsoPose() * data.tip * Eigen::Translation3d(options.tool_offset, 0, 0);
  }

  // The tools and arm links where both arms' joints `q` put them (one forward kinematics
  // per arm).
  mujoco::DrivenPoses driven(const std::array<Eigen::VectorXd, 2>& q) const {
    mujoco::DrivenPoses out;
    const Pose torso = robot.torsoPose();
    for (Arm arm : kArms) {
      const std::size_t a = static_cast<std::size_t>(arm);
      const planning::ChainModel& chain = robot.armChain(arm);
      planning::ChainData data(chain);
      planning::forwardKinematics(chain, data, q[a]);
      out.hands[a] = torso * data.tip * Eigen::Translation3d(options.tool_offset, 0, 0);
      mujoco::appendArmLinkPoses(arm_shapes, a, torso, data, &out.arm_links);
    }
    return out;
  }

  // Builds and compiles `w`; on success replaces the model (hands where their targets
  // are, a lid given on its thread on it), with nothing held and no events.
  Status load(const World& w) {
    std::string text;
    const mujoco::ArmLinks arm{arm_shapes, stepper.targets().arm_links};
    if (Status s = mujoco::buildModelXml(w, options, stepper.targets().hands, arm, &text); !s) return s;
    if (Status s = physics.load(w, text); !s) return s;
    stepper.placeHands();
    // A lid given on its thread starts on it (at the angle its height says).
    for (std::size_t i = 0; i < w.objects.size(); ++i)
      if (physics.objects[i].weld >= 0) mujoco::catchThread(physics, i, options.thread_capture);
    mj_forward(physics.m, physics.d);
    grasps.clear();
    return Status::Ok();
  }

  // A new model or a moved object: the objects settle, the world's poses follow.
  void settleAndSync() {
    stepper.settleObjects(options.initial_settle);
    physics.syncPoses();
  }

  void onMotion(const std::array<Eigen::VectorXd, 2>& q) {
    std::lock_guard<std::mutex> lock(mutex);
    const mujoco::DrivenPoses poses = driven(q);
    reportLinksInTable(poses);
    stepper.followArms(poses);
  }

  // The arm links below the table's top at the arm's samples (see kArmInTable). 5 mm of
  // depth is ignored: a shape resting on the top is not in it.
  void reportLinksInTable(const mujoco::DrivenPoses& poses) {
    for (std::size_t k : mujoco::shapesIntoTable(arm_shapes, poses.arm_links, physics.world.table, 0.005))
      grasps.armInTable(static_cast<Arm>(arm_shapes[k].arm), arm_shapes[k].link);
  }

  void onGripper(Arm arm, GripperState state, const std::array<Eigen::VectorXd, 2>& q) {
    const std::size_t a = static_cast<std::size_t>(arm);
    std::lock_guard<std::mutex> lock(mutex);
    // Catch up with the hands first (a move by hand may not have been stepped long).
    stepper.followArms(driven(q));
    if (state == GripperState::kClosed) {
      stepper.moveGripper(a, state, std::nullopt);
      grasps.closed(physics, arm);
    } else {
      const std::optional<std::size_t> released = grasps.letGo(physics, arm);
      stepper.moveGripper(a, state, released);
      if (released) grasps.released(physics, arm, *released);
    }
  }
};

MujocoWorld::MujocoWorld(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Status MujocoWorld::create(SimRobot& robot, World world, const MujocoWorldOptions& options,
                           std::unique_ptr<MujocoWorld>* out) {
  std::string why;
  if (!options.IsValid(&why)) return Status::Error("MuJoCo world options: " + why);
  mujoco::installPhantomFilter();
  double trace_period = 0.0;
  if (const char* trace = std::getenv("PBD_MUJOCO_TRACE")) trace_period = std::max(0.0, std::atof(trace));
  auto impl = std::make_unique<Impl>(robot, options, trace_period);
  if (options.arm_contact) impl->arm_shapes = mujoco::armLinkShapes(robot);
  std::array<Eigen::VectorXd, 2> q;
  for (Arm arm : kArms) {
    const std::vector<double> joints = robot.armJointPositions(arm);
    q[static_cast<std::size_t>(arm)] = Eigen::Map<const Eigen::VectorXd>(joints.data(), static_cast<Eigen::Index>(joints.size()));
  }
  const mujoco::DrivenPoses start = impl->driven(q);
  for (Arm arm : kArms) {
    const std::size_t a = static_cast<std::size_t>(arm);
    impl->stepper.setHand(a, start.hands[a], robot.gripperState(arm));
  }
  impl->stepper.setArmLinks(start.arm_links);
  if (Status s = impl->load(world); !s) return s;
  impl->settleAndSync();
  Impl* raw = impl.get();
  robot.setMotionListener([raw](const std::array<Eigen::VectorXd, 2>& q) { raw->onMotion(q); });
  robot.setGripperListener(
      [raw](Arm arm, GripperState state, const std::array<Eigen::VectorXd, 2>& q) { raw->onGripper(arm, state, q); });
  out->reset(new MujocoWorld(std::move(impl)));
  return Status::Ok();
}

MujocoWorld::~MujocoWorld() {
  impl_->robot.setMotionListener(nullptr);
  impl_->robot.setGripperListener(nullptr);
}

World MujocoWorld::world() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->physics.syncPoses();
  return impl_->physics.world;
}

std::optional<std::string> MujocoWorld::held(Arm arm) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->grasps.held(static_cast<std::size_t>(arm));
}

std::vector<WorldEvent> MujocoWorld::events() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->grasps.events();
}

Pose MujocoWorld::toolPose(Arm arm, const Eigen::VectorXd& q) const { return impl_->tool(arm, q); }

Status MujocoWorld::setWorld(World world) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  if (Status s = impl_->load(world); !s) return s;
  impl_->settleAndSync();
  return Status::Ok();
}

Status MujocoWorld::moveObject(const std::string& name, const Pose& pose) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  const World& w = impl_->physics.world;
  const WorldObject* o = w.find(name);
  if (!o) return Status::Error("no object called '" + name + "' in scene '" + w.name + "'");
  for (Arm arm : kArms) {
    if (impl_->grasps.held(static_cast<std::size_t>(arm)) == name)
      return Status::Error("object '" + name + "' is held by the " + std::string(toString(arm)) +
                           " gripper: open it first");
  }
  if (o->joint && o->joint->type == ObjectJoint::Type::kHinge)
    return Status::Error("object '" + name + "' is on a hinge of '" + o->joint->parent + "': move '" +
                         o->joint->parent + "' instead");
  mujoco::moveFreeObject(impl_->physics, mujoco::objectIndex(w, name), pose);
  impl_->settleAndSync();
  return Status::Ok();
}

double MujocoWorld::fingerOpening(Arm arm) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  const mujoco::Physics& p = impl_->physics;
  const auto& h = p.hands[static_cast<std::size_t>(arm)];
  return p.d->qpos[h.finger_qpos[0]] + p.d->qpos[h.finger_qpos[1]];
}

Pose MujocoWorld::handPose(Arm arm) const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->physics.freePose(impl_->physics.hands[static_cast<std::size_t>(arm)].qpos);
}

double MujocoWorld::physicsTime() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->physics.d->time;
}

long MujocoWorld::physicsSteps() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->stepper.steps();
}

std::string MujocoWorld::modelXml() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->physics.xml;
}

void MujocoWorld::step(double seconds) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  impl_->stepper.advance(seconds, impl_->stepper.targets());
}

}  // namespace pbd::sim
