// planExecution (keyframe_executor.h): the pure planning half of the executor, as the
// named steps of DESIGN.md "Execution": check the input, register, locate each used
// landmark (symmetry, refinement), absolute targets, the collision scene, IK per step
// and arm, timing. Every refusal carries an ExecutionFailure with its message.
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <utility>

#include "arm_steps.h"
#include "motion_ik.h"
#include "pbd/core/landmark_extent.h"
#include "pbd/core/motion.h"
#include "pbd/execution/keyframe_executor.h"
#include "pbd/planning/config.h"
#include "pbd/planning/kinematics.h"
#include "pbd/planning/relaxed_ik.h"
#if PBD_WITH_COLLISION
#include <random>

#include "pbd/planning/collision.h"
#include "pbd/planning/path_check.h"
#endif

namespace pbd {
namespace {

using execution_detail::idx;
using execution_detail::toVector;
using execution_detail::where;

Status refuse(ExecutionFailure why, std::string message, ExecutionFailure* failure) {
  if (failure) *failure = why;
  return Status::Error(std::move(message));
}

ExecutionFailure fromIk(planning::IkFailure reason) {
  switch (reason) {
    case planning::IkFailure::kOutOfReach: return ExecutionFailure::kIkOutOfReach;
    case planning::IkFailure::kJointLimits: return ExecutionFailure::kIkJointLimits;
    case planning::IkFailure::kCollision: return ExecutionFailure::kIkCollision;
    case planning::IkFailure::kInvalidInput: return ExecutionFailure::kInvalidRequest;
    case planning::IkFailure::kNone:
    case planning::IkFailure::kBudgetExhausted: break;
  }
  return ExecutionFailure::kIkBudgetExhausted;
}

// The options, the action, the arms and their start configurations; the collision
// scene when IK is collision-aware.
Status checkInput(const Action& action, const std::array<Eigen::VectorXd, 2>& start,
                  const std::array<ArmKinematics, 2>& arms, const ExecutorOptions& options,
                  const PlanningContext& context, ExecutionFailure* failure) {
  const ExecutionFailure invalid = ExecutionFailure::kInvalidRequest;
  std::string why;
  if (!options.IsValid(&why)) return refuse(invalid, "executor options: " + why, failure);
  if (Status s = validateAction(action); !s) return refuse(invalid, "action '" + action.name + "': " + s.message(), failure);
  if (action.steps.empty()) return refuse(invalid, "action '" + action.name + "' has no steps", failure);
  if (options.collision_aware && (!context.world || !context.world->robot))
    return refuse(invalid, "collision-aware IK needs the robot model and the scene (ExecutionWorld); none was given",
                  failure);
  for (Arm arm : kArms) {
    const ArmKinematics& k = arms[idx(arm)];
    if (!k.chain) return refuse(invalid, std::string("no kinematic chain for the ") + toString(arm) + " arm", failure);
    if (start[idx(arm)].size() != k.chain->numJoints() || !start[idx(arm)].allFinite())
      return refuse(invalid,
                    std::string("the ") + toString(arm) + " arm's current configuration has " +
                        std::to_string(start[idx(arm)].size()) + " values for " +
                        std::to_string(k.chain->numJoints()) + " joints",
                    failure);
  }
  return Status::Ok();
}

}  // namespace

registration::RegistrationResult execution_detail::registerForPlan(const std::vector<Landmark>& used,
                                                                   const std::vector<Landmark>& seen,
                                                                   const ExecutorOptions& options,
                                                                   const PlanningContext& context) {
  auto registerAmong = [&](const std::vector<Landmark>& candidates) {
    return context.consumed ? registerExcludingConsumed(used, candidates, *context.consumed, options.matching)
                            : registration::registerLandmarks(used, candidates, options.matching);
  };
  if (context.unpairable.empty()) return registerAmong(seen);
  // Registered among the others; the pairs' indices then refer to `seen` again.
  std::vector<Landmark> candidates;
  std::vector<std::size_t> index_in_seen;
  for (std::size_t j = 0; j < seen.size(); ++j) {
    if (std::find(context.unpairable.begin(), context.unpairable.end(), seen[j].name) != context.unpairable.end())
      continue;
    candidates.push_back(seen[j]);
    index_in_seen.push_back(j);
  }
  registration::RegistrationResult out = registerAmong(candidates);
  for (auto& pair : out.pairs)
    if (pair.seen_index < index_in_seen.size()) pair.seen_index = index_in_seen[pair.seen_index];
  return out;
}

namespace {

// Step 2: registers L_a (the landmarks some step uses, returned in `used`) to L_e. A
// partial plan goes on without the unmatched landmarks: `not_found` maps each to why.
Status registerUsedLandmarks(const Action& action, const std::vector<Landmark>& seen, const ExecutorOptions& options,
                             const PlanningContext& context, std::vector<Landmark>* used, ExecutionPlan* out,
                             std::map<std::string, std::string>* not_found, ExecutionFailure* failure) {
  for (const auto& name : usedLandmarks(action)) used->push_back(*findLandmark(action, name));
  const Stopwatch watch;
  const bool partial = context.partial;
  out->registration = execution_detail::registerForPlan(*used, seen, options, context);
  out->timings.registration = watch.elapsed();
  if (!out->registration.status.ok())
    return refuse(ExecutionFailure::kInvalidRequest, out->registration.toStatus().message(), failure);
  if (!out->registration.complete() && !partial)
    return refuse(ExecutionFailure::kNotRegistered, out->registration.toStatus().message(), failure);
  for (const auto& u : out->registration.unmatched) (*not_found)[u.name] = "cannot register " + u.text;
  return Status::Ok();
}

// Step 3 for one matched landmark: the seen frame turned to the symmetry-equivalent yaw
// nearest the demonstration's (landmark_symmetry.h), once, for execution and preview
// alike, before refinement: the refiner starts from it, and it is what stays when
// refinement is not kept.
void locateLandmark(const Landmark& demonstrated, const Landmark& seen, ObjectRefiner* refiner,
                    const ExecutorOptions& options, ExecutionPlan* out) {
  Landmark located = demonstrated;
  YawResolution yaw;
  const Landmark now = options.resolve_symmetric_yaw
                           ? resolveSymmetricYaw(demonstrated, seen, pairSymmetry(demonstrated, seen, options.symmetry),
                                                 &yaw)
                           : seen;
  located.pose = now.pose;
  std::string note = "not refined (" + std::string(toString(demonstrated.type)) + " landmark)";
  if (demonstrated.type == LandmarkType::kObject) {
    if (!options.refine_objects || !refiner) {
      note = "not refined (refinement off)";
    } else if (demonstrated.points.empty()) {
      note = "not refined (no demonstration points)";
    } else {
      Pose refined;
      Status r = refiner->refine(demonstrated, now, &refined);
      if (r.ok()) {
        located.pose = refined;
        note = "refined";
        // A round object's refined yaw is as arbitrary as its footprint's (ICP's
        // hypotheses and its fit cannot tell turns of a round object apart): keep the
        // demonstration's yaw and the refined position.
        if (yaw.symmetry == YawSymmetry::kContinuous) {
          const double again = yawBetween(refined, demonstrated.pose);
          located.pose = turnLandmark(located, again).pose;
          yaw.turn += again;
        }
      } else {
        note = "not refined: " + r.message();
      }
    }
  }
  out->located.push_back(std::move(located));
  out->refinement_notes.push_back(std::move(note));
  out->yaw_resolutions.push_back(yaw);
}

// Step 3: every used landmark that was matched, located now (unmatched ones are left
// out: a partial plan only).
void locateLandmarks(const std::vector<Landmark>& used, const std::vector<Landmark>& seen, ObjectRefiner* refiner,
                     const ExecutorOptions& options, ExecutionPlan* out) {
  for (const auto& demonstrated : used)
    if (const registration::LandmarkPair* pair = out->registration.pairFor(demonstrated.name)) {
      const Stopwatch watch;
      locateLandmark(demonstrated, seen.at(pair->seen_index), refiner, options, out);
      out->timings.refinement.push_back(watch.elapsed());
    }
}

// Step 4, first half: absolute targets T(phi_e) * T(theta_f) per step and arm.
void absoluteTargets(const Action& action, ExecutionPlan* out) {
  auto framePose = [&](const std::string& frame) -> Pose {
    for (const auto& l : out->located)
      if (l.name == frame) return l.pose;
    return Pose::Identity();  // the base, or an unmatched landmark of a partial plan
  };
  for (const auto& step : action.steps) {
    std::array<Pose, 2> targets;
    for (Arm arm : kArms) targets[idx(arm)] = framePose(step.arm(arm).frame) * step.arm(arm).pose;
    out->targets.push_back(targets);
  }
}

#if PBD_WITH_COLLISION
void appendPose(const Pose& p, std::vector<double>* out) {
  const Eigen::Matrix4d m = p.matrix();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) out->push_back(m(r, c));
}

// The seen object an arm holds at each step (see the header): "" when its gripper is
// open at both ends of the motion to the step. `matched` maps an action landmark name
// to the seen landmark registered to it.
std::vector<std::string> heldObjects(const Action& action, Arm arm, const std::vector<Landmark>& seen,
                                     const std::map<std::string, std::string>& matched,
                                     const std::vector<std::array<Pose, 2>>& targets, GripperState initial) {
  std::vector<std::string> held(action.steps.size());
  auto nearestSeen = [&](const Eigen::Vector3d& p) {
    std::string best;
    double best_d = std::numeric_limits<double>::infinity();
    for (const auto& l : seen) {
      if (l.type != LandmarkType::kObject) continue;
      // Distance from p to the box (0 inside), in the box frame.
      const Eigen::Vector3d local = l.pose.inverse(Eigen::Isometry) * p;
      const Eigen::Vector3d out = (local.cwiseAbs() - 0.5 * l.dimensions).cwiseMax(0.0);
      const double d = out.norm();
      // Within 5 cm of the box: the wrist frame sits a finger length from the grasp.
      if (d < best_d && d <= 0.05) best_d = d, best = l.name;
    }
    return best;
  };
  GripperState before = initial;
  std::string holding;
  for (std::size_t k = 0; k < action.steps.size(); ++k) {
    const ArmState& state = action.steps[k].arm(arm);
    if (before == GripperState::kOpen && state.gripper == GripperState::kClosed) {
      auto m = matched.find(state.frame);
      holding = m != matched.end() ? m->second : nearestSeen(targets[k][idx(arm)].translation());
    } else if (before == GripperState::kClosed && holding.empty()) {
      holding = nearestSeen(targets[k][idx(arm)].translation());  // closed from the start
    }
    if (before == GripperState::kClosed || state.gripper == GripperState::kClosed) held[k] = holding;
    if (state.gripper == GripperState::kOpen) holding.clear();
    before = state.gripper;
  }
  return held;
}
#endif

// What collision-aware IK checks against: the world's obstacles and every seen object
// as its box, one checker per arm, and the object each arm holds per step. Empty (and
// unused) when IK is not collision-aware.
struct CollisionScene {
#if PBD_WITH_COLLISION
  std::unique_ptr<planning::CollisionWorld> world;
  std::array<std::unique_ptr<planning::ArmCollisionChecker>, 2> checkers;
  std::array<std::vector<std::string>, 2> held;  // per arm, per step
  // Per arm, per step: what the step may touch, seen names (held object, intended contacts).
  std::array<std::vector<std::vector<std::string>>, 2> allowed;
  // What a solution depends on besides its target (the IK cache key's signature).
  std::vector<double> values;
#endif
};

#if PBD_WITH_COLLISION
// The joints of an arm chain at q, by name (for CollisionWorld::setJointPositions).
std::map<std::string, double> armJoints(const ArmKinematics& arm, const Eigen::VectorXd& q) {
  std::map<std::string, double> joints;
  const auto& names = arm.chain->jointNames();
  for (std::size_t j = 0; j < names.size() && static_cast<Eigen::Index>(j) < q.size(); ++j)
    joints[names[j]] = q[static_cast<Eigen::Index>(j)];
  return joints;
}

// The start is where the robot stands: what each arm is within the margin of there (an
// elbow resting near the table edge, docs/safety.md) needs only the clearance it has
// there, for the whole action; anything nearer or new keeps the margin.
Status keepStartContacts(const std::array<Eigen::VectorXd, 2>& start, const std::array<ArmKinematics, 2>& arms,
                         CollisionScene* scene) {
  for (Arm arm : kArms)
    if (Status s = scene->world->setJointPositions(armJoints(arms[idx(arm)], start[idx(arm)])); !s)
      return Status::Error("collision scene: " + s.message());
  for (Arm arm : kArms) {
    planning::ArmCollisionChecker& checker = *scene->checkers[idx(arm)];
    std::vector<planning::StartContact> kept = checker.marginContacts(start[idx(arm)]);
    // A cached IK solution holds only for the same kept pairs (the IK cache key).
    for (const auto& c : kept) scene->values.push_back(c.distance + static_cast<double>(std::hash<std::string>{}(c.arm_link + c.other) % 1000));
    checker.setKeptContacts(std::move(kept));
  }
  return Status::Ok();
}
#endif

#if PBD_WITH_COLLISION
// Marks a name in an allowed list as the hand's only (allowContacts), like the table.
const std::string kHandOnly = "hand only: ";

// The seen objects `name` stands on now: a box whose top is within `within` of its bottom
// and whose footprint holds its centre (the snack box put on the plate by one repetition
// and grasped from it by the next: a grasp low on it brings the fingertips to the plate as
// to the table at the demonstration).
std::vector<std::string> supportsOf(const std::string& name, const std::vector<Landmark>& seen, double within) {
  std::vector<std::string> out;
  const auto object = std::find_if(seen.begin(), seen.end(), [&](const Landmark& l) { return l.name == name; });
  if (object == seen.end()) return out;
  const double bottom = verticalExtent(*object).bottom;
  for (const auto& l : seen) {
    if (l.type != LandmarkType::kObject || l.name == name) continue;
    const Eigen::Vector3d local = l.pose.inverse(Eigen::Isometry) * object->pose.translation();
    const bool over = std::abs(local.x()) <= 0.5 * l.dimensions.x() && std::abs(local.y()) <= 0.5 * l.dimensions.y();
    if (over && std::abs(verticalExtent(l).top - bottom) <= within) out.push_back(l.name);
  }
  return out;
}
#endif

Status buildCollisionScene(const Action& action, const std::vector<Landmark>& seen,
                           const std::array<Eigen::VectorXd, 2>& start,
                           const std::array<ArmKinematics, 2>& arms, const ExecutorOptions& options,
                           const PlanningContext& context, const ExecutionPlan& out, CollisionScene* scene,
                           ExecutionFailure* failure) {
#if PBD_WITH_COLLISION
  if (!options.collision_aware) return Status::Ok();
  const ExecutionFailure bad_scene = ExecutionFailure::kCollisionScene;
  const ExecutionWorld& w = *context.world;
  planning::CollisionOptions co;
  co.margin = options.collision_margin;
  co.arm_margin = std::min(options.collision_arm_margin, options.collision_margin);
  scene->world = std::make_unique<planning::CollisionWorld>(*w.robot, co);
  if (Status s = scene->world->setJointPositions(w.joint_positions); !s)
    return refuse(bad_scene, "collision scene: " + s.message(), failure);
  if (!w.robot->findLink(w.base_frame))
    return refuse(bad_scene, "collision scene: the robot model has no link '" + w.base_frame + "'", failure);
  const Pose root_base = scene->world->linkPose(w.base_frame);
  for (const auto& [joint, q] : w.joint_positions) scene->values.push_back(q);
  for (const auto& o : w.obstacles) {
    if (Status s = scene->world->addBox("obstacle " + o.name, root_base * o.pose, o.size); !s)
      return refuse(bad_scene, "collision scene: obstacle '" + o.name + "': " + s.message(), failure);
    appendPose(o.pose, &scene->values);
    for (int i = 0; i < 3; ++i) scene->values.push_back(o.size[i]);
  }
  for (const auto& l : seen) {
    if (l.type != LandmarkType::kObject) continue;
    if (Status s = scene->world->addBox(l.name, root_base * l.pose, l.dimensions); !s)
      return refuse(bad_scene, "collision scene: landmark '" + l.name + "': " + s.message(), failure);
    appendPose(l.pose, &scene->values);
    for (int i = 0; i < 3; ++i) scene->values.push_back(l.dimensions[i]);
  }
  scene->values.push_back(options.collision_margin);
  scene->values.push_back(co.arm_margin);
  std::map<std::string, std::string> matched;  // action landmark -> seen landmark
  for (const auto& p : out.registration.pairs) matched[p.action_name] = p.seen_name;
  const bool has_table = std::any_of(w.obstacles.begin(), w.obstacles.end(),
                                     [](const ObstacleBox& o) { return o.name == kTableContact; });
  for (Arm arm : kArms) {
    scene->checkers[idx(arm)] = std::make_unique<planning::ArmCollisionChecker>(*scene->world, *arms[idx(arm)].chain);
    std::vector<std::string> other_links;
    for (const auto& shape : arms[idx(arm == Arm::kRight ? Arm::kLeft : Arm::kRight)].chain->attachedShapes())
      other_links.push_back(shape.link);
    scene->checkers[idx(arm)]->setOtherArmLinks(other_links);
    // The gripper is taken to start open unless the first step's arm state says it
    // already holds something (closed before and at step 1).
    scene->held[idx(arm)] = heldObjects(action, arm, seen, matched, out.targets, action.steps.front().arm(arm).gripper);
    for (std::size_t k = 0; k < action.steps.size(); ++k) {
      std::vector<std::string> allowed;
      if (!scene->held[idx(arm)][k].empty()) allowed.push_back(scene->held[idx(arm)][k]);
      const std::vector<std::string>& intended = out.contacts[k][idx(arm)];
      const bool table = std::find(intended.begin(), intended.end(), kTableContact) != intended.end();
      for (const auto& name : intended) {
        if (name == kTableContact) {
          if (has_table) allowed.push_back(std::string("obstacle ") + kTableContact);
        } else if (auto m = matched.find(name); m != matched.end()) {
          allowed.push_back(m->second);
          // The table the object stood on at the demonstration may be another object now.
          if (table)
            for (const std::string& under : supportsOf(m->second, seen, options.contacts.contact_distance))
              allowed.push_back(kHandOnly + under);
        }
      }
      std::sort(allowed.begin(), allowed.end());
      allowed.erase(std::unique(allowed.begin(), allowed.end()), allowed.end());
      scene->allowed[idx(arm)].push_back(std::move(allowed));
    }
  }
  if (Status s = keepStartContacts(start, arms, scene); !s) return refuse(bad_scene, s.message(), failure);
#else
  (void)start, (void)action, (void)seen, (void)arms, (void)options, (void)context, (void)out, (void)scene, (void)failure;
#endif
  return Status::Ok();
}

#if PBD_WITH_COLLISION
// What a step or move may touch, given to a checker: the table, and what the grasped
// object stands on now (kHandOnly), by the hand only (a grasp low on an object standing
// on it, or a push, brings the fingertips to the table top, never the forearm or the
// elbow), every other allowed name by the whole arm.
void allowContacts(planning::ArmCollisionChecker& checker, const std::vector<std::string>& allowed) {
  const std::string table = std::string("obstacle ") + kTableContact;
  std::vector<std::string> whole_arm, hand;
  for (const auto& name : allowed) {
    if (name == table) hand.push_back(name);
    else if (name.rfind(kHandOnly, 0) == 0) hand.push_back(name.substr(kHandOnly.size()));
    else whole_arm.push_back(name);
  }
  checker.setIgnoredObjects(whole_arm);
  checker.setHandOnlyObjects(hand);
}
#endif

// One step and arm of step 4: its target in the chain frame, the IK call (collision-free
// when the scene is), and the cache key's scene signature.
struct ArmQuery {
  Pose in_chain = Pose::Identity();
  std::uint64_t signature = 0;
  std::string held;  // the seen object ignored as held ("" none)
  std::function<planning::IkResult(const Eigen::VectorXd&)> solve;
  // The same solve for another target (relaxed IK's exact solve), and the constraint
  // relaxed IK keeps inside its optimization (the collision checker; null without one).
  std::function<planning::IkResult(const Pose&, const Eigen::VectorXd&)> solve_at;
  planning::IkConstraint* constraint = nullptr;
};

// Prepares `arm`'s query for step k. With a collision scene, the other arm is placed
// where it is during this step: the right arm is solved first, so it sees the left one
// at its previous keyframe; the left sees the right at k.
Status prepareQuery(std::size_t k, Arm arm, const std::array<Eigen::VectorXd, 2>& seed,
                    const std::array<ArmKinematics, 2>& arms, const ExecutorOptions& options, const ExecutionPlan& out,
                    planning::IkSolver& solver, CollisionScene& scene, ArmQuery* query, ExecutionFailure* failure) {
  query->in_chain = arms[idx(arm)].chain_base.inverse(Eigen::Isometry) * out.targets[k][idx(arm)];
  query->solve = [&solver, target = query->in_chain](const Eigen::VectorXd& s) { return solver.solve(target, s); };
  query->solve_at = [&solver](const Pose& target, const Eigen::VectorXd& s) { return solver.solve(target, s); };
#if PBD_WITH_COLLISION
  if (options.collision_aware) {
    const Arm other = arm == Arm::kRight ? Arm::kLeft : Arm::kRight;
    std::map<std::string, double> joints;
    const auto& names = arms[idx(other)].chain->jointNames();
    for (std::size_t j = 0; j < names.size(); ++j) joints[names[j]] = seed[idx(other)][static_cast<Eigen::Index>(j)];
    if (Status s = scene.world->setJointPositions(joints); !s)
      return refuse(ExecutionFailure::kCollisionScene, "collision scene: " + s.message(), failure);
    query->held = scene.held[idx(arm)][k];
    planning::ArmCollisionChecker& checker = *scene.checkers[idx(arm)];
    const std::vector<std::string>& allowed = scene.allowed[idx(arm)][k];
    allowContacts(checker, allowed);
    std::vector<double> v = scene.values;
    for (int j = 0; j < seed[idx(other)].size(); ++j) v.push_back(seed[idx(other)][j]);
    std::string allowed_text;
    for (const auto& a : allowed) allowed_text += a + '\n';
    query->signature = roundedSignature(v) ^ std::hash<std::string>{}(allowed_text);
    query->solve = [&solver, &checker, target = query->in_chain](const Eigen::VectorXd& s) {
      return planning::solveCollisionFree(solver, checker, target, s);
    };
    query->solve_at = [&solver, &checker](const Pose& target, const Eigen::VectorXd& s) {
      return planning::solveCollisionFree(solver, checker, target, s);
    };
    query->constraint = &checker;
  }
#else
  (void)seed, (void)options, (void)scene, (void)failure;
#endif
  return Status::Ok();
}

// Solves a query from the seed, then, when that fails, from the joints recorded at
// demonstration (a second seed worth one more try).
planning::IkResult solveFromSeeds(const ArmQuery& query, const Eigen::VectorXd& seed, const ArmState& state) {
  planning::IkResult r = query.solve(seed);
  if (!r.success && state.joints.size() == static_cast<std::size_t>(seed.size())) {
    planning::IkResult again = query.solve(toVector(state.joints));
    if (again.success) r = std::move(again);
  }
  return r;
}

// Whether a step and arm is solved by relaxed IK (relaxed relativity on, some dimension free).
bool isRelaxed(const ArmState& state, const ExecutorOptions& options) {
  return options.relax_free_dimensions && !state.free.none();
}

// The reference frame of `frame` now, as located (the base, or an unmatched landmark of
// a partial plan: identity, as absoluteTargets takes it).
Pose locatedFrame(const ExecutionPlan& out, const std::string& frame) {
  for (const auto& l : out.located)
    if (l.name == frame) return l.pose;
  return Pose::Identity();
}

// Relaxed relativity: the free coordinates chosen by relaxed IK from the seed, then from
// the demonstration joints. `chosen` receives the target it solved, in the chain frame.
planning::IkResult solveRelaxedFromSeeds(const ArmQuery& query, const planning::IkSolver& solver,
                                         const planning::RelaxedTarget& target, const Eigen::VectorXd& seed,
                                         const ArmState& state, const ExecutorOptions& options,
                                         planning::RelaxedIkResult* chosen) {
  *chosen = planning::solveRelaxed(solver, target, seed, query.solve_at, query.constraint, options.relaxed_ik);
  if (!chosen->ik.success && state.joints.size() == static_cast<std::size_t>(seed.size())) {
    planning::RelaxedIkResult again = planning::solveRelaxed(solver, target, toVector(state.joints), query.solve_at,
                                                             query.constraint, options.relaxed_ik);
    if (again.ik.success) *chosen = std::move(again);
  }
  return chosen->ik;
}

// What the free coordinates stay nearest (ExecutorOptions::relaxed_preference), in the
// step's frame: the demonstrated motion from step k-1 applied where step k-1 is now.
std::optional<Pose> preferredPose(const Action& action, std::size_t k, Arm arm, const ExecutorOptions& options,
                                  const Pose& frame_in_chain, const ArmKinematics& kinematics,
                                  const ExecutionPlan& out) {
  if (options.relaxed_preference != ExecutorOptions::RelaxedPreference::kDemonstratedMotion || k == 0)
    return std::nullopt;
  const std::optional<Pose> before = absolutePose(action, action.steps[k - 1].arm(arm));
  const std::optional<Pose> now = absolutePose(action, action.steps[k].arm(arm));
  if (!before || !now) return std::nullopt;
  const Pose motion = before->inverse(Eigen::Isometry) * *now;
  const Pose previous_in_chain = kinematics.chain_base.inverse(Eigen::Isometry) * out.targets[k - 1][idx(arm)];
  return Pose(frame_in_chain.inverse(Eigen::Isometry) * previous_in_chain * motion);
}

// The relaxed step's record in the plan: its target is the pose the arm reaches (the
// forward kinematics of the solution, also right for a cached one), and how far its free
// coordinates moved from the demonstrated ones.
void recordRelaxed(std::size_t k, Arm arm, const ArmKinematics& kinematics, const Eigen::VectorXd& q,
                   const Pose& frame_in_chain, const Pose& demonstrated, ExecutionPlan* out) {
  planning::ChainData data(*kinematics.chain);
  planning::forwardKinematics(*kinematics.chain, data, q);
  out->targets[k][idx(arm)] = kinematics.chain_base * data.tip;
  const PoseCoordinates now = poseCoordinates(frame_in_chain.inverse(Eigen::Isometry) * data.tip);
  const PoseCoordinates demo = poseCoordinates(demonstrated);
  const Eigen::Vector3d dp(now[0] - demo[0], now[1] - demo[1], now[2] - demo[2]);
  double turn = 0.0;
  for (std::size_t i = 3; i < 6; ++i) turn = std::max(turn, std::abs(std::remainder(now[i] - demo[i], 2.0 * M_PI)));
  out->relaxed[k][idx(arm)] = true;
  out->relaxed_shift_m[k][idx(arm)] = dp.norm();
  out->relaxed_turn_rad[k][idx(arm)] = turn;
}

// Step 4, second half: IK per step and arm, seeded by the arm's previous solution (the
// first step by its start configuration), through the IK cache when one is given. A
// partial plan notes an unreachable step and arm and goes on, seeding the arm's later
// steps with its last solution.
Status solveSteps(const Action& action, const std::array<Eigen::VectorXd, 2>& start,
                  const std::array<ArmKinematics, 2>& arms, const ExecutorOptions& options,
                  const PlanningContext& context, const std::map<std::string, std::string>& not_found,
                  CollisionScene& scene, ExecutionPlan* out, ExecutionFailure* failure) {
  std::array<std::unique_ptr<planning::IkSolver>, 2> solvers;
  planning::IkOptions ik = options.ik;
  if (options.collision_aware)
    ik.solutions_to_compare = std::max(ik.solutions_to_compare, options.collision_solutions_to_compare);
  for (Arm arm : kArms) solvers[idx(arm)] = std::make_unique<planning::IkSolver>(*arms[idx(arm)].chain, ik);
  std::array<Eigen::VectorXd, 2> seed = start;
  out->relaxed.assign(action.steps.size(), {false, false});
  out->relaxed_shift_m.assign(action.steps.size(), {0.0, 0.0});
  out->relaxed_turn_rad.assign(action.steps.size(), {0.0, 0.0});
  for (std::size_t k = 0; k < action.steps.size(); ++k) {
    std::array<Eigen::VectorXd, 2> configuration;
    std::array<planning::IkResult, 2> results;
    std::array<bool, 2> from_cache = {false, false};
    std::array<std::string, 2> held_now;
    std::array<std::string, 2> unreachable;
    std::array<StageTime, 2> times;
    for (Arm arm : kArms) {
      const Stopwatch watch;
      // Every way out of this arm's iteration records its time.
      struct Record {
        const Stopwatch& watch;
        StageTime& time;
        ~Record() { time = watch.elapsed(); }
      } record{watch, times[idx(arm)]};
      const ArmState& state = action.steps[k].arm(arm);
      if (auto missing = not_found.find(state.frame); missing != not_found.end()) {
        unreachable[idx(arm)] = missing->second;  // no target: the configuration stays empty
        continue;
      }
      ArmQuery query;
      if (Status s = prepareQuery(k, arm, seed, arms, options, *out, *solvers[idx(arm)], scene, &query, failure); !s)
        return s;
      held_now[idx(arm)] = query.held;
      const bool relaxed = isRelaxed(state, options);
      const Pose frame_in_chain =
          arms[idx(arm)].chain_base.inverse(Eigen::Isometry) * locatedFrame(*out, state.frame);
      // A relaxed solution is not the fixed one: the free set is part of the key.
      if (relaxed) query.signature ^= 0x9e3779b97f4a7c15ULL * (1u + state.free.bits);
      const IkCacheKey key{action.name, k, arm, query.in_chain, query.signature};
      planning::IkResult r;
      std::optional<planning::IkResult> cached = context.cache ? context.cache->find(key) : std::nullopt;
      if (cached) {
        r = std::move(*cached);
        from_cache[idx(arm)] = true;
        ++out->timings.ik_cached;
      } else {
        if (relaxed) {
          planning::RelaxedIkResult chosen;
          planning::RelaxedTarget target{frame_in_chain, state.pose, state.free, std::nullopt};
          target.preferred = preferredPose(action, k, arm, options, frame_in_chain, arms[idx(arm)], *out);
          r = solveRelaxedFromSeeds(query, *solvers[idx(arm)], target, seed[idx(arm)], state, options, &chosen);
        } else {
          r = solveFromSeeds(query, seed[idx(arm)], state);
        }
        ++out->timings.ik_solved;
        if (!r.success) {
          const std::string why = "no IK solution (" + std::string(planning::toString(r.reason)) +
                                  (r.message.empty() ? "" : ": " + r.message) + ")";
          if (!context.partial) return refuse(fromIk(r.reason), where(k, arm) + ": " + why, failure);
          unreachable[idx(arm)] = why;  // the seed stays the last solution
          results[idx(arm)] = std::move(r);
          continue;
        }
        if (context.cache) context.cache->store(key, r);
      }
      if (relaxed) recordRelaxed(k, arm, arms[idx(arm)], r.q, frame_in_chain, state.pose, out);
      configuration[idx(arm)] = r.q;
      seed[idx(arm)] = r.q;
      results[idx(arm)] = std::move(r);
    }
    out->configurations.push_back(configuration);
    out->ik.push_back(std::move(results));
    out->ik_from_cache.push_back(from_cache);
    out->held_objects.push_back(held_now);
    out->unreachable.push_back(unreachable);
    out->timings.ik.push_back(times);
  }
  return Status::Ok();
}

// Per joint of an arm chain: whether it wraps.
std::vector<bool> continuousJoints(const planning::ChainModel& chain) {
  std::vector<bool> c;
  for (int j = 0; j < chain.numJoints(); ++j) c.push_back(chain.isContinuous(j));
  return c;
}

// What a recorded path's failure says and its cause, for a refusal or a partial plan.
std::string describeMotionFailure(const execution_detail::MotionIkResult& r, std::size_t points,
                                  ExecutionFailure* cause) {
  const std::string at = "recorded motion, point " + std::to_string(r.failed + 1) + " of " + std::to_string(points);
  if (r.outcome == execution_detail::MotionIkResult::Outcome::kDiscontinuous) {
    *cause = ExecutionFailure::kMotionDiscontinuous;
    return at + ": the IK solution jumps " + std::to_string(r.jump) +
           " rad from the point before (another configuration of the arm)";
  }
  *cause = fromIk(r.ik.reason);
  return at + ": no IK solution (" + std::string(planning::toString(r.ik.reason)) +
         (r.ik.message.empty() ? "" : ": " + r.ik.message) + ")";
}

// Step 4 for recorded motions (ExecutorOptions::follow_recorded_motions): per step and arm
// with a motion, IK along its path from the arm's previous configuration; the step's
// configuration becomes the path's last, so the arm arrives as it followed the path.
Status solveMotions(const Action& action, const std::array<Eigen::VectorXd, 2>& start,
                    const std::array<ArmKinematics, 2>& arms, const ExecutorOptions& options,
                    const PlanningContext& context, CollisionScene& scene, ExecutionPlan* out,
                    ExecutionFailure* failure) {
  out->motion_configurations.assign(action.steps.size(), {});
  if (!options.follow_recorded_motions) return Status::Ok();
  for (std::size_t k = 0; k < action.steps.size(); ++k) {
    for (Arm arm : kArms) {
      const ArmState& state = action.steps[k].arm(arm);
      if (state.motion.empty() || !out->unreachable[k][idx(arm)].empty()) continue;
      const Arm other = arm == Arm::kRight ? Arm::kLeft : Arm::kRight;
      const Eigen::VectorXd& previous = k == 0 ? start[idx(arm)] : out->configurations[k - 1][idx(arm)];
      std::array<Eigen::VectorXd, 2> seeds;
      seeds[idx(arm)] = previous.size() > 0 ? previous : start[idx(arm)];
      const Eigen::VectorXd& other_now = out->configurations[k][idx(other)];
      seeds[idx(other)] = other_now.size() > 0 ? other_now : start[idx(other)];
      planning::IkSolver solver(*arms[idx(arm)].chain, options.ik);
      ArmQuery query;
      if (Status s = prepareQuery(k, arm, seeds, arms, options, *out, solver, scene, &query, failure); !s) return s;
      const Pose frame_in_chain = arms[idx(arm)].chain_base.inverse(Eigen::Isometry) * locatedFrame(*out, state.frame);
      std::vector<Pose> targets;
      for (const Pose& p : motionPathInFrame(state)) targets.push_back(frame_in_chain * p);
      const auto r = execution_detail::solveMotionPath(targets, seeds[idx(arm)], query.solve_at,
                                                       continuousJoints(*arms[idx(arm)].chain),
                                                       options.motion_max_joint_step);
      if (r.outcome != execution_detail::MotionIkResult::Outcome::kSolved) {
        ExecutionFailure cause = ExecutionFailure::kNone;
        const std::string why = describeMotionFailure(r, targets.size(), &cause);
        if (!context.partial) return refuse(cause, where(k, arm) + ": " + why, failure);
        out->unreachable[k][idx(arm)] = why;
        continue;
      }
      out->configurations[k][idx(arm)] = r.configurations.back();
      out->ik[k][idx(arm)].q = r.configurations.back();
      out->motion_configurations[k][idx(arm)].assign(r.configurations.begin(), r.configurations.end() - 1);
    }
  }
  return Status::Ok();
}

// The vias of the move into each step (trajectory.h): both arms' recorded-path
// configurations, the shorter path (or the straight move of an arm without one)
// resampled to the longer; empty when no step has a followed motion.
// Indexed by the trajectory's segment: the move into step k is segment stepKeyframe(k) - 1,
// after step k's lifted keyframes (a step that follows a motion has none: liftStep).
std::vector<std::array<std::vector<Eigen::VectorXd>, 2>> motionVias(const std::array<Eigen::VectorXd, 2>& start,
                                                                   const std::array<ArmKinematics, 2>& arms,
                                                                   const ExecutionPlan& out) {
  const int segments = out.configurations.empty() ? 0 : stepKeyframe(out, static_cast<int>(out.configurations.size()) - 1);
  std::vector<std::array<std::vector<Eigen::VectorXd>, 2>> vias(static_cast<std::size_t>(segments));
  bool any = false;
  for (std::size_t k = 0; k < out.configurations.size() && k < out.motion_configurations.size(); ++k) {
    const auto& paths = out.motion_configurations[k];
    const std::size_t count = std::max(paths[0].size(), paths[1].size());
    if (count == 0) continue;
    any = true;
    for (Arm arm : kArms) {
      const Eigen::VectorXd& from = k == 0 ? start[idx(arm)] : out.configurations[k - 1][idx(arm)];
      vias[static_cast<std::size_t>(stepKeyframe(out, static_cast<int>(k)) - 1)][idx(arm)] = execution_detail::resampleConfigurations(
          paths[idx(arm)], count, from, out.configurations[k][idx(arm)], continuousJoints(*arms[idx(arm)].chain));
    }
  }
  if (!any) vias.clear();
  return vias;
}

// Step 5's timing: rest-to-rest segments from the start through every keyframe, both
// arms reaching each keyframe together, within the joint limits.
Status timeKeyframes(const std::array<Eigen::VectorXd, 2>& start, const std::array<ArmKinematics, 2>& arms,
                     const ExecutorOptions& options, ExecutionPlan* out, ExecutionFailure* failure) {
  std::array<std::vector<Eigen::VectorXd>, 2> keyframes;
  std::array<ArmJointLimits, 2> limits;
  for (Arm arm : kArms) {
    const planning::ChainModel& chain = *arms[idx(arm)].chain;
    keyframes[idx(arm)].push_back(start[idx(arm)]);
    for (std::size_t k = 0; k < out->configurations.size(); ++k) {
      if (k < out->lifted.size())
        for (const auto& via : out->lifted[k]) keyframes[idx(arm)].push_back(via[idx(arm)]);
      keyframes[idx(arm)].push_back(out->configurations[k][idx(arm)]);
    }
    ArmJointLimits& l = limits[idx(arm)];
    l.max_velocity = chain.velocityLimits();
    l.max_acceleration = Eigen::VectorXd::Constant(chain.numJoints(), options.max_joint_acceleration);
    for (int j = 0; j < chain.numJoints(); ++j) l.continuous.push_back(chain.isContinuous(j));
  }
  std::string why;
  if (!timeTrajectory(keyframes, motionVias(start, arms, *out), limits, options.timing, &out->trajectory, &why))
    return refuse(ExecutionFailure::kTiming, "trajectory timing: " + why, failure);
  return Status::Ok();
}

#if PBD_WITH_COLLISION
// The checkers of the path check: one per arm, with the other arm's links left out of the
// body (checkTwoArmPath places both arms), and each chain's joint reach.
struct PathCheckers {
  std::array<std::unique_ptr<planning::ArmCollisionChecker>, 2> checkers;
  std::array<Eigen::VectorXd, 2> reach;
};

PathCheckers makePathCheckers(const std::array<Eigen::VectorXd, 2>& start, const std::array<ArmKinematics, 2>& arms,
                              const CollisionScene& scene) {
  PathCheckers p;
  for (Arm arm : kArms) {
    const Arm other = arm == Arm::kRight ? Arm::kLeft : Arm::kRight;
    std::vector<std::string> other_links;
    for (const auto& shape : arms[idx(other)].chain->attachedShapes()) other_links.push_back(shape.link);
    p.checkers[idx(arm)] = std::make_unique<planning::ArmCollisionChecker>(*scene.world, *arms[idx(arm)].chain);
    p.checkers[idx(arm)]->setExcludedLinks(other_links);
    p.reach[idx(arm)] = planning::jointReach(*arms[idx(arm)].chain);
  }
  // The pairs of the start (keepStartContacts), the arms' own pair included.
  for (int a = 0; a < 2; ++a) {
    auto& checker = *p.checkers[static_cast<std::size_t>(a)];
    checker.setKeptContacts(checker.marginContacts(start[static_cast<std::size_t>(a)], a == 0 ? p.checkers[1].get() : nullptr,
                                                   a == 0 ? &start[1] : nullptr));
  }
  return p;
}

// What the move into step k may touch, per arm: what its two end steps allow.
std::array<std::vector<std::string>, 2> allowedOnMove(const CollisionScene& scene, std::size_t k) {
  std::array<std::vector<std::string>, 2> allowed;
  for (Arm arm : kArms) {
    std::vector<std::string>& a = allowed[idx(arm)];
    a = scene.allowed[idx(arm)][k];
    if (k > 0) a.insert(a.end(), scene.allowed[idx(arm)][k - 1].begin(), scene.allowed[idx(arm)][k - 1].end());
    std::sort(a.begin(), a.end());
    a.erase(std::unique(a.begin(), a.end()), a.end());
  }
  return allowed;
}

// Checks the timed move into step k: from the previous step's keyframe through step k's
// lifted keyframes, if any, to step k's, each trajectory segment piece by piece through
// its vias (a recorded path). The first touching sample's fraction is of the whole move
// (each segment counted as an equal share of it).
SegmentCheck checkMove(std::size_t k, const ExecutorOptions& options, const CollisionScene& scene, PathCheckers& p,
                       const ExecutionPlan& plan) {
  SegmentCheck check;
  check.step = static_cast<int>(k);
  check.allowed = allowedOnMove(scene, k);
  for (int a = 0; a < 2; ++a) allowContacts(*p.checkers[static_cast<std::size_t>(a)], check.allowed[static_cast<std::size_t>(a)]);
  const int first = stepKeyframe(plan, static_cast<int>(k) - 1), last = stepKeyframe(plan, static_cast<int>(k));
  planning::PathCheckOptions po;
  po.max_point_step = options.path_step;
  check.outcome = SegmentCheck::Outcome::kClear;
  for (int kf = first; kf < last; ++kf) {
    const auto points = plan.trajectory.segmentWaypoints(kf);
    const std::size_t pieces = points[0].size() - 1;
    for (std::size_t i = 0; i < pieces; ++i) {
      const std::array<Eigen::VectorXd, 2> from = {points[0][i], points[1][i]}, to = {points[0][i + 1], points[1][i + 1]};
      const planning::PathCheckResult r =
          planning::checkTwoArmPath({p.checkers[0].get(), p.checkers[1].get()}, p.reach, from, to, po);
      check.samples += r.samples;
      if (r.clear()) continue;
      check.outcome = SegmentCheck::Outcome::kCollides;
      check.arm = std::max(r.arm, 0);
      check.link = r.pair.arm_link;
      check.obstacle = r.outcome == planning::PathOutcome::kTooLong ? "(too long to check)" : r.pair.other;
      check.fraction = (kf - first + (static_cast<double>(i) + r.s) / static_cast<double>(pieces)) / (last - first);
      return check;
    }
  }
  return check;
}

bool moveClear(std::size_t k, const ExecutorOptions& options, const CollisionScene& scene, PathCheckers& p,
               const ExecutionPlan& plan) {
  return checkMove(k, options, scene, p, plan).outcome == SegmentCheck::Outcome::kClear;
}

// Places the other arm (not `arm`) at configuration q in the scene's world, for the
// keyframe checks of `arm`'s re-plans.
bool placeOtherArm(Arm arm, const Eigen::VectorXd& q, const std::array<ArmKinematics, 2>& arms, CollisionScene& scene) {
  const Arm other = arm == Arm::kRight ? Arm::kLeft : Arm::kRight;
  std::map<std::string, double> joints;
  for (std::size_t j = 0; j < arms[idx(other)].chain->jointNames().size(); ++j)
    joints[arms[idx(other)].chain->jointNames()[j]] = q[static_cast<Eigen::Index>(j)];
  return static_cast<bool>(scene.world->setJointPositions(joints));
}

// One end of a colliding move, for its lifted keyframes: both arms' configurations there.
using ArmPair = std::array<Eigen::VectorXd, 2>;

// The lifted keyframes of one route over the obstacle, `lift` above the ends in `over`
// (each the configurations of both arms at one end of the move): per end, the moving
// arm at its pose there raised by `lift` along the base's z (a collision-free IK
// solution seeded by its configuration there, so rising and descending are short), the
// other arm at its configuration at that end. False when one has no solution.
bool liftedRoute(Arm arm, double lift, const std::vector<ArmPair>& over, const std::array<ArmKinematics, 2>& arms,
                 planning::IkSolver& solver, CollisionScene& scene, std::vector<ArmPair>* route) {
  const Arm other = arm == Arm::kRight ? Arm::kLeft : Arm::kRight;
  const ArmKinematics& k = arms[idx(arm)];
  planning::ChainData data(*k.chain);
  route->clear();
  for (const ArmPair& end : over) {
    planning::forwardKinematics(*k.chain, data, end[idx(arm)]);
    Pose raised = k.chain_base * data.tip;
    raised.translation().z() += lift;
    if (!placeOtherArm(arm, end[idx(other)], arms, scene)) return false;
    const planning::IkResult r = planning::solveCollisionFree(solver, *scene.checkers[idx(arm)],
                                                              k.chain_base.inverse(Eigen::Isometry) * raised, end[idx(arm)]);
    if (!r.success) return false;
    ArmPair via = end;
    via[idx(arm)] = r.q;
    route->push_back(std::move(via));
  }
  return true;
}

// Whether either arm follows a recorded motion into step k: its path fixes the move, so
// neither lifted keyframes nor another IK solution may replace it.
bool followsMotion(const ExecutionPlan& plan, std::size_t k) {
  if (k >= plan.motion_configurations.size()) return false;
  return !plan.motion_configurations[k][0].empty() || !plan.motion_configurations[k][1].empty();
}

// Re-plans a colliding move into step k through lifted keyframes (see the header): for
// each of options.path_lifts, smallest first, the route down onto step k from above its
// target, then the route up from the previous keyframe, across above both, and down.
// Keeps the first whose whole move is clear; returns its lift, else 0 (plan unchanged).
double liftStep(std::size_t k, int arm_index, const std::array<Eigen::VectorXd, 2>& start,
                const std::array<ArmKinematics, 2>& arms, const ExecutorOptions& options, CollisionScene& scene,
                PathCheckers& p, ExecutionPlan* out) {
  const Arm arm = arm_index == 0 ? Arm::kRight : Arm::kLeft;
  if (options.path_lifts.empty() || followsMotion(*out, k)) return 0.0;
  // The lifted keyframes lie on the move: they may touch what the move may.
  allowContacts(*scene.checkers[idx(arm)], allowedOnMove(scene, k)[idx(arm)]);
  planning::IkSolver solver(*arms[idx(arm)].chain, options.ik);
  const ArmPair from = k == 0 ? start : out->configurations[k - 1], to = out->configurations[k];
  const ExecutionPlan before = *out;
  for (double lift : options.path_lifts) {
    for (const std::vector<ArmPair>& over : {std::vector<ArmPair>{to}, std::vector<ArmPair>{from, to}}) {
      std::vector<ArmPair> route;
      if (!liftedRoute(arm, lift, over, arms, solver, scene, &route)) continue;
      out->lifted[k] = std::move(route);
      ExecutionFailure ignored;
      if (timeKeyframes(start, arms, options, out, &ignored) && moveClear(k, options, scene, p, *out)) return lift;
      *out = before;
    }
  }
  return 0.0;
}

// "step 3, right arm: the move to it would bring r_forearm_link into obstacle table (at
// 40% of the move), and neither ...".
std::string describeCollision(const SegmentCheck& c) {
  return where(static_cast<std::size_t>(c.step), c.arm == 0 ? Arm::kRight : Arm::kLeft) + ": the move to it would bring " +
         (c.link.empty() ? std::string("the arm") : c.link) + " into " + c.obstacle + " (at " +
         std::to_string(static_cast<int>(std::lround(100 * c.fraction))) +
         "% of the move), and neither lifted keyframes nor another IK solution cleared it";
}

// Seeds for other IK solutions of one step: the demonstration joints, then seeded
// random configurations within the limits (continuous joints within one turn).
std::vector<Eigen::VectorXd> replanSeeds(const planning::ChainModel& chain, const ArmState& state, int attempts,
                                         std::uint64_t random_seed) {
  std::vector<Eigen::VectorXd> seeds;
  if (attempts > 0 && state.joints.size() == static_cast<std::size_t>(chain.numJoints()))
    seeds.push_back(toVector(state.joints));
  std::mt19937_64 rng(random_seed);
  while (static_cast<int>(seeds.size()) < attempts) {
    Eigen::VectorXd q(chain.numJoints());
    for (int j = 0; j < chain.numJoints(); ++j) {
      const double lo = std::isfinite(chain.lowerLimits()[j]) ? chain.lowerLimits()[j] : -M_PI;
      const double hi = std::isfinite(chain.upperLimits()[j]) ? chain.upperLimits()[j] : M_PI;
      q[j] = std::uniform_real_distribution<double>(lo, hi)(rng);
    }
    seeds.push_back(q);
  }
  return seeds;
}

// Re-plans a colliding move into step k by other IK solutions for that step of the arm
// that touches; keeps one when the moves into and out of step k are both clear (then
// the plan's configuration, IK result and trajectory change). False when none did.
bool replanStep(std::size_t k, int arm_index, const Action& action, const std::array<Eigen::VectorXd, 2>& start,
                const std::array<ArmKinematics, 2>& arms, const ExecutorOptions& options, CollisionScene& scene,
                PathCheckers& p, ExecutionPlan* out) {
  const Arm arm = arm_index == 0 ? Arm::kRight : Arm::kLeft;
  // A step that ends a followed path keeps the path's configuration: another would break it.
  if (followsMotion(*out, k)) return false;
  const planning::ChainModel& chain = *arms[idx(arm)].chain;
  // The other arm where it is at step k, for the step's own (keyframe) check.
  const Arm other = arm == Arm::kRight ? Arm::kLeft : Arm::kRight;
  if (!placeOtherArm(arm, out->configurations[k][idx(other)], arms, scene)) return false;
  planning::ArmCollisionChecker& checker = *scene.checkers[idx(arm)];
  allowContacts(checker, scene.allowed[idx(arm)][k]);
  planning::IkOptions ik = options.ik;
  ik.solutions_to_compare = std::max(ik.solutions_to_compare, options.collision_solutions_to_compare);
  planning::IkSolver solver(chain, ik);
  const Pose target = arms[idx(arm)].chain_base.inverse(Eigen::Isometry) * out->targets[k][idx(arm)];
  const ExecutionPlan before = *out;
  for (const auto& seed : replanSeeds(chain, action.steps[k].arm(arm), options.path_replan_attempts,
                                      options.ik.random_seed + k * 2 + static_cast<std::size_t>(arm_index))) {
    planning::IkResult r = planning::solveCollisionFree(solver, checker, target, seed);
    if (!r.success) continue;
    out->configurations[k][idx(arm)] = r.q;
    out->ik[k][idx(arm)] = r;
    ExecutionFailure ignored;
    if (!timeKeyframes(start, arms, options, out, &ignored)) {
      *out = before;
      continue;
    }
    const bool into = moveClear(k, options, scene, p, *out);
    const bool onward = k + 1 >= action.steps.size() || moveClear(k + 1, options, scene, p, *out);
    if (into && onward) return true;
    *out = before;
  }
  return false;
}
#endif

// Checks the move into every step (ExecutorOptions::check_paths); re-plans a colliding
// one, else refuses it (a partial plan keeps it marked kCollides and goes on).
Status checkPaths(const Action& action, const std::array<Eigen::VectorXd, 2>& start,
                  const std::array<ArmKinematics, 2>& arms, const ExecutorOptions& options,
                  const PlanningContext& context, CollisionScene& scene, ExecutionPlan* out, ExecutionFailure* failure) {
  out->segments.assign(action.steps.size(), SegmentCheck{});
  for (std::size_t k = 0; k < out->segments.size(); ++k) out->segments[k].step = static_cast<int>(k);
  out->lifted.assign(action.steps.size(), {});
#if PBD_WITH_COLLISION
  if (!options.collision_aware || !options.check_paths) return Status::Ok();
  PathCheckers p = makePathCheckers(start, arms, scene);
  for (std::size_t k = 0; k < action.steps.size(); ++k) {
    SegmentCheck check = checkMove(k, options, scene, p, *out);
    if (check.outcome == SegmentCheck::Outcome::kCollides) {
      const SegmentCheck first = check;
      const double lift = liftStep(k, check.arm, start, arms, options, scene, p, out);
      if (lift > 0.0 || replanStep(k, check.arm, action, start, arms, options, scene, p, out)) {
        check = checkMove(k, options, scene, p, *out);
        check.outcome = SegmentCheck::Outcome::kReplanned;
        check.lift = lift;
        check.arm = first.arm, check.link = first.link, check.obstacle = first.obstacle, check.fraction = first.fraction;
      } else if (!context.partial) {
        return refuse(ExecutionFailure::kPathCollision, describeCollision(first), failure);
      }
    }
    out->segments[k] = std::move(check);
  }
#else
  (void)start, (void)arms, (void)context, (void)scene, (void)failure;
#endif
  return Status::Ok();
}

bool hasUnreachableStep(const ExecutionPlan& plan) {
  for (const auto& u : plan.unreachable)
    if (!u[0].empty() || !u[1].empty()) return true;
  return false;
}

}  // namespace

