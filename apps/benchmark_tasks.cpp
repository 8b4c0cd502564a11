#include "benchmark_tasks.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <unistd.h>

#include "pbd/core/action_library.h"
#include "pbd/planning/config.h"
#include "pbd/planning/robot_model.h"
#if PBD_WITH_COLLISION
#include "pbd/planning/collision.h"
#endif
#include "pbd/core/format.h"
#include "pbd/core/mirror.h"
#include "pbd/core/option_check.h"
#include "pbd/core/session.h"
#include "pbd/registration/registration.h"

namespace pbd::apps {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

bool allDigits(const std::string& s) {
  return !s.empty() && s.size() < 9 && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

Status readText(const std::string& path, const std::string& what, std::string* text) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::Error(what + ": cannot be opened (missing or unreadable)");
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) return Status::Error(what + ": read error");
  *text = s.str();
  return Status::Ok();
}

}  // namespace

namespace {

// The turns about the world's vertical through the centre of a box-like `body` that map it
// onto itself, each as a rotation in the body's frame: the yaw a seen box's landmark is
// known by only up to (the camera cannot tell a box from itself turned a half turn, or a
// quarter turn when its two horizontal sides are equal). The vertical is the body axis
// nearest the world's z: the z axis of a box resting on its bottom, but the x axis of a
// lid standing on its edge (task 12's lunchbox lid, pitched 90 deg), whose half turn about
// its own z axis would lay it on its other face. A body tilted more than 20 deg off every
// axis has no such turn (only the identity).
std::vector<Pose> turnsAboutVertical(const sim::SceneObject& body) {
  const Eigen::Vector3d up = body.pose.linear().transpose() * Eigen::Vector3d::UnitZ();
  int axis = 0;
  up.cwiseAbs().maxCoeff(&axis);
  std::vector<Pose> out{Pose::Identity()};
  if (std::abs(up[axis]) < std::cos(20.0 * M_PI / 180.0)) return out;
  const int a = (axis + 1) % 3, b = (axis + 2) % 3;
  const int order = std::abs(body.size[a] - body.size[b]) < 1e-3 ? 4 : 2;
  const Eigen::Vector3d about = Eigen::Vector3d::Unit(axis);
  for (int k = 1; k < order; ++k) out.push_back(Pose(Eigen::AngleAxisd(2.0 * M_PI * k / order, about)));
  return out;
}

}  // namespace

// How far a landmark's placement on its object moved between the demonstration
// (rel_d = T_object^-1 T_landmark then) and now (rel_e): the largest displacement of
// the object's bounding-box corners under rel_e rel_d^-1, minimised over the object's
// turns about the vertical that map it onto itself (turnsAboutVertical). A round object's
// landmark may turn freely about the object's axis: there the offset is the change of the
// landmark origin's distance from the axis and of its height.
double placementOffset(const sim::SceneObject& body, const Pose& rel_d, const Pose& rel_e) {
  if (body.yawSymmetry() == 0) {
    const Eigen::Vector3d a = rel_d.translation(), b = rel_e.translation();
    return std::hypot(std::hypot(a.x(), a.y()) - std::hypot(b.x(), b.y()), a.z() - b.z());
  }
  double best = std::numeric_limits<double>::infinity();
  for (const Pose& turn : turnsAboutVertical(body)) {
    const Pose change = turn * rel_e * rel_d.inverse();
    double worst = 0.0;
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d corner(((c & 1) ? 0.5 : -0.5) * body.size.x(), ((c & 2) ? 0.5 : -0.5) * body.size.y(),
                                   ((c & 4) ? 0.5 : -0.5) * body.size.z());
      worst = std::max(worst, (change * corner - corner).norm());
    }
    best = std::min(best, worst);
  }
  return best;
}

LandmarkCheck checkLandmarks(const Action& action, const sim::World& demo_world, const std::vector<Landmark>& located,
                             const sim::World& situation, bool mirrored) {
  LandmarkCheck out;
  for (const Landmark& now : located) {
    if (now.type != LandmarkType::kObject) continue;
    const auto then = std::find_if(action.landmarks.begin(), action.landmarks.end(),
                                   [&](const Landmark& l) { return l.name == now.name; });
    if (then == action.landmarks.end()) continue;
    const sim::WorldObject* demo_object = nearestObject(demo_world, then->pose.translation());
    const sim::WorldObject* seen_object = nearestObject(situation, now.pose.translation());
    if (!demo_object || !seen_object) continue;
    if (seen_object->name() != demo_object->name()) {
      out.wrong_object = now.name + " was on " + demo_object->name() + " at the demonstration, now on " +
                         seen_object->name();
      continue;
    }
    // A mirrored plan's landmarks are the mirrored demonstration's: its placement on the
    // (mirrored) object is S rel_d S (core/mirror.h), and every object shape here is
    // symmetric under that reflection.
    const Pose demonstrated = demo_object->body.pose.inverse() * then->pose;
    const Pose rel_d = mirrored ? mirrorPose(demonstrated) : demonstrated;
    const Pose rel_e = seen_object->body.pose.inverse() * now.pose;
    const double offset = placementOffset(seen_object->body, rel_d, rel_e);
    if (!(out.max_offset >= offset)) out.max_offset = offset;
  }
  return out;
}

