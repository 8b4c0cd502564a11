#include "mujoco_world/stepper.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "mujoco_world/threads.h"

namespace pbd::sim::mujoco {

void Stepper::setHand(std::size_t a, const Pose& target, GripperState gripper) {
  target_.hands[a] = target;
  gripper_[a] = gripper;
}

double Stepper::fingerTarget(GripperState s) const {
  // Closed: a target 1 cm past the closed position, so a held object is squeezed
  // with the force limit whatever its width (not with gain x remaining travel).
  return s == GripperState::kOpen ? 0.5 * options_.max_opening : -0.01;
}

void Stepper::placeHands() {
  next_trace_ = 0.0;
  for (std::size_t a = 0; a < 2; ++a) {
    const HandIds& h = p_.hands[a];
    for (std::size_t f = 0; f < 2; ++f) {
      p_.d->qpos[h.finger_qpos[f]] = gripper_[a] == GripperState::kOpen ? 0.5 * options_.max_opening : 0.0;
      p_.d->ctrl[h.actuator[f]] = fingerTarget(gripper_[a]);
    }
    finger_goal_[a] = fingerTarget(gripper_[a]);
    p_.setMocap(a, target_.hands[a]);
  }
  for (std::size_t k = 0; k < target_.arm_links.size(); ++k) p_.setArmLinkMocap(k, target_.arm_links[k]);
}

namespace {

// `from` moved a fraction u of the way to `to` (slerp for the rotation).
Pose between(const Pose& from, const Pose& to, double u) {
  Pose pose = Pose::Identity();
  pose.translation() = (1.0 - u) * from.translation() + u * to.translation();
  pose.linear() = Eigen::Quaterniond(from.linear()).slerp(u, Eigen::Quaterniond(to.linear())).toRotationMatrix();
  return pose;
}

}  // namespace

void Stepper::advance(double seconds, const DrivenPoses& from) {
  const int n = std::max(1, static_cast<int>(std::lround(seconds / options_.timestep)));
  for (int s = 1; s <= n; ++s) {
    const double u = static_cast<double>(s) / n;
    for (std::size_t k = 0; k < target_.arm_links.size(); ++k)
      p_.setArmLinkMocap(k, between(from.arm_links[k], target_.arm_links[k], u));
    for (std::size_t a = 0; a < 2; ++a) {
      p_.setMocap(a, between(from.hands[a], target_.hands[a], u));
      const double max_change = options_.finger_speed * options_.timestep;
      for (int act : p_.hands[a].actuator)
        p_.d->ctrl[act] += std::clamp(finger_goal_[a] - p_.d->ctrl[act], -max_change, max_change);
    }
    mj_step(p_.m, p_.d);
    checkStable();
    ++steps_;
    updateThreads(p_, options_.thread_capture);
    if (trace_period_ > 0.0 && p_.d->time >= next_trace_) {
      traceThreads(p_);
      next_trace_ = p_.d->time + trace_period_;
    }
  }
  grasps_.afterSteps(p_, n * options_.timestep, !gripper_settling_);
}

// MuJoCo checks qpos, qvel and qacc in every step (mj_checkPos, mj_checkVel, mj_checkAcc,
// engine_forward.c): on a NaN, an Inf or a value beyond mjMAXVAL it warns, resets mjData to
// the model's initial state (objects back where the model put them, d->time 0) and counts
// the warning in d->warning. Unnoticed, the reset arrangement would be judged as a placement
// ("placed off target"); it becomes an event, once per run of unstable steps, and what the
// hands held is let go (the reset parted them).
void Stepper::checkStable() {
  static const std::pair<int, const char*> kChecks[] = {
      {mjWARN_BADQPOS, "QPOS"}, {mjWARN_BADQVEL, "QVEL"}, {mjWARN_BADQACC, "QACC"}};
  for (const auto& [warning, what] : kChecks) {
    mjWarningStat& w = p_.d->warning[warning];
    if (w.number == 0) continue;
    const int dof = w.lastinfo;
    const char* body = dof >= 0 && dof < p_.m->nv ? mj_id2name(p_.m, mjOBJ_BODY, p_.m->dof_bodyid[dof]) : nullptr;
    w.number = 0;
    grasps_.unstable(std::string("NaN, Inf or huge value in ") + what + " at DOF " + std::to_string(dof) +
                     (body ? std::string(" (body '") + body + "')" : std::string()) + " in physics step " +
                     std::to_string(steps_ + 1) + "; MuJoCo reset the simulation");
  }
}

template <typename Done>
void Stepper::stepUntil(double min_time, double limit, Done done) {
  const DrivenPoses still = target_;
  const double chunk = 0.02;
  for (double t = 0.0; t < limit;) {
    advance(chunk, still);
    t += chunk;
    if (t >= min_time && done()) break;
  }
}

void Stepper::followArms(const DrivenPoses& to) {
  const DrivenPoses from = std::move(target_);
  target_ = to;
  advance(control_period_, from);
}

void Stepper::moveGripper(std::size_t a, GripperState state, std::optional<std::size_t> watch) {
  gripper_[a] = state;
  finger_goal_[a] = fingerTarget(state);
  gripper_settling_ = true;
  stepUntil(0.1, options_.settle_time, [&] {
    for (std::size_t h = 0; h < 2; ++h) {
      for (int dof : p_.hands[h].finger_dof)
        if (std::abs(p_.d->qvel[dof]) > 1e-3) return false;
      for (int act : p_.hands[h].actuator)
        if (p_.d->ctrl[act] != finger_goal_[h]) return false;
    }
    return !watch || p_.rests(*watch);
  });
  gripper_settling_ = false;
}

void Stepper::settleObjects(double limit) {
  stepUntil(0.0, limit, [&] {
    for (std::size_t i = 0; i < p_.objects.size(); ++i)
      if (!p_.rests(i)) return false;
    return true;
  });
}

}  // namespace pbd::sim::mujoco
