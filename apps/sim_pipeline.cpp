#include "sim_pipeline.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <thread>

#include "pbd/core/commands.h"
#include "pbd/core/edits.h"
#include "pbd/planning/ik.h"
#include "pbd/planning/robot_model.h"
#include "pbd/sim/depth_camera.h"
#include "pbd/sim/object_scenes.h"
#include "pbd/sim/pr2_camera.h"

namespace pbd::apps {
namespace {

constexpr double kDeg = M_PI / 180.0;

Eigen::VectorXd jointsOf(const Robot& robot, Arm arm) {
  const auto q = robot.armJointPositions(arm);
  return Eigen::Map<const Eigen::VectorXd>(q.data(), static_cast<Eigen::Index>(q.size()));
}

std::vector<std::string> split(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

bool parseNumber(const std::string& word, double* value) {
  try {
    std::size_t used = 0;
    *value = std::stod(word, &used);
    return used == word.size() && std::isfinite(*value);
  } catch (const std::exception&) {
    return false;
  }
}

// An edit line's "STEP ARM" (words 2 and 3; STEP counted from 1) into edit->step and
// edit->arm, or the error naming the word that is neither.
Status scriptStepAndArm(const std::vector<std::string>& words, const std::string& where, EditRequest* edit) {
  double step_number = 0;
  if (!parseNumber(words[2], &step_number) || step_number < 1 || step_number != std::floor(step_number))
    return Status::Error(where + "step '" + words[2] + "' is not a step number (1, 2, ...)");
  const std::optional<Arm> arm = armFromString(words[3]);
  if (!arm) return Status::Error(where + "'" + words[3] + "' is not an arm (right, left)");
  edit->step = static_cast<std::size_t>(step_number) - 1;
  edit->arm = *arm;
  return Status::Ok();
}

// "edit free STEP ARM DIMENSIONS": relaxed relativity, the GUI's toggles of a step's free
// dimensions (DIMENSIONS: comma-separated x, y, z, roll, pitch, yaw, or none).
Status editFreeDimensions(const std::vector<std::string>& words, const std::string& where, Session& session,
                          std::string* answer) {
  if (words.size() != 5)
    return Status::Error(where + "'edit free' needs 'STEP right|left DIMENSIONS' (e.g. 'edit free 3 right x,yaw')");
  EditRequest edit;
  edit.kind = EditRequest::Kind::kSetFreeDimensions;
  if (Status st = scriptStepAndArm(words, where, &edit); !st) return st;
  if (Status st = parseFreeDimensions(words[4], &edit.free); !st) return Status::Error(where + st.message());
  const Response r = session.edit(edit);
  if (!r.accepted()) return Status::Error(where + "the free dimensions were refused: " + r.sentence);
  *answer = r.sentence;
  return Status::Ok();
}

}  // namespace

const char* toString(Physics physics) {
  switch (physics) {
    case Physics::kKinematic: return "kinematic";
    case Physics::kMujoco: return "mujoco";
  }
  return "unknown";
}

Status parsePhysics(const std::string& word, Physics* physics) {
  if (word == "kinematic") *physics = Physics::kKinematic;
  else if (word == "mujoco") *physics = Physics::kMujoco;
  else return Status::Error("physics '" + word + "': expected 'kinematic' or 'mujoco'");
  return Status::Ok();
}

Physics contactPhysicsIfBuilt() {
#if PBD_WITH_MUJOCO
  return Physics::kMujoco;
#else
  return Physics::kKinematic;
#endif
}

bool SimRigOptions::IsValid(std::string* error) const {
  std::string why;
#if PBD_WITH_MUJOCO
  if (physics == Physics::kMujoco && !mujoco.IsValid(&why)) {
    if (error) *error = "mujoco: " + why;
    return false;
  }
  if (physics == Physics::kMujoco && mujoco.tool_offset != world.tool_offset) {
    // One tool point for the demo scripts' IK (world.tool_offset) and the hands.
    if (error) *error = "mujoco.tool_offset must equal world.tool_offset";
    return false;
  }
#else
  if (physics == Physics::kMujoco) {
    if (error) *error = "physics 'mujoco': this pbd was built without MuJoCo (PBD_WITH_MUJOCO=OFF)";
    return false;
  }
#endif
  if (!robot.IsValid(&why)) {
    if (error) *error = "robot: " + why;
    return false;
  }
  if (!world.IsValid(&why)) {
    if (error) *error = "world: " + why;
    return false;
  }
  if (!executor.IsValid(&why)) {
    if (error) *error = "executor: " + why;
    return false;
  }
  if (!refiner.IsValid(&why)) {
    if (error) *error = "refiner: " + why;
    return false;
  }
  if (!reuse.IsValid(&why)) {
    if (error) *error = "reuse: " + why;
    return false;
  }
  if (!(kinect.mixed_pixel_probability >= 0.0 && kinect.mixed_pixel_probability <= 1.0)) {
    if (error) *error = "kinect.mixed_pixel_probability must be in [0, 1]";
    return false;
  }
  if (!(kinect.mixed_pixel_jump > 0.0) || !kinect.projector_offset.allFinite()) {
    if (error) *error = "kinect.mixed_pixel_jump must be positive and kinect.projector_offset finite";
    return false;
  }
  if (!camera_extrinsic_error.matrix().allFinite() || (head_target && !head_target->allFinite())) {
    if (error) *error = "camera_extrinsic_error and head_target must be finite";
    return false;
  }
  if (!segmentation.IsValid(&why)) {
    if (error) *error = "segmentation: " + why;
    return false;
  }
  if (!repeat.IsValid(&why)) {
    if (error) *error = "repeat: " + why;
    return false;
  }
  return true;
}

bool DemoScriptOptions::IsValid(std::string* error) const {
  if (!(max_joint_step > 0.0 && max_joint_step <= 1.0)) {
    if (error) *error = "max_joint_step must be in (0, 1] rad";
    return false;
  }
  if (!(motion_step > 0.0 && motion_step <= 0.05)) {
    if (error) *error = "motion_step must be in (0, 0.05] m";
    return false;
  }
  if (!(ik_time_budget > 0.0)) {
    if (error) *error = "ik_time_budget must be positive";
    return false;
  }
  return true;
}

perception::FrameProvider simHeadKinect(const sim::WorldSimulation& world, const sim::SimRobot& robot, bool noise,
                                        std::uint64_t first_seed) {
  HeadKinectOptions o;
  o.noise = noise;
  o.first_seed = first_seed;
  return simHeadKinect(world, robot, o);
}

perception::FrameProvider simHeadKinect(const sim::WorldSimulation& world, const sim::SimRobot& robot,
                                        const HeadKinectOptions& options) {
  auto next_seed = std::make_shared<std::uint64_t>(options.first_seed);
  sim::KinectNoise kinect = options.kinect;
  kinect.enabled = options.noise;
  return [&world, &robot, kinect, options, next_seed](perception::PointCloud* cloud, Pose* T_base_camera) {
    const sim::World w = world.world();
    const Eigen::Vector3d target = options.head_target ? *options.head_target : w.table.pose.translation();
    const sim::HeadState head = sim::aimHead(target, robot.options().torso_height);
    *T_base_camera = sim::pr2HeadKinectPose(head);
    const Pose T_true = *T_base_camera * options.extrinsic_error;
    const sim::DepthFrame frame = sim::renderDepth(w.scene(), T_true, sim::SimCamera{}, kinect, (*next_seed)++);
    cloud->width = frame.width;
    cloud->height = frame.height;
    cloud->points = frame.points;
    cloud->rgb.clear();
    cloud->labels.clear();
    cloud->frame = "head_mount_kinect_rgb_optical_frame";
    return Status::Ok();
  };
}

SimRig::SimRig() = default;

SimRig::~SimRig() {
  // The executor first (it drives the robot), then the world (it hooks the robot).
  executor_.reset();
  collision_model_.reset();
  reuse_.reset();
  refiner_.reset();
  landmarks_.reset();
  world_.reset();
  robot_.reset();
}

Status SimRig::create(const sim::World& world, const SimRigOptions& options, std::unique_ptr<SimRig>* out) {
  std::string why;
  if (!options.IsValid(&why)) return Status::Error("simulation options: " + why);
  std::unique_ptr<SimRig> rig(new SimRig());
  rig->options_ = options;
  if (Status s = sim::SimRobot::create(options.robot, &rig->robot_); !s) return s;
  if (options.physics == Physics::kKinematic) {
    rig->world_ = std::make_unique<sim::SimWorld>(*rig->robot_, world, options.world);
  } else {
#if PBD_WITH_MUJOCO
    std::unique_ptr<sim::MujocoWorld> mujoco;
    if (Status s = sim::MujocoWorld::create(*rig->robot_, world, options.mujoco, &mujoco); !s) return s;
    rig->world_ = std::move(mujoco);
#endif
  }
  perception::FrameLandmarkSourceOptions lo;
  lo.segmentation = options.segmentation;
  lo.camera_name = "head kinect";
  rig->landmarks_ = std::make_unique<perception::FrameLandmarkSource>(
      simHeadKinect(*rig->world_, *rig->robot_,
                    HeadKinectOptions{options.camera_noise, options.camera_seed, options.kinect, options.head_target,
                                      options.camera_extrinsic_error}),
      lo);
  std::array<ArmKinematics, 2> arms;
  for (Arm arm : kArms) arms[static_cast<std::size_t>(arm)] = {&rig->robot_->armChain(arm), rig->robot_->torsoPose()};
  ObjectRefiner* refiner = nullptr;
  if (options.refine_objects) {
    rig->refiner_ = std::make_unique<IcpObjectRefiner>(options.refiner);
    refiner = rig->refiner_.get();
    if (options.reuse_refinements) {
      rig->reuse_ = std::make_unique<ReusingRefiner>(*rig->refiner_, options.reuse);
      refiner = rig->reuse_.get();
    }
  }
  rig->executor_ = std::make_unique<KeyframeExecutor>(*rig->robot_, arms, refiner, options.executor);
  if (options.executor.collision_aware) {
    rig->collision_model_ = std::make_unique<planning::RobotModel>();
    if (Status s = planning::RobotModel::fromUrdfFile(options.robot.urdf_path, rig->collision_model_.get()); !s)
      return Status::Error("collision scene: robot description " + options.robot.urdf_path + ": " + s.message());
    ExecutionWorld scene;
    scene.robot = rig->collision_model_.get();
    scene.joint_positions = {{"torso_lift_joint", options.robot.torso_height}};
    // The table top as a box: its pose is the top surface's centre, the box's centre
    // is half its thickness below.
    const sim::Table& table = world.table;
    scene.obstacles.push_back({"table", table.pose * Eigen::Translation3d(0, 0, -0.5 * table.thickness),
                               Eigen::Vector3d(table.size.x(), table.size.y(), table.thickness)});
    if (Status s = rig->executor_->setWorld(std::move(scene)); !s) return Status::Error("collision scene: " + s.message());
  }
  *out = std::move(rig);
  return Status::Ok();
}

namespace {

// A "move ... gripper" while a motion is recorded: the tool point straight to `tool` (the
// orientation slerped), IK every options.motion_step m from the sub-step before, the
// session sampling the arms after each. The number of sub-steps in `steps`.
Status moveGripperStraight(Arm arm, const Pose& tool, Session& session, SimRig& rig, const DemoScriptOptions& options,
                           Eigen::VectorXd* q, int* steps) {
  sim::SimRobot& robot = rig.robot();
  const Pose from = rig.world().toolPose(arm, *q);
  const double length = (tool.translation() - from.translation()).norm();
  const double turn = Eigen::AngleAxisd(from.linear().transpose() * tool.linear()).angle();
  // Turning: about 0.6 degrees per sub-step.
  *steps = std::max(1, static_cast<int>(std::ceil(std::max(length / options.motion_step, turn / 0.01))));
  const Eigen::Quaterniond qa(from.linear()), qb(tool.linear());
  planning::IkOptions ik;
  ik.time_budget = options.ik_time_budget;
  planning::IkSolver solver(robot.armChain(arm), ik);
  for (int s = 1; s <= *steps; ++s) {
    const double f = static_cast<double>(s) / *steps;
    Pose at = Pose::Identity();
    at.linear() = qa.slerp(f, qb).toRotationMatrix();
    at.translation() = from.translation() + f * (tool.translation() - from.translation());
    const Pose wrist = at * Eigen::Translation3d(-rig.options().world.tool_offset, 0, 0);
    const planning::IkResult r = solver.solve(robot.torsoPose().inverse() * wrist, *q);
    if (!r.success)
      return Status::Error("no IK solution on the straight stroke at " + formatPose(at) + " (" +
                           planning::toString(r.reason) + ")");
    if (Status st = robot.moveArmByHand(arm, r.q); !st) return st;
    *q = r.q;
    session.sampleMotion();
  }
  return Status::Ok();
}

// The pose of a "move ... gripper" line's FRAME in base_link: "base", an object of the
// scene by name (first: perception names landmarks by kind, "box", "cup", and a scene may
// call another object "box", a bin, than perception does), else a landmark of the last
// RECORD OBJECT POSES. An error naming the frame when it is none of these.
Status scriptFramePose(const std::string& frame, const std::string& where, Session& session, SimRig& rig,
                       Pose* T_base_frame) {
  *T_base_frame = Pose::Identity();
  if (frame == "base") return Status::Ok();
  const sim::World w = rig.world().world();
  if (const sim::WorldObject* o = w.find(frame)) {
    *T_base_frame = o->body.pose;
    return Status::Ok();
  }
  for (const Landmark& l : session.snapshot().world_landmarks)
    if (l.name == frame) {
      *T_base_frame = l.pose;
      return Status::Ok();
    }
  return Status::Error(where + "frame '" + frame + "' is neither 'base', a recorded landmark nor an object of the scene");
}

// "move ARM joints Q1 .. Q7": the seven joint values, within the arm's limits, into `target`.
Status scriptJointTarget(const std::vector<std::string>& words, const std::string& where, const sim::SimRobot& robot,
                         Arm arm, Eigen::VectorXd* target) {
  if (words.size() != 10) return Status::Error(where + "'move " + words[1] + " joints' needs 7 joint values (rad)");
  target->resize(7);
  for (int j = 0; j < 7; ++j)
    if (!parseNumber(words[3 + j], &(*target)[j]))
      return Status::Error(where + "joint " + std::to_string(j + 1) + ": '" + words[3 + j] + "' is not a number");
  if (!robot.armChain(arm).withinLimits(*target))
    return Status::Error(where + "the joint values are outside the " + words[1] + " arm's joint limits");
  return Status::Ok();
}

// "move ARM gripper X Y Z ROLL PITCH YAW [FRAME]": the tool pose asked for, in base_link.
Status scriptToolTarget(const std::vector<std::string>& words, const std::string& where, Session& session, SimRig& rig,
                        Pose* tool) {
  if (words.size() < 9)
    return Status::Error(where + "'move " + words[1] + " gripper' needs X Y Z (m) ROLL PITCH YAW (deg) [FRAME]");
  double v[6];
  static const char* kNames[] = {"X", "Y", "Z", "ROLL", "PITCH", "YAW"};
  for (int j = 0; j < 6; ++j)
    if (!parseNumber(words[3 + j], &v[j])) return Status::Error(where + kNames[j] + ": '" + words[3 + j] + "' is not a number");
  std::string frame = "base";
  if (words.size() > 9) {
    frame.clear();
    for (std::size_t k = 9; k < words.size(); ++k) frame += (frame.empty() ? "" : " ") + words[k];
  }
  Pose T_base_frame;
  if (Status st = scriptFramePose(frame, where, session, rig, &T_base_frame); !st) return st;
  *tool = T_base_frame * makePose(v[0], v[1], v[2], v[3] * kDeg, v[4] * kDeg, v[5] * kDeg);
  return Status::Ok();
}

// A "move" line: the arm moved as a hand moves it (interpolated in joint space, or straight
// while a motion is recorded), the session sampling the arms; what it did into `answer`.
Status scriptMove(const std::vector<std::string>& words, const std::string& where, Session& session, SimRig& rig,
                  const DemoScriptOptions& options, std::string* answer) {
  if (words.size() < 3) return Status::Error(where + "'move' needs an arm (right, left) and 'gripper' or 'joints'");
  const std::optional<Arm> arm = armFromString(words[1]);
  if (!arm) return Status::Error(where + "'" + words[1] + "' is not an arm (right, left)");
  sim::SimRobot& robot = rig.robot();
  Eigen::VectorXd target;
  const Eigen::VectorXd current = jointsOf(robot, *arm);
  std::ostringstream said;
  if (words[2] == "joints") {
    if (Status st = scriptJointTarget(words, where, robot, *arm, &target); !st) return st;
  } else if (words[2] == "gripper") {
    Pose tool;
    if (Status st = scriptToolTarget(words, where, session, rig, &tool); !st) return st;
    if (session.snapshot().recording_motion) {
      Eigen::VectorXd q = current;
      int steps = 0;
      if (Status st = moveGripperStraight(*arm, tool, session, rig, options, &q, &steps); !st)
        return Status::Error(where + st.message());
      said << "moved the " << words[1] << " gripper straight (" << steps << " sub-steps, recording); gripper at "
           << formatPose(rig.world().toolPose(*arm, q));
      *answer = said.str();
      return Status::Ok();  // the arm is at the target: no joint-space move follows
    }
    const Pose wrist = tool * Eigen::Translation3d(-rig.options().world.tool_offset, 0, 0);
    planning::IkOptions ik;
    ik.time_budget = options.ik_time_budget;
    planning::IkSolver solver(robot.armChain(*arm), ik);
    const planning::IkResult r = solver.solve(robot.torsoPose().inverse() * wrist, current);
    if (!r.success)
      return Status::Error(where + "no IK solution for the " + words[1] + " gripper at " + formatPose(tool) + " (" +
                           planning::toString(r.reason) + (r.message.empty() ? "" : ": " + r.message) + ")");
    target = r.q;
  } else {
    return Status::Error(where + "'move " + words[1] + " " + words[2] + "': expected 'gripper' or 'joints'");
  }
  // Interpolated, as a hand moves the arm through space.
  const double span = (target - current).cwiseAbs().maxCoeff();
  const int steps = std::max(1, static_cast<int>(std::ceil(span / options.max_joint_step)));
  for (int s = 1; s <= steps; ++s) {
    const Eigen::VectorXd q = current + (target - current) * (static_cast<double>(s) / steps);
    if (Status st = robot.moveArmByHand(*arm, q); !st) return Status::Error(where + st.message());
    session.sampleMotion();
  }
  said << "moved the " << words[1] << " arm (" << steps << " sub-steps); gripper at "
       << formatPose(rig.world().toolPose(*arm, target));
  *answer = said.str();
  return Status::Ok();
}

// "edit frame STEP ARM FRAME": the GUI's change of a step's reference frame, as a person
// makes it after the demonstration; the session's sentence into `answer`.
Status scriptFrameEdit(const std::vector<std::string>& words, const std::string& where, const std::string& joined,
                       Session& session, SimRig& rig, std::string* answer) {
  if (words.size() < 5 || words[1] != "frame")
    return Status::Error(where + "'edit' needs 'frame STEP right|left FRAME' (STEP counted from 1)");
  EditRequest edit;
  edit.kind = EditRequest::Kind::kChangeReferenceFrame;
  if (Status st = scriptStepAndArm(words, where, &edit); !st) return st;
  std::string frame;
  for (std::size_t k = 4; k < words.size(); ++k) frame += (frame.empty() ? "" : " ") + words[k];
  const auto snap = session.snapshot();
  if (!snap.current_action) return Status::Error(where + "there is no action to edit (CREATE NEW ACTION first)");
  edit.frame = frame == "base" ? std::string(kBaseLandmarkName) : frame;
  // A scene object's name (first: a scene may call another object "box" than
  // perception does): the action's landmark a person sees on it (the one nearest
  // its true position), as clicking that object in the GUI picks it.
  const sim::World w = rig.world().world();
  const sim::WorldObject* o = edit.frame == kBaseLandmarkName ? nullptr : w.find(frame);
  bool is_landmark = edit.frame == kBaseLandmarkName;
  for (const Landmark& l : snap.current_action->landmarks)
    if (!o && l.name == frame) is_landmark = true;
  if (!is_landmark) {
    if (!o)
      return Status::Error(where + "frame '" + frame +
                           "' is neither 'base', a landmark of the action nor an object of the scene");
    double best = std::numeric_limits<double>::infinity();
    for (const Landmark& l : snap.current_action->landmarks) {
      const double d = (l.pose.translation() - o->body.pose.translation()).norm();
      if (d < best) best = d, edit.frame = l.name;
    }
    if (!std::isfinite(best))
      return Status::Error(where + "the action has no landmark for '" + frame + "' (RECORD OBJECT POSES first)");
  }
  const Response r = session.edit(edit);
  if (!r.accepted()) return Status::Error(where + "'" + joined + "' was refused: " + r.sentence);
  *answer = r.sentence;
  return Status::Ok();
}

// A dialog command line, handed to the session; waits for an execution it starts to end
// (the session refuses everything else while it runs). The sentence into `answer`.
Status scriptCommand(const std::string& joined, const std::string& where, Session& session, std::string* answer) {
  if (!parseCommand(joined)) return Status::Error(where + "'" + joined + "' is neither a dialog command nor a move");
  const Response r = session.handle(joined);
  if (!r.accepted()) return Status::Error(where + "'" + joined + "' was refused: " + r.sentence);
  *answer = r.sentence;
  while (session.executing()) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  return Status::Ok();
}

// One instruction of a script (its words; `joined` them as one string), by its kind.
Status scriptInstruction(const std::vector<std::string>& words, const std::string& joined, const std::string& where,
                         Session& session, SimRig& rig, const DemoScriptOptions& options, std::string* answer) {
  if (words[0] == "move") return scriptMove(words, where, session, rig, options, answer);
  if (words[0] == "edit" && words.size() >= 2 && words[1] == "free")
    return editFreeDimensions(words, where, session, answer);
  if (words[0] == "edit") return scriptFrameEdit(words, where, joined, session, rig, answer);
  return scriptCommand(joined, where, session, answer);
}

}  // namespace

Status runDemoScript(const std::string& text, const std::string& name, Session& session, SimRig& rig,
                     const DemoScriptOptions& options, const std::function<void(const DemoScriptLine&)>& on_line) {
  std::string why;
  if (!options.IsValid(&why)) return Status::Error("demo script options: " + why);
  std::istringstream in(text);
  std::string raw;
  int number = 0;
  while (std::getline(in, raw)) {
    ++number;
    const std::vector<std::string> words = split(raw.substr(0, raw.find('#')));
    if (words.empty()) continue;
    const std::string where = name + ":" + std::to_string(number) + ": ";
    std::string joined;
    for (const auto& w : words) joined += (joined.empty() ? "" : " ") + w;
    DemoScriptLine report{number, joined, ""};
    if (Status st = scriptInstruction(words, joined, where, session, rig, options, &report.answer); !st) return st;
    // After an unstable step the physics world has reset itself: the rest of the script
    // would demonstrate on a scrambled scene.
    if (const auto unstable = sim::firstInstability(rig.world().events()))
      return Status::Error(where + "'" + joined + "': the physics went unstable (" + *unstable +
                           "); the demonstration stops here");
    if (on_line) on_line(report);
  }
  return Status::Ok();
}

const char* toString(FailureReason reason) {
  switch (reason) {
    case FailureReason::kNone: return "";
    case FailureReason::kPerception: return "perception";
    case FailureReason::kRegistration: return "registration";
    case FailureReason::kIk: return "IK";
    case FailureReason::kExecution: return "execution";
    case FailureReason::kGraspMissed: return "grasp missed";
    case FailureReason::kPlacedOffTarget: return "placed off target";
    case FailureReason::kPhysicsUnstable: return "physics unstable";
  }
  return "unknown";
}

FailureReason failureReasonOf(ExecutionFailure failure) {
  if (failure == ExecutionFailure::kNone) return FailureReason::kNone;
  if (failure == ExecutionFailure::kNotRegistered) return FailureReason::kRegistration;
  if (isIkFailure(failure)) return FailureReason::kIk;
  return FailureReason::kExecution;
}

SimExecution executeInSim(const Action& action, const sim::World& world, const SimRigOptions& options,
                          const sim::SuccessCriterion* criterion) {
  return executeSequenceInSim({SequenceItem{action, false}}, world, options, criterion);
}

namespace {

// Runs one item of a sequence on `rig` (executeSequenceInSim); false when it ended the
// sequence (out's reason and message say why).
bool runItem(const SequenceItem& item, std::size_t index, std::size_t count, SimRig& rig, SimExecution* out) {
  // Messages of a longer sequence say which item: "item 2 ('stack'): ...".
  const std::string prefix = count > 1 ? "item " + std::to_string(index + 1) + " ('" + item.action.name + "'): " : "";
  auto fail = [&](FailureReason reason, const std::string& message) {
    out->reason = reason;
    out->message = prefix + message;
    return false;
  };
  if (item.repeat) {
    out->seen.clear();  // the executor perceives before each repetition itself
    if (Status s = rig.executor().startRepeated(item.action, rig.landmarks(), rig.options().repeat, nullptr,
                                                &out->execution_failure);
        !s)
      return fail(out->execution_failure == ExecutionFailure::kNone ? FailureReason::kPerception
                                                                     : failureReasonOf(out->execution_failure),
                  s.message());
  } else {
    std::vector<Landmark> seen;
    if (Status s = rig.landmarks().perceive(&seen); !s) return fail(FailureReason::kPerception, s.message());
    out->seen = seen;
    if (Status s = rig.executor().start(item.action, seen, nullptr, &out->execution_failure); !s)
      return fail(failureReasonOf(out->execution_failure), s.message());
  }
  out->report = rig.executor().wait();
  out->item_reports.push_back(out->report);
  out->execution_failure = out->report.failure;
  out->plan = rig.executor().lastPlan();
  if (out->report.outcome != ExecutionReport::Outcome::kCompleted)
    return fail(FailureReason::kExecution, std::string(toString(out->report.outcome)) + ": " + out->report.message);
  return true;
}

}  // namespace

SimExecution executeSequenceInSim(const std::vector<SequenceItem>& items, const sim::World& world,
                                  const SimRigOptions& options, const sim::SuccessCriterion* criterion) {
  const auto t0 = std::chrono::steady_clock::now();
  SimExecution out;
  std::unique_ptr<SimRig> rig;
  auto finish = [&]() {
    if (rig) {
      out.final_world = rig->world().world();
      out.events = rig->world().events();
      out.sim_seconds = rig->robot().simTime();
      if (const auto why = sim::firstInstability(out.events)) {
        out.message = "the physics went unstable: " + *why + (out.message.empty() ? "" : "; then: " + out.message);
        out.reason = FailureReason::kPhysicsUnstable;
      }
    } else {
      out.final_world = world;
    }
    out.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
  };
  if (Status s = SimRig::create(world, options, &rig); !s) {
    out.reason = FailureReason::kExecution;
    out.message = s.message();
    return finish();
  }
  const std::array<Eigen::VectorXd, 2> before = {jointsOf(rig->robot(), Arm::kRight),
                                                 jointsOf(rig->robot(), Arm::kLeft)};
  if (items.empty()) {
    out.reason = FailureReason::kExecution;
    out.message = "the sequence has no actions";
    return finish();
  }
  bool completed = true;
  for (std::size_t i = 0; i < items.size() && completed; ++i) completed = runItem(items[i], i, items.size(), *rig, &out);
  for (Arm arm : kArms)
    if (!jointsOf(rig->robot(), arm).isApprox(before[static_cast<std::size_t>(arm)], 0.0)) out.robot_moved = true;
  if (!completed) return finish();
  finish();
  if (criterion && out.reason == FailureReason::kNone) {
    if (Status s = sim::judgeSuccess(out.final_world, *criterion); !s) {
      // Grasped: placed off target. Never grasped: a grasp that closed on nothing
      // missed; a push (a pushing task never closes the hand) left it off target.
      bool grasped = false, missed = false, pushed = false;
      for (const auto& e : out.events) {
        grasped |= e.kind == sim::WorldEvent::Kind::kGrasped && e.object == criterion->object;
        pushed |= e.kind == sim::WorldEvent::Kind::kPushed && e.object == criterion->object;
        missed |= e.kind == sim::WorldEvent::Kind::kGraspMissed;
      }
      out.reason = grasped || (pushed && !missed) ? FailureReason::kPlacedOffTarget : FailureReason::kGraspMissed;
      out.message = s.message();
    }
  }
  return out;
}

Status runTrials(const Action& action, const sim::World& nominal, int variations, std::uint64_t seed,
                 const SimRigOptions& options, const std::function<void(const TrialOutcome&)>& on_trial,
                 TrialSummary* summary) {
  return runTrials({SequenceItem{action, false}}, nominal, variations, seed, options, on_trial, summary);
}

Status runTrials(const std::vector<SequenceItem>& items, const sim::World& nominal, int variations,
                 std::uint64_t seed, const SimRigOptions& options,
                 const std::function<void(const TrialOutcome&)>& on_trial, TrialSummary* summary) {
  if (!nominal.success)
    return Status::Error("scene '" + nominal.name + "' has no success criterion (\"success\" in the scene file)");
  if (variations < 1) return Status::Error("variations must be at least 1");
  TrialSummary result;
  for (int i = 0; i < variations; ++i) {
    TrialOutcome t;
    t.index = i;
    t.seed = seed + static_cast<std::uint64_t>(i);
    sim::World varied;
    if (Status s = sim::varyWorld(nominal, t.seed, &varied); !s) return s;
    SimRigOptions o = options;
    o.camera_seed = t.seed * 7919u + 1u;
    t.execution = executeSequenceInSim(items, varied, o, &*nominal.success);
    ++result.trials;
    if (t.execution.reason == FailureReason::kNone) ++result.successes;
    if (on_trial) on_trial(t);
    result.outcomes.push_back(std::move(t));
  }
  *summary = std::move(result);
  return Status::Ok();
}

}  // namespace pbd::apps