namespace {

struct Demonstration {
  Status status = Status::Ok();
  Action action;
  std::vector<sim::WorldEvent> events;
};

// Runs the task's demo script in a fresh rig on its nominal scene, with a library in a
// temporary file (removed after).
Demonstration demonstrate(const BenchmarkTask& task, const SimRigOptions& rig_options, int index) {
  Demonstration out;
  std::unique_ptr<SimRig> rig;
  if (Status s = SimRig::create(task.world, rig_options, &rig); !s) {
    out.status = s;
    return out;
  }
  const fs::path db = fs::temp_directory_path() /
                      ("pbd-benchmark-" + std::to_string(::getpid()) + "-" + std::to_string(index) + ".db");
  std::error_code ec;
  fs::remove(db, ec);
  try {
    ActionLibrary library = ActionLibrary::open(db.string());
    Session session(rig->robot(), rig->landmarks(), rig->executor(), nullptr, library);
    out.status = runDemoScript(task.demo, task.name + "/demo.txt", session, *rig);
    if (out.status) {
      const auto snap = session.snapshot();
      if (!snap.current_action || snap.current_action->steps.empty())
        out.status = Status::Error(task.name + "/demo.txt: the script recorded no steps");
      else
        out.action = *snap.current_action;
    }
  } catch (const std::exception& e) {
    out.status = Status::Error(task.name + ": action library " + db.string() + ": " + e.what());
  }
  out.events = rig->world().events();
  rig.reset();
  fs::remove(db, ec);
  return out;
}

}  // namespace

std::vector<Landmark> pairedSeen(const Action& action, const std::vector<Landmark>& seen,
                                 const registration::MatcherOptions& matching) {
  std::vector<Landmark> out;
  const registration::RegistrationResult reg = registration::registerAction(action, seen, matching);
  for (const auto& pair : reg.pairs) {
    if (pair.seen_index >= seen.size()) continue;
    Landmark l = seen[pair.seen_index];
    l.name = pair.action_name;
    out.push_back(std::move(l));
  }
  return out;
}

namespace {

TaskFailure classify(const SimExecution& e, const BenchmarkTask& task, const Demonstration& demo, double tolerance,
                     const registration::MatcherOptions& matching, int situation, std::uint64_t seed, double* offset) {
  TaskFailure f;
  f.situation = situation;
  f.seed = seed;
  f.message = e.message;
  f.pushes = pushesOf(e.events);
  f.execution_failure = e.execution_failure;
  if (e.plan) f.arms_switched = e.plan->arms_switched;
  LandmarkCheck check;
  // e.final_world: the situation's starting arrangement (the caller's copy).
  if (e.plan) check = checkLandmarks(demo.action, task.world, e.plan->located, e.final_world, e.plan->arms_switched);
  else if (e.reason == FailureReason::kIk)
    check = checkLandmarks(demo.action, task.world, pairedSeen(demo.action, e.seen, matching), e.final_world, false);
  *offset = check.max_offset;
  f.landmark_offset = check.max_offset;
  // A step out of reach because a landmark was paired with another object is the
  // registration's fault, not the reach's.
  const bool wrong_object = !check.wrong_object.empty();
  if (wrong_object) f.message = check.wrong_object + "; " + e.message;
  switch (e.reason) {
    case FailureReason::kNone: f.cause = TaskFailureCause::kNone; return f;
    case FailureReason::kPerception: f.cause = TaskFailureCause::kPerception; return f;
    case FailureReason::kRegistration: f.cause = TaskFailureCause::kRegistration; return f;
    case FailureReason::kIk: f.cause = wrong_object ? TaskFailureCause::kRegistration : TaskFailureCause::kIk; return f;
    case FailureReason::kExecution: f.cause = TaskFailureCause::kExecution; return f;
    case FailureReason::kPhysicsUnstable: f.cause = TaskFailureCause::kPhysicsUnstable; return f;
    case FailureReason::kGraspMissed:
    case FailureReason::kPlacedOffTarget: break;
  }
  const std::string& goal_object = task.world.success->object;
  bool demo_grasped = false, grasped = false;
  for (const auto& ev : demo.events)
    if (ev.kind == sim::WorldEvent::Kind::kGrasped && ev.object == goal_object) demo_grasped = true;
  for (const auto& ev : e.events)
    if (ev.kind == sim::WorldEvent::Kind::kGrasped && ev.object == goal_object) grasped = true;
  if (wrong_object) {
    f.cause = TaskFailureCause::kRegistration;
  } else if (check.max_offset > tolerance) {
    f.cause = TaskFailureCause::kPerceptionOffset;
    f.message = "a landmark sat " + fixed(check.max_offset, 3) + " m off its place on its object; " + e.message;
  } else if (demo_grasped && !grasped) {
    f.cause = TaskFailureCause::kGraspMissed;
  } else {
    f.cause = TaskFailureCause::kPlacedOffTarget;
  }
  return f;
}

}  // namespace

const char* toString(LandmarkMode mode) { return mode == LandmarkMode::kBox ? "box" : "icp"; }

