// What the contacts and velocities say (Physics, physics.h).
#include <algorithm>
#include <cmath>

#include "mujoco_world/model.h"
#include "mujoco_world/physics.h"

namespace pbd::sim::mujoco {
namespace {

// Body velocity in base_link: angular (0..2), linear (3..5). Free or hinged alike.
std::array<mjtNum, 6> velocity(const Physics& p, std::size_t object) {
  std::array<mjtNum, 6> v;
  mj_objectVelocity(p.m, p.d, mjOBJ_BODY, p.objects[object].body, v.data(), 0);
  return v;
}

}  // namespace

std::optional<std::pair<std::size_t, int>> Physics::handPart(int body) const {
  for (std::size_t a = 0; a < 2; ++a) {
    if (body == hands[a].body) return std::make_pair(a, 0);
    if (body == hands[a].finger_body[kLeftFinger]) return std::make_pair(a, 1);
    if (body == hands[a].finger_body[kRightFinger]) return std::make_pair(a, 2);
  }
  return std::nullopt;
}

std::optional<Physics::ArmLink> Physics::armLinkOf(int body) const {
  auto it = arm_link_of_body.find(body);
  if (it == arm_link_of_body.end()) return std::nullopt;
  return it->second;
}

std::optional<std::size_t> Physics::objectOf(int body) const {
  auto it = object_of_body.find(body);
  if (it == object_of_body.end()) return std::nullopt;
  return it->second;
}

std::array<std::vector<std::size_t>, 2> Physics::fingerContacts(std::size_t a) const {
  std::array<std::vector<std::size_t>, 2> out;
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& c = d->contact[i];
    const int b1 = m->geom_bodyid[c.geom1], b2 = m->geom_bodyid[c.geom2];
    for (auto [fb, ob] : {std::make_pair(b1, b2), std::make_pair(b2, b1)}) {
      for (std::size_t f = 0; f < 2; ++f)
        if (fb == hands[a].finger_body[f])
          if (auto o = objectOf(ob)) out[f].push_back(*o);
    }
  }
  return out;
}

double Physics::speed(std::size_t object) const {
  const auto v = velocity(*this, object);
  return std::sqrt(v[3] * v[3] + v[4] * v[4] + v[5] * v[5]);
}
double Physics::angularSpeed(std::size_t object) const {
  const auto v = velocity(*this, object);
  return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

bool Physics::rests(std::size_t object) const { return speed(object) < 0.005 && angularSpeed(object) < 0.05; }

std::string Physics::restingOn(std::size_t object) const {
  double best = 0.0;
  std::string on = "nothing (still moving)";
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& c = d->contact[i];
    const int b1 = m->geom_bodyid[c.geom1], b2 = m->geom_bodyid[c.geom2];
    int other_geom = -1;
    if (objectOf(b1) == object) other_geom = c.geom2;
    else if (objectOf(b2) == object) other_geom = c.geom1;
    if (other_geom < 0) continue;
    mjtNum f[6];
    mj_contactForce(m, d, i, f);
    if (std::abs(f[0]) <= best) continue;
    const int other_body = m->geom_bodyid[other_geom];
    std::string what;
    if (other_geom == table_geom) what = "table";
    else if (other_geom == floor_geom) what = "floor";
    else if (auto o = objectOf(other_body)) {
      const SceneObject& ob = world.objects[*o].body;
      const bool container = ob.shape == Shape::kCup || ob.shape == Shape::kBowl || ob.shape == Shape::kBin;
      const auto& bottom = objects[*o].bottom_geoms;
      const bool on_bottom = std::find(bottom.begin(), bottom.end(), other_geom) != bottom.end();
      what = container && on_bottom ? "inside " + ob.id : ob.id;
      if (container && !on_bottom) {
        // On a wall: inside when its centre is within the rim.
        const Pose op = bodyPose(*o);
        const Eigen::Vector3d local = op.inverse() * bodyPose(object).translation();
        const bool within = ob.shape == Shape::kBin
                                ? std::abs(local.x()) < 0.5 * ob.size.x() && std::abs(local.y()) < 0.5 * ob.size.y()
                                : std::hypot(local.x(), local.y()) < 0.5 * ob.size.x();
        if (within) what = "inside " + ob.id;
      }
    } else {
      continue;  // a hand or an arm link
    }
    best = std::abs(f[0]);
    on = what;
  }
  return on;
}

}  // namespace pbd::sim::mujoco