Status planExecution(const Action& action, const std::vector<Landmark>& seen, const std::array<Eigen::VectorXd, 2>& start,
                     const std::array<ArmKinematics, 2>& arms, ObjectRefiner* refiner, const ExecutorOptions& options,
                     ExecutionPlan* plan) {
  return planExecution(action, seen, start, arms, refiner, options, PlanningContext{}, plan);
}

namespace execution_detail {

Status planAsGiven(const Action& action, const std::vector<Landmark>& seen, const std::array<Eigen::VectorXd, 2>& start,
                   const std::array<ArmKinematics, 2>& arms, ObjectRefiner* refiner, const ExecutorOptions& options,
                   const PlanningContext& context, ExecutionPlan* plan, ExecutionFailure* failure) {
  const Stopwatch total;
  if (failure) *failure = ExecutionFailure::kNone;
  if (Status s = checkInput(action, start, arms, options, context, failure); !s) return s;
  ExecutionPlan out;
  std::vector<Landmark> used;
  std::map<std::string, std::string> not_found;
  if (Status s = registerUsedLandmarks(action, seen, options, context, &used, &out, &not_found, failure); !s)
    return s;
  locateLandmarks(used, seen, refiner, options, &out);
  absoluteTargets(action, &out);
  out.contacts = deriveIntendedContacts(action, options.contacts);
  CollisionScene scene;
  if (Status s = buildCollisionScene(action, seen, start, arms, options, context, out, &scene, failure); !s) return s;
  if (Status s = solveSteps(action, start, arms, options, context, not_found, scene, &out, failure); !s) return s;
  if (Status s = solveMotions(action, start, arms, options, context, scene, &out, failure); !s) return s;
  // A partial plan with an unreachable step has nothing to time.
  if (!hasUnreachableStep(out)) {
    const Stopwatch watch;
    if (Status s = timeKeyframes(start, arms, options, &out, failure); !s) return s;
    out.timings.trajectory = watch.elapsed();
    const Stopwatch paths;
    if (Status s = checkPaths(action, start, arms, options, context, scene, &out, failure); !s) return s;
    out.timings.paths = paths.elapsed();
  } else {
    out.segments.assign(action.steps.size(), SegmentCheck{});
    for (std::size_t k = 0; k < out.segments.size(); ++k) out.segments[k].step = static_cast<int>(k);
  }
  out.timings.total = total.elapsed();
  *plan = std::move(out);
  return Status::Ok();
}

}  // namespace execution_detail
}  // namespace pbd