std::vector<std::string> pushesOf(const std::vector<sim::WorldEvent>& events) {
  std::vector<std::string> out;
  for (const sim::WorldEvent& e : events) {
    if (e.kind != sim::WorldEvent::Kind::kPushed) continue;
    const std::string by = e.detail.empty() ? std::string("the ") + toString(e.arm) + " hand" : e.detail;
    const std::string push = e.object + " by " + by;
    if (std::find(out.begin(), out.end(), push) == out.end()) out.push_back(push);
  }
  return out;
}

std::vector<std::string> armContactsOf(const std::vector<sim::WorldEvent>& events) {
  std::vector<std::string> out;
  for (const sim::WorldEvent& e : events) {
    std::string contact;
    if (e.kind == sim::WorldEvent::Kind::kArmInTable) contact = "table by " + e.detail;
    else if (e.kind == sim::WorldEvent::Kind::kPushed && !e.detail.empty()) contact = e.object + " by " + e.detail;
    if (!contact.empty() && std::find(out.begin(), out.end(), contact) == out.end()) out.push_back(contact);
  }
  return out;
}

std::string armsIntersectionOf(const ExecutionPlan& plan, const planning::RobotModel& model,
                               const std::array<const planning::ChainModel*, 2>& chains, double step) {
#if PBD_WITH_COLLISION
  if (!chains[0] || !chains[1] || !(step > 0.0)) return "";
  planning::CollisionWorld world(model);
  planning::ArmCollisionChecker right(world, *chains[0]), left(world, *chains[1]);
  const double end = plan.trajectory.duration();
  for (double t = 0.0;; t = std::min(t + step, end)) {
    const auto sample = plan.trajectory.sample(t);
    planning::CollisionPair pair;
    if (right.armsTouch(sample.position[0], left, sample.position[1], /*with_margin=*/false, &pair)) {
      std::ostringstream at;
      at.setf(std::ios::fixed);
      at.precision(2);
      at << pair.arm_link << " and " << pair.other << " at " << t << " s";
      return at.str();
    }
    if (t >= end) return "";
  }
#else
  (void)plan, (void)model, (void)chains, (void)step;
  return "";
#endif
}

const char* toString(TaskFailureCause cause) {
  switch (cause) {
    case TaskFailureCause::kNone: return "";
    case TaskFailureCause::kNeedsPhysics: return "needs physics";
    case TaskFailureCause::kDemonstration: return "demonstration";
    case TaskFailureCause::kUnreachable: return "unreachable";
    case TaskFailureCause::kPerception: return "perception";
    case TaskFailureCause::kRegistration: return "registration";
    case TaskFailureCause::kIk: return "IK";
    case TaskFailureCause::kPerceptionOffset: return "perception offset";
    case TaskFailureCause::kGraspMissed: return "grasp missed";
    case TaskFailureCause::kPlacedOffTarget: return "placed off target";
    case TaskFailureCause::kPhysicsUnstable: return "physics unstable";
    case TaskFailureCause::kExecution: return "execution";
  }
  return "unknown";
}

int paperSuccesses(int task_number) {
  // Alexandrova et al. 2014, Table III: successes of 5 per task, tasks 1-12.
  static const int kTable3[12] = {4, 4, 5, 3, 5, 5, 4, 3, 4, 5, 4, 4};
  return task_number >= 1 && task_number <= 12 ? kTable3[task_number - 1] : -1;
}

Status parseArtifacts(const std::string& text, SensorArtifacts* artifacts) {
  SensorArtifacts a = *artifacts;
  a.projector_shadow = a.mixed_pixels = a.head_viewpoint = a.extrinsic_error = false;
  if (text == "all") {
    a.projector_shadow = a.mixed_pixels = a.head_viewpoint = a.extrinsic_error = true;
  } else if (text != "none") {
    std::stringstream in(text);
    for (std::string item; std::getline(in, item, ',');) {
      if (item == "shadow") a.projector_shadow = true;
      else if (item == "mixed") a.mixed_pixels = true;
      else if (item == "head") a.head_viewpoint = true;
      else if (item == "extrinsic") a.extrinsic_error = true;
      else
        return Status::Error("artifacts '" + text + "': unknown '" + item +
                             "' (expected all, none or a comma list of shadow, mixed, head, extrinsic)");
    }
  }
  *artifacts = a;
  return Status::Ok();
}

std::string toString(const SensorArtifacts& a) {
  std::string out;
  auto add = [&](bool on, const char* word) {
    if (on) out += (out.empty() ? "" : ",") + std::string(word);
  };
  add(a.projector_shadow, "shadow");
  add(a.mixed_pixels, "mixed");
  add(a.head_viewpoint, "head");
  add(a.extrinsic_error, "extrinsic");
  return out.empty() ? "none" : out;
}

bool TaskBenchmarkOptions::IsValid(std::string* error) const {
  if (situations < 1 || situations > 1000) return optionInvalid(error, "situations must be in [1, 1000]");
  if (modes.empty()) return optionInvalid(error, "at least one landmark mode is needed");
  if (!(offset_tolerance > 0.0)) return optionInvalid(error, "offset_tolerance must be positive");
  std::string why;
  if (!rig.IsValid(&why)) return optionInvalid(error, "rig: " + why);
  if (!setup.IsValid(&why)) return optionInvalid(error, "setup: " + why);
  if (!(thread_capture > 0.0 && thread_capture < 0.05)) return optionInvalid(error, "thread_capture must be in (0, 0.05) m");
  return true;
}

