#include "benchmark_situations.h"

#include <limits>

#include "pbd/core/option_check.h"
#include "pbd/execution/keyframe_executor.h"
#include "pbd/sim/sim_robot.h"

namespace pbd::apps {

const sim::WorldObject* nearestObject(const sim::World& world, const Eigen::Vector3d& p) {
  const sim::WorldObject* best = nullptr;
  double best_d = std::numeric_limits<double>::infinity();
  for (const auto& o : world.objects) {
    const double d = (o.body.pose.translation() - p).norm();
    if (d < best_d) best_d = d, best = &o;
  }
  return best;
}

namespace {

// Where the hands go in a plan: each step's wrist target and the tool point ahead of it,
// and points every 5 cm on the straight line between consecutive steps (the hand sweeps
// about there), so clutter is not put in the action's way.
std::vector<Eigen::Vector3d> handPath(const ExecutionPlan& plan, double tool_offset) {
  std::vector<Eigen::Vector3d> points;
  for (std::size_t arm = 0; arm < 2; ++arm) {
    Eigen::Vector3d previous = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    for (const auto& step : plan.targets) {
      const Eigen::Vector3d tool = step[arm] * Eigen::Vector3d(tool_offset, 0, 0);
      if (previous.allFinite()) {
        const int n = static_cast<int>((tool - previous).norm() / 0.05);
        for (int k = 1; k <= n; ++k) points.push_back(previous + (tool - previous) * (static_cast<double>(k) / (n + 1)));
      }
      points.push_back(step[arm].translation());
      points.push_back(tool);
      previous = tool;
    }
  }
  return points;
}

}  // namespace

const char* toString(Protocol protocol) { return protocol == Protocol::kWide ? "wide" : "narrow"; }

Status parseProtocol(const std::string& word, Protocol* protocol) {
  if (word == "wide") *protocol = Protocol::kWide;
  else if (word == "narrow") *protocol = Protocol::kNarrow;
  else return Status::Error("protocol '" + word + "': expected 'wide' or 'narrow'");
  return Status::Ok();
}

bool SituationOptions::IsValid(std::string* error) const {
  std::string why;
  if (!clutter.IsValid(&why)) return optionInvalid(error, "clutter: " + why);
  if (max_draws < 1) return optionInvalid(error, "max_draws must be at least 1");
  return true;
}

std::vector<Landmark> trueLandmarks(const Action& action, const sim::World& demo_world, const sim::World& situation) {
  std::vector<Landmark> out;
  for (const Landmark& l : action.landmarks) {
    Landmark now = l;
    if (l.type == LandmarkType::kObject) {
      const sim::WorldObject* then = nearestObject(demo_world, l.pose.translation());
      const sim::WorldObject* moved = then ? situation.find(then->name()) : nullptr;
      if (moved) now.pose = moved->body.pose * then->body.pose.inverse() * l.pose;
      // A round object shows no yaw: the executor keeps the demonstration's
      // (execution/landmark_symmetry.h), so its true landmark does too.
      if (moved && moved->body.yawSymmetry() == 0) now.pose.linear() = l.pose.linear();
    }
    out.push_back(now);
  }
  return out;
}

struct SituationMaker::Impl {
  SituationOptions options;
  ExecutorOptions executor;
  double tool_offset = 0.18;
  std::unique_ptr<sim::SimRobot> robot;
  std::array<ArmKinematics, 2> arms;
  std::array<Eigen::VectorXd, 2> start;
};

SituationMaker::SituationMaker() : impl_(std::make_unique<Impl>()) {}
SituationMaker::~SituationMaker() = default;

Status SituationMaker::create(const SimRigOptions& rig, const SituationOptions& options,
                              std::unique_ptr<SituationMaker>* out) {
  std::string why;
  if (!options.IsValid(&why)) return Status::Error("situation options: " + why);
  std::unique_ptr<SituationMaker> m(new SituationMaker());
  m->impl_->options = options;
  // Reach alone decides a draw, whatever the rig's collision checking: the draws are planned
  // without a collision scene (none exists before the situation does), so a checked rig
  // would be refused for that on every draw and keep the first, and checked and unchecked
  // runs of one seed would draw different situations.
  m->impl_->executor = rig.executor;
  m->impl_->executor.collision_aware = false;
  m->impl_->tool_offset = rig.world.tool_offset;
  if (Status s = sim::SimRobot::create(rig.robot, &m->impl_->robot); !s) return s;
  for (Arm arm : kArms) {
    const auto a = static_cast<std::size_t>(arm);
    m->impl_->arms[a] = {&m->impl_->robot->armChain(arm), m->impl_->robot->torsoPose()};
    const auto q = m->impl_->robot->armJointPositions(arm);
    m->impl_->start[a] = Eigen::Map<const Eigen::VectorXd>(q.data(), static_cast<Eigen::Index>(q.size()));
  }
  *out = std::move(m);
  return Status::Ok();
}

Status SituationMaker::make(const sim::World& nominal, const Action& action, std::uint64_t seed, Situation* out) const {
  const Impl& d = *impl_;
  const sim::World ranges = d.options.protocol == Protocol::kWide ? sim::useWideVariation(nominal) : nominal;
  Situation s;
  for (int draw = 0; draw < d.options.max_draws; ++draw) {
    const std::uint64_t variation_seed = draw == 0 ? seed : seed * 1000u + static_cast<std::uint64_t>(draw);
    sim::World varied;
    if (Status st = sim::varyWorld(ranges, variation_seed, &varied); !st) return st;
    ExecutionPlan plan;
    ExecutionFailure failure = ExecutionFailure::kNone;
    const Status planned = planExecution(action, trueLandmarks(action, nominal, varied), d.start, d.arms, nullptr,
                                         d.executor, PlanningContext{}, &plan, &failure);
    if (!planned && isIkFailure(failure)) {
      ++s.unreachable_draws;
      s.last_unreachable = "variation seed " + std::to_string(variation_seed) + ": " + planned.message();
      continue;
    }
    s.variation_seed = variation_seed;
    if (Status st = sim::addClutter(d.options.clutter, handPath(plan, d.tool_offset), variation_seed, &varied,
                                    &s.clutter);
        !st)
      return st;
    s.world = std::move(varied);
    *out = std::move(s);
    return Status::Ok();
  }
  return Status::Error("scene '" + nominal.name + "', situation seed " + std::to_string(seed) + ": none of " +
                       std::to_string(d.options.max_draws) + " draws is reachable by the action (last: " +
                       s.last_unreachable + ")");
}

}  // namespace pbd::apps
