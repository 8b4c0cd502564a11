// The grasp bookkeeping: which object each hand holds, and the events (WorldEvent,
// world_simulation.h) the contacts say: grasped, grasp missed, released, dropped, pushed,
// and MuJoCo's resets (physics unstable). It reads the physics, never changes it.
// Internal to pbd::sim.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "mujoco_world/physics.h"
#include "pbd/sim/world_simulation.h"

namespace pbd::sim::mujoco {

class Grasps {
 public:
  // A held object no finger of its hand touched for more than `drop_time` s is dropped.
  explicit Grasps(double drop_time) : drop_time_(drop_time) {}

  // The name of the object hand `a` holds.
  std::optional<std::string> held(std::size_t a) const;
  // Whether a hand holds `object` (an index of p.world.objects).
  bool isHeld(const Physics& p, std::size_t object) const;
  // The events in order since the last clear().
  const std::vector<WorldEvent>& events() const { return events_; }

  // Nothing held, no events (a new model).
  void clear();
  // After `arm`'s fingers closed and settled. A hand already holding keeps its object (no
  // event); else kGrasped when both fingers touch the same object and no hand holds it,
  // kGraspMissed otherwise.
  void closed(const Physics& p, Arm arm);
  // At `arm`'s opening, before the fingers move: the index of the object it held, no
  // longer held (no event yet: released() says where it came to rest).
  std::optional<std::size_t> letGo(const Physics& p, Arm arm);
  // After the opening settled: kReleased for `object`, its detail what it rests on
  // (Physics::restingOn).
  void released(const Physics& p, Arm arm, std::size_t object);
  // After `dt` s of physics: drops (see the constructor; kDropped) and, when `pushes`,
  // each hand part or arm link touching an object no hand holds that moves faster than
  // 1 cm/s: kPushed (an arm link's detail names the link), one event per run of pushes
  // on the same object by the same hand or link.
  void afterSteps(const Physics& p, double dt, bool pushes);
  // Arm link `link` of `arm` reached into the table (shapesIntoTable): kArmInTable, one
  // event per run of such samples of the same link.
  void armInTable(Arm arm, const std::string& link);
  // MuJoCo reset the simulation: every hand lets go, and one kPhysicsUnstable event with
  // `detail` per run of unstable steps.
  void unstable(const std::string& detail);

 private:
  struct Held {
    std::string object;
    double untouched = 0.0;  // s without a finger contact
  };
  double drop_time_;
  std::array<std::optional<Held>, 2> held_;
  std::vector<WorldEvent> events_;
};

}  // namespace pbd::sim::mujoco