Status loadBenchmarkTasks(const std::string& dir, const std::vector<std::string>& selection,
                          std::vector<BenchmarkTask>* tasks) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return Status::Error("task directory '" + dir + "' does not exist");
  std::vector<BenchmarkTask> all;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (!entry.is_directory()) continue;
    const std::string name = entry.path().filename().string();
    const auto underscore = name.find('_');
    if (underscore == std::string::npos || !allDigits(name.substr(0, underscore))) continue;
    BenchmarkTask t;
    t.name = name;
    t.number = std::stoi(name.substr(0, underscore));
    t.dir = entry.path().string();
    if (Status s = sim::loadWorld(t.dir + "/scene.json", &t.world); !s)
      return Status::Error("task " + name + ": " + s.message());
    if (!t.world.success) return Status::Error("task " + name + ": scene.json has no success criterion (\"success\")");
    if (Status s = readText(t.dir + "/demo.txt", "task " + name + ": demo.txt", &t.demo); !s) return s;
    all.push_back(std::move(t));
  }
  if (ec) return Status::Error("task directory '" + dir + "': " + ec.message());
  std::sort(all.begin(), all.end(), [](const BenchmarkTask& a, const BenchmarkTask& b) {
    return a.number != b.number ? a.number < b.number : a.name < b.name;
  });
  if (all.empty()) return Status::Error("task directory '" + dir + "' holds no task (NN_name/ folders)");
  if (selection.empty()) {
    *tasks = std::move(all);
    return Status::Ok();
  }
  std::vector<BenchmarkTask> chosen;
  for (const std::string& want : selection) {
    auto it = std::find_if(all.begin(), all.end(), [&](const BenchmarkTask& t) {
      return allDigits(want) ? t.number == std::stoi(want) : t.name == want;
    });
    if (it == all.end()) {
      std::string names;
      for (const auto& t : all) names += (names.empty() ? "" : ", ") + t.name;
      return Status::Error("task '" + want + "' is not in " + dir + " (tasks: " + names + ")");
    }
    if (std::none_of(chosen.begin(), chosen.end(), [&](const BenchmarkTask& t) { return t.name == it->name; }))
      chosen.push_back(*it);
  }
  *tasks = std::move(chosen);
  return Status::Ok();
}

namespace {

// The rig every perception of the run uses: the Kinect artifacts and this robot's
// camera error. The head target is set per execution (executionRig).
SimRigOptions benchmarkRig(const TaskBenchmarkOptions& options) {
  SimRigOptions rig = options.rig;
  rig.kinect.projector_shadow = options.artifacts.projector_shadow;
  rig.kinect.mixed_pixels = options.artifacts.mixed_pixels;
  if (options.artifacts.extrinsic_error) rig.camera_extrinsic_error = options.artifacts.extrinsic_error_pose;
#if PBD_WITH_MUJOCO
  rig.mujoco.thread_capture = options.thread_capture;
  rig.mujoco.arm_contact = options.arm_contact;
#endif
  return rig;
}

// The centre of the task's own objects (not the clutter): where a person points the head.
Eigen::Vector3d taskObjectsCentre(const sim::World& nominal, const sim::World& situation) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (const auto& o : nominal.objects)
    if (const sim::WorldObject* now = situation.find(o.name())) sum += now->body.pose.translation(), ++n;
  return n ? Eigen::Vector3d(sum / n) : situation.table.pose.translation();
}

// The arm links' contacts of one executed situation, into the task's count and list.
// Whether there was one.
bool recordArmContacts(const std::vector<sim::WorldEvent>& events, TaskOutcome* to) {
  const std::vector<std::string> contacts = armContactsOf(events);
  if (contacts.empty()) return false;
  ++to->arm_contact_trials;
  for (const std::string& c : contacts)
    if (std::find(to->arm_contacts.begin(), to->arm_contacts.end(), c) == to->arm_contacts.end())
      to->arm_contacts.push_back(c);
  return true;
}

TaskFailure notRunFailure(TaskFailureCause cause, int situation, std::uint64_t seed, const std::string& message) {
  TaskFailure f;
  f.situation = situation;
  f.seed = seed;
  f.cause = cause;
  f.message = message;
  return f;
}

// One task's situations, drawn once and shared by every landmark mode.
struct DrawnSituation {
  int index = 0;  // 0-based
  std::uint64_t seed = 0;
  Status status = Status::Ok();  // not OK: no reachable draw (the message says why)
  Situation situation;
};

