#include "mujoco_world/grasps.h"

#include <algorithm>

#include "mujoco_world/model.h"

namespace pbd::sim::mujoco {
std::optional<std::string> Grasps::held(std::size_t a) const {
  if (!held_[a]) return std::nullopt;
  return held_[a]->object;
}

bool Grasps::isHeld(const Physics& p, std::size_t object) const {
  for (const auto& h : held_)
    if (h && h->object == p.world.objects[object].name()) return true;
  return false;
}

void Grasps::clear() {
  held_ = {};
  events_.clear();
}

void Grasps::closed(const Physics& p, Arm arm) {
  const std::size_t a = static_cast<std::size_t>(arm);
  if (held_[a]) return;
  const auto touching = p.fingerContacts(a);
  std::optional<std::size_t> both;
  for (std::size_t o : touching[kLeftFinger])
    if (std::find(touching[kRightFinger].begin(), touching[kRightFinger].end(), o) != touching[kRightFinger].end())
      both = o;
  if (both && !isHeld(p, *both)) {
    held_[a] = Held{p.world.objects[*both].name(), 0.0};
    events_.push_back({WorldEvent::Kind::kGrasped, arm, p.world.objects[*both].name(), ""});
  } else {
    events_.push_back({WorldEvent::Kind::kGraspMissed, arm, "", ""});
  }
}

std::optional<std::size_t> Grasps::letGo(const Physics& p, Arm arm) {
  auto& h = held_[static_cast<std::size_t>(arm)];
  if (!h) return std::nullopt;
  const std::size_t object = objectIndex(p.world, h->object);
  h.reset();
  return object;
}

void Grasps::released(const Physics& p, Arm arm, std::size_t object) {
  events_.push_back({WorldEvent::Kind::kReleased, arm, p.world.objects[object].name(), p.restingOn(object)});
}

void Grasps::afterSteps(const Physics& p, double dt, bool pushes) {
  for (std::size_t a = 0; a < 2; ++a) {
    auto& h = held_[a];
    if (!h) continue;
    const std::size_t index = objectIndex(p.world, h->object);
    const auto touching = p.fingerContacts(a);
    const bool touched = std::count(touching[0].begin(), touching[0].end(), index) +
                             std::count(touching[1].begin(), touching[1].end(), index) >
                         0;
    h->untouched = touched ? 0.0 : h->untouched + dt;
    if (h->untouched > drop_time_) {
      events_.push_back({WorldEvent::Kind::kDropped, static_cast<Arm>(a), h->object, ""});
      h.reset();
    }
  }
  if (!pushes) return;
  for (int i = 0; i < p.d->ncon; ++i) {
    const mjContact& c = p.d->contact[i];
    const int b1 = p.m->geom_bodyid[c.geom1], b2 = p.m->geom_bodyid[c.geom2];
    for (auto [hb, ob] : {std::make_pair(b1, b2), std::make_pair(b2, b1)}) {
      const auto o = p.objectOf(ob);
      if (!o) continue;
      // A hand part, or an arm link (the detail names it).
      std::optional<WorldEvent> push;
      if (const auto part = p.handPart(hb)) push = WorldEvent{WorldEvent::Kind::kPushed, static_cast<Arm>(part->first), "", ""};
      else if (const auto link = p.armLinkOf(hb)) push = WorldEvent{WorldEvent::Kind::kPushed, static_cast<Arm>(link->arm), "", link->link};
      if (!push || isHeld(p, *o) || p.speed(*o) < 0.01) continue;
      push->object = p.world.objects[*o].name();
      const WorldEvent* last = events_.empty() ? nullptr : &events_.back();
      if (!last || last->kind != WorldEvent::Kind::kPushed || last->object != push->object || last->detail != push->detail)
        events_.push_back(*push);
    }
  }
}

void Grasps::armInTable(Arm arm, const std::string& link) {
  const WorldEvent* last = events_.empty() ? nullptr : &events_.back();
  if (last && last->kind == WorldEvent::Kind::kArmInTable && last->arm == arm && last->detail == link) return;
  events_.push_back({WorldEvent::Kind::kArmInTable, arm, "table", link});
}

void Grasps::unstable(const std::string& detail) {
  held_ = {};
  if (!events_.empty() && events_.back().kind == WorldEvent::Kind::kPhysicsUnstable) return;
  events_.push_back({WorldEvent::Kind::kPhysicsUnstable, Arm::kRight, "", detail});
}

}  // namespace pbd::sim::mujoco