std::vector<DrawnSituation> drawSituations(const BenchmarkTask& task, const Action& action,
                                           const SituationMaker& maker, const std::vector<int>& kept,
                                           std::uint64_t first_seed,
                                           const std::function<void(const std::string&)>& say) {
  std::vector<DrawnSituation> out;
  for (int i : kept) {
    DrawnSituation d;
    d.index = i;
    d.seed = first_seed + static_cast<std::uint64_t>(i);
    d.status = maker.make(task.world, action, d.seed, &d.situation);
    if (!d.status) say(task.name + " situation " + std::to_string(i + 1) + ": " + d.status.message());
    else if (d.situation.unreachable_draws > 0)
      say(task.name + " situation " + std::to_string(i + 1) + ": " + std::to_string(d.situation.unreachable_draws) +
          " unreachable draw(s) excluded (last: " + d.situation.last_unreachable + ")");
    out.push_back(std::move(d));
  }
  return out;
}

// The robot's collision model and arm chains for armsIntersectionOf (none when pbd is
// built without the collision world or the model does not load: then not counted).
struct ArmsModel {
  std::unique_ptr<sim::SimRobot> robot;
  planning::RobotModel model;
  bool loaded = false;
};

ArmsModel loadArmsModel(const SimRigOptions& rig) {
  ArmsModel m;
#if PBD_WITH_COLLISION
  m.loaded = sim::SimRobot::create(rig.robot, &m.robot).ok() &&
             planning::RobotModel::fromUrdfFile(rig.robot.urdf_path, &m.model).ok();
#else
  (void)rig;
#endif
  return m;
}

// The executed situation's arm-into-arm instant (armsIntersectionOf), into the task's count.
// Whether there was one.
bool recordArmsIntersection(const SimExecution& e, const ArmsModel& arms, TaskOutcome* to) {
  if (!arms.loaded || !e.plan || !e.robot_moved) return false;
  const std::string at = armsIntersectionOf(
      *e.plan, arms.model, {&arms.robot->armChain(Arm::kRight), &arms.robot->armChain(Arm::kLeft)});
  if (at.empty()) return false;
  ++to->arms_intersect_trials;
  to->arms_intersections.push_back(at);
  return true;
}

// Runs one landmark mode on a task's drawn situations.
void runMode(const TaskBenchmarkOptions& options, const BenchmarkTask& task, const Demonstration& demo,
             const std::vector<DrawnSituation>& drawn, LandmarkMode mode,
             const std::function<void(const std::string&)>& say, TaskOutcome* to) {
  SimRigOptions rig = benchmarkRig(options);
  rig.refine_objects = mode == LandmarkMode::kIcp;
  const ArmsModel arms = loadArmsModel(rig);
  const std::string tag = task.name + " [" + toString(mode) + "] situation ";
  for (const DrawnSituation& d : drawn) {
    to->unreachable_draws += d.situation.unreachable_draws;
    if (!d.status) {
      to->failures.push_back(notRunFailure(TaskFailureCause::kUnreachable, d.index + 1, d.seed, d.status.message()));
      continue;
    }
    const sim::World& varied = d.situation.world;
    to->clutter_objects += static_cast<int>(d.situation.clutter.added.size());
    rig.camera_seed = d.seed * 7919u + 1u;
    if (options.artifacts.head_viewpoint) rig.head_target = taskObjectsCentre(task.world, varied);
    const SimExecution e = executeInSim(demo.action, varied, rig, &*task.world.success);
    double offset = std::numeric_limits<double>::quiet_NaN();
    // Landmark placement is judged against the situation's starting arrangement.
    SimExecution judged_against_start = e;
    judged_against_start.final_world = varied;
    TaskFailure f = classify(judged_against_start, task, demo, options.offset_tolerance, rig.executor.matching,
                             d.index + 1, d.seed, &offset);
    f.seed = d.situation.variation_seed;
    to->landmark_offsets.push_back(offset);
    const bool arm_contact = recordArmContacts(e.events, to);
    const bool arms_intersect = recordArmsIntersection(e, arms, to);
    to->arms_switched.push_back(f.arms_switched);
    const std::string mirrored = f.arms_switched.value_or(false) ? " [arms switched]" : "";
    if (e.reason == FailureReason::kNone) {
      ++to->successes;
      if (!arm_contact && !arms_intersect) ++to->clean_successes;
      say(tag + std::to_string(d.index + 1) + ": success" +
          (std::isfinite(offset) ? " (landmark offset " + fixed(offset, 3) + " m)" : "") + mirrored);
    } else {
      std::string pushed;
      for (const std::string& p : f.pushes) pushed += (pushed.empty() ? " (pushed: " : ", ") + p;
      say(tag + std::to_string(d.index + 1) + ": failed (" + toString(f.cause) + "): " + f.message +
          (pushed.empty() ? "" : pushed + ")") + mirrored);
      to->failures.push_back(f);
    }
  }
}

}  // namespace

Status runTaskBenchmark(const TaskBenchmarkOptions& options, const std::function<void(const std::string&)>& progress,
                        TaskBenchmarkResult* result) {
  std::string why;
  if (!options.IsValid(&why)) return Status::Error("benchmark options: " + why);
  const auto t0 = std::chrono::steady_clock::now();
  const std::string dir = options.tasks_dir.empty() ? sim::datasetsDir() + "/tasks" : options.tasks_dir;
  std::vector<BenchmarkTask> tasks;
  if (Status s = loadBenchmarkTasks(dir, options.tasks, &tasks); !s) return s;
  std::unique_ptr<SituationMaker> maker;
  if (Status s = SituationMaker::create(options.rig, options.setup, &maker); !s) return s;
  auto say = [&](const std::string& line) {
    if (progress) progress(line);
  };
  TaskBenchmarkResult out;
  out.physics = toString(options.rig.physics);
  out.protocol = toString(options.setup.protocol);
  out.artifacts = toString(options.artifacts);
  out.clutter_max = options.setup.clutter.max_objects;
  out.seed = options.seed;
  out.situations = options.situations;
  for (LandmarkMode m : options.modes) {
    ModeOutcome mo;
    mo.mode = m;
    out.modes.push_back(mo);
  }
  const SimRigOptions demo_rig = benchmarkRig(options);
  const int units = static_cast<int>(tasks.size()) * options.situations;
  for (std::size_t ti = 0; ti < tasks.size(); ++ti) {
    const BenchmarkTask& task = tasks[ti];
    const bool kinematic = options.rig.physics == Physics::kKinematic;
    std::vector<int> situations;  // 0-based, those kept
    for (int i = 0; i < options.situations; ++i)
      if (!options.keep_situation || options.keep_situation(static_cast<int>(ti) * options.situations + i, units))
        situations.push_back(i);
    Demonstration demo;
    std::string not_runnable;
    if (situations.empty()) {
      // Nothing of this task is run here (another shard's): no demonstration either.
    } else if (kinematic && !task.world.needs_physics.empty()) {
      not_runnable = task.world.needs_physics;
      say(task.name + ": needs physics, not run in the kinematic world (" + not_runnable + ")");
    } else {
      const auto d0 = std::chrono::steady_clock::now();
      demo = demonstrate(task, demo_rig, static_cast<int>(ti));
      const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - d0).count();
      if (!demo.status) {
        not_runnable = "demonstration failed: " + demo.status.message();
        say(task.name + ": " + not_runnable);
      } else {
        say(task.name + ": demonstrated (" + std::to_string(demo.action.steps.size()) + " steps, " +
            std::to_string(demo.action.landmarks.size()) + " landmarks, " + fixed(secs, 1) + " s)");
      }
    }
    const std::vector<DrawnSituation> drawn =
        not_runnable.empty() && !situations.empty()
            ? drawSituations(task, demo.action, *maker, situations, options.seed, say)
            : std::vector<DrawnSituation>{};
    for (std::size_t mi = 0; mi < options.modes.size(); ++mi) {
      const auto m0 = std::chrono::steady_clock::now();
      TaskOutcome to;
      to.name = task.name;
      to.number = task.number;
      to.paper_successes = paperSuccesses(task.number);
      to.trials = static_cast<int>(situations.size());
      if (!not_runnable.empty()) {
        to.runnable = false;
        to.not_runnable = not_runnable;
        const bool physics = kinematic && !task.world.needs_physics.empty();
        const TaskFailureCause cause = physics                              ? TaskFailureCause::kNeedsPhysics
                                       : sim::firstInstability(demo.events) ? TaskFailureCause::kPhysicsUnstable
                                                                            : TaskFailureCause::kDemonstration;
        for (int i : situations)
          to.failures.push_back(notRunFailure(cause, i + 1, options.seed + static_cast<std::uint64_t>(i), not_runnable));
      } else {
        runMode(options, task, demo, drawn, options.modes[mi], say, &to);
      }
      to.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - m0).count();
      ModeOutcome& mo = out.modes[mi];
      mo.total_successes += to.successes;
      mo.total_trials += to.trials;
      mo.tasks.push_back(std::move(to));
    }
  }
  out.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  *result = std::move(out);
  return Status::Ok();
}

std::string formatTaskTable(const TaskBenchmarkResult& r) {
  std::ostringstream out;
  out << "Table III in simulation (" << r.physics << " world, protocol " << r.protocol << ", clutter up to "
      << r.clutter_max << ", artifacts " << r.artifacts << ", seed " << r.seed << ", " << r.situations
      << " situations per task)\n";
  char buf[256];
  std::snprintf(buf, sizeof buf, "%-30s", "task");
  out << buf;
  for (const auto& m : r.modes) {
    std::snprintf(buf, sizeof buf, " %9s", (std::string(toString(m.mode)) + " lm").c_str());
    out << buf;
  }
  out << "  paper (PR2)  unreachable draws excluded\n";
  if (r.modes.empty()) return out.str();
  for (std::size_t t = 0; t < r.modes.front().tasks.size(); ++t) {
    const TaskOutcome& first = r.modes.front().tasks[t];
    std::snprintf(buf, sizeof buf, "%-30s", first.name.c_str());
    out << buf;
    for (const auto& m : r.modes) {
      const TaskOutcome& o = m.tasks[t];
      const bool physics = !o.failures.empty() && o.failures[0].cause == TaskFailureCause::kNeedsPhysics;
      const std::string cell = o.runnable ? std::to_string(o.successes) + "/" + std::to_string(o.trials)
                                          : (physics ? "physics" : "demo err");
      std::snprintf(buf, sizeof buf, " %9s", cell.c_str());
      out << buf;
    }
    const std::string paper =
        first.paper_successes >= 0 ? std::to_string(first.paper_successes) + "/" + std::to_string(kPaperTrialsPerTask)
                                   : "n/a";
    std::snprintf(buf, sizeof buf, "  %11s  %d\n", paper.c_str(), first.unreachable_draws);
    out << buf;
  }
  std::snprintf(buf, sizeof buf, "%-30s", "total");
  out << buf;
  for (const auto& m : r.modes) {
    std::snprintf(buf, sizeof buf, " %9s",
                  (std::to_string(m.total_successes) + "/" + std::to_string(m.total_trials)).c_str());
    out << buf;
  }
  int excluded = 0;
  for (const auto& o : r.modes.front().tasks) excluded += o.unreachable_draws;
  std::snprintf(buf, sizeof buf, "  %11s  %d\n",
                (std::to_string(kPaperTotalSuccesses) + "/" + std::to_string(kPaperTotalTrials)).c_str(), excluded);
  out << buf;
  out << "(paper: Alexandrova et al. 2014, Table III, 5 trials per task on the PR2. 'physics': needs a contact-physics "
         "world, counted as failed)\n";
  for (const auto& m : r.modes) {
    std::map<std::string, int> by_cause;
    for (const auto& o : m.tasks)
      for (const auto& f : o.failures) ++by_cause[toString(f.cause)];
    out << "\nfailures, " << toString(m.mode) << " landmarks:";
    if (by_cause.empty()) out << " none";
    for (const auto& [cause, n] : by_cause) out << " " << cause << " " << n << ";";
    out << "\n";
    for (const auto& o : m.tasks) {
      if (!o.runnable) {
        out << "  " << o.name << ": not run: " << o.not_runnable << "\n";
        continue;
      }
      for (const auto& f : o.failures)
        out << "  " << o.name << " situation " << f.situation << " (variation seed " << f.seed
            << "): " << toString(f.cause) << ": " << f.message
            << (f.arms_switched.value_or(false) ? " [arms switched]" : "") << "\n";
    }
  }
  std::snprintf(buf, sizeof buf, "\nwall time %.1f s\n", r.wall_seconds);
  out << buf;
  return out.str();
}

namespace {
// true / false, or null when unknown (no plan was made).
json optionalJson(const std::optional<bool>& v) { return v ? json(*v) : json(); }
}  // namespace

std::string taskBenchmarkJson(const TaskBenchmarkResult& r) {
  auto modeJson = [](const ModeOutcome& m) {
    json tasks = json::array();
    for (const auto& o : m.tasks) {
      json failures = json::array();
      for (const auto& f : o.failures) {
        const json offset = std::isfinite(f.landmark_offset) ? json(f.landmark_offset) : json();
        failures.push_back({{"situation", f.situation},
                            {"seed", f.seed},
                            {"reason", toString(f.cause)},
                            {"execution_failure", toString(f.execution_failure)},
                            {"message", f.message},
                            {"landmark_offset_m", offset},
                            {"pushes", f.pushes},
                            {"arms_switched", optionalJson(f.arms_switched)}});
      }
      json offsets = json::array();
      for (double v : o.landmark_offsets) offsets.push_back(std::isfinite(v) ? json(v) : json());
      json switched = json::array();
      for (const std::optional<bool>& v : o.arms_switched) switched.push_back(optionalJson(v));
      tasks.push_back({{"name", o.name},
                       {"number", o.number},
                       {"successes", o.successes},
                       {"trials", o.trials},
                       {"runnable", o.runnable},
                       {"not_runnable", o.not_runnable},
                       {"failures", failures},
                       {"landmark_offsets_m", offsets},
                       {"arms_switched", switched},
                       {"unreachable_draws", o.unreachable_draws},
                       {"clutter_objects", o.clutter_objects},
                       {"paper_successes", o.paper_successes},
                       {"arm_contact_trials", o.arm_contact_trials},
                       {"arm_contacts", o.arm_contacts},
                       {"wall_seconds", o.wall_seconds}});
    }
    json by_reason = json::object();
    for (const auto& o : m.tasks)
      for (const auto& f : o.failures) by_reason[toString(f.cause)] = by_reason.value(toString(f.cause), 0) + 1;
    return json{{"landmarks", toString(m.mode)},
                {"total_successes", m.total_successes},
                {"total_trials", m.total_trials},
                {"failures_by_reason", by_reason},
                {"tasks", tasks}};
  };
  json j;
  j["seed"] = r.seed;
  j["situations"] = r.situations;
  j["physics"] = r.physics;
  j["protocol"] = r.protocol;
  j["artifacts"] = r.artifacts;
  j["clutter_max"] = r.clutter_max;
  j["wall_seconds"] = r.wall_seconds;
  json per_task = json::array();
  for (int t = 1; t <= 12; ++t) per_task.push_back(paperSuccesses(t));
  j["paper"] = {{"total_successes", kPaperTotalSuccesses},
                {"total_trials", kPaperTotalTrials},
                {"per_task", per_task},
                {"source", "Alexandrova et al. 2014, Table III (tasks 1-12, of 5 each)"}};
  j["modes"] = json::array();
  for (const auto& m : r.modes) j["modes"].push_back(modeJson(m));
  // The documented fields (total_successes, total_trials, tasks) at the top level: of the one
  // mode run, or of the refined landmarks when both ran (the target is stated for ICP; the
  // box-centre ablation stays under "modes"), so a script reads them without a search.
  const ModeOutcome* primary = r.modes.size() == 1 ? &r.modes.front() : nullptr;
  for (const auto& m : r.modes)
    if (m.mode == LandmarkMode::kIcp) primary = &m;
  if (primary) {
    const json one = modeJson(*primary);
    for (auto it = one.begin(); it != one.end(); ++it) j[it.key()] = it.value();
  }
  return j.dump(2);
}

std::string taskBenchmarkSvg(const TaskBenchmarkResult& r) {
  const std::size_t n = r.modes.empty() ? 0 : r.modes.front().tasks.size();
  const int left = 50, top = 40, plot_h = 200, group_w = 60, bottom = 120;
  const int width = left + static_cast<int>(n) * group_w + 160, height = top + plot_h + bottom;
  const int max_y = std::max(1, r.situations);
  static const char* kColors[] = {"#4c72b0", "#dd8452", "#55a868", "#c44e52"};
  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
    << "\" font-family=\"sans-serif\" font-size=\"11\">\n";
  s << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  s << "<text x=\"" << left << "\" y=\"20\" font-size=\"13\">Successes per task (" << r.situations
    << " situations, " << r.physics << " world, protocol " << r.protocol << ", clutter up to " << r.clutter_max
    << ", artifacts " << r.artifacts << ", seed " << r.seed << ")</text>\n";
  for (int k = 0; k <= max_y; ++k) {
    const double y = top + plot_h - plot_h * static_cast<double>(k) / max_y;
    s << "<line x1=\"" << left << "\" x2=\"" << left + n * group_w << "\" y1=\"" << y << "\" y2=\"" << y
      << "\" stroke=\"#ddd\"/>\n";
    s << "<text x=\"" << left - 8 << "\" y=\"" << y + 4 << "\" text-anchor=\"end\">" << k << "</text>\n";
  }
  // One bar per mode and a grey one for the paper's Table III count.
  const double bar_w = (group_w - 12.0) / static_cast<double>(r.modes.size() + 1);
  for (std::size_t t = 0; t < n; ++t) {
    const double gx = left + t * group_w + 6.0;
    for (std::size_t m = 0; m < r.modes.size(); ++m) {
      const TaskOutcome& o = r.modes[m].tasks[t];
      const double h = plot_h * static_cast<double>(o.successes) / max_y;
      const double x = gx + m * bar_w;
      if (o.runnable) {
        s << "<rect x=\"" << x << "\" y=\"" << top + plot_h - h << "\" width=\"" << bar_w - 2 << "\" height=\"" << h
          << "\" fill=\"" << kColors[m % 4] << "\"/>\n";
      } else {
        s << "<text x=\"" << x + 0.5 * bar_w << "\" y=\"" << top + plot_h - 4
          << "\" text-anchor=\"middle\" font-size=\"9\" fill=\"#888\">-</text>\n";
      }
    }
    if (const int paper = r.modes.front().tasks[t].paper_successes; paper >= 0) {
      const double h = plot_h * static_cast<double>(paper) / max_y;
      s << "<rect x=\"" << gx + r.modes.size() * bar_w << "\" y=\"" << top + plot_h - h << "\" width=\"" << bar_w - 2
        << "\" height=\"" << h << "\" fill=\"#999\"/>\n";
    }
    const std::string& name = r.modes.front().tasks[t].name;
    s << "<text transform=\"translate(" << gx + 0.5 * (group_w - 12) << "," << top + plot_h + 10
      << ") rotate(45)\">" << name << (r.modes.front().tasks[t].runnable ? "" : " (physics)") << "</text>\n";
  }
  for (std::size_t m = 0; m < r.modes.size(); ++m) {
    const int y = top + 10 + static_cast<int>(m) * 18;
    const int x = left + static_cast<int>(n) * group_w + 20;
    s << "<rect x=\"" << x << "\" y=\"" << y << "\" width=\"12\" height=\"12\" fill=\"" << kColors[m % 4] << "\"/>\n";
    s << "<text x=\"" << x + 18 << "\" y=\"" << y + 10 << "\">" << toString(r.modes[m].mode) << " landmarks: "
      << r.modes[m].total_successes << "/" << r.modes[m].total_trials << "</text>\n";
  }
  s << "<text x=\"" << left + static_cast<int>(n) * group_w + 38 << "\" y=\"" << top + 10 + 18 * r.modes.size() + 8
    << "\">paper (PR2, of 5): " << kPaperTotalSuccesses << "/" << kPaperTotalTrials << " total</text>\n";
  s << "<rect x=\"" << left + static_cast<int>(n) * group_w + 20 << "\" y=\"" << top + 10 + 18 * r.modes.size() - 2
    << "\" width=\"12\" height=\"12\" fill=\"#999\"/>\n";
  s << "</svg>\n";
  return s.str();
}

}  // namespace pbd::apps
