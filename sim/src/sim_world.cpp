#include "pbd/sim/sim_world.h"

#include "pbd/sim/wiping.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "pbd/core/option_check.h"
#include "pbd/planning/kinematics.h"
#include "pbd/sim/finger_span.h"

namespace pbd::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

Eigen::Vector3d halfExtents(const SceneObject& o) { return 0.5 * o.size; }

bool isContainer(Shape s) { return s == Shape::kCup || s == Shape::kBowl || s == Shape::kBin; }

// Width of the object's bounding box along the unit direction `dir` (base frame).
double widthAlong(const SceneObject& o, const Eigen::Vector3d& dir) {
  const Eigen::Vector3d local = o.pose.linear().transpose() * dir;
  return std::abs(local.x()) * o.size.x() + std::abs(local.y()) * o.size.y() + std::abs(local.z()) * o.size.z();
}

// Closest point of the object's box to `p` (base frame); `inside` tells whether p is in it.
Eigen::Vector3d closestOnBox(const SceneObject& o, const Eigen::Vector3d& p, bool* inside) {
  const Eigen::Vector3d local = o.pose.inverse() * p;
  const Eigen::Vector3d h = halfExtents(o);
  const Eigen::Vector3d c = local.cwiseMax(-h).cwiseMin(h);
  *inside = (local.cwiseAbs().array() <= h.array()).all();
  return o.pose * c;
}

// The minimal rotation taking unit vector a onto unit vector b.
Eigen::Matrix3d rotationBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return Eigen::Quaterniond::FromTwoVectors(a, b).toRotationMatrix();
}

bool overFootprint(const SceneObject& o, const Eigen::Vector3d& p, double margin) {
  const Eigen::Vector3d local = o.pose.inverse() * p;
  if (o.shape == Shape::kBox || o.shape == Shape::kBin)
    return std::abs(local.x()) <= 0.5 * o.size.x() - margin && std::abs(local.y()) <= 0.5 * o.size.y() - margin;
  return std::hypot(local.x(), local.y()) <= 0.5 * o.size.x() - margin;
}

bool upright(const SceneObject& o) { return o.pose.linear().col(2).z() > std::cos(10.0 * kDeg); }

// Whether the upright container `o` holds `body` (centred at c): a cup or bowl when the
// body's footprint circle fits its inner radius, a bin when the body's extents along the
// bin's axes fit its inner rectangle; in both cases c lies over the inner footprint.
bool holdsInside(const SceneObject& o, const SceneObject& body, const Eigen::Vector3d& c) {
  if (!upright(o) || !overFootprint(o, c, o.wall)) return false;
  if (o.shape == Shape::kCup || o.shape == Shape::kBowl) {
    // An upright round body's footprint is its circle (nesting cups); otherwise the
    // circle around its footprint's box.
    const double radius = body.shape != Shape::kBox && body.shape != Shape::kBin && upright(body)
                              ? 0.5 * body.size.x()
                              : 0.5 * std::hypot(widthAlong(body, Eigen::Vector3d::UnitX()),
                                                 widthAlong(body, Eigen::Vector3d::UnitY()));
    return radius <= 0.5 * o.size.x() - o.wall;
  }
  if (o.shape == Shape::kBin) {
    const Eigen::Vector3d bx = o.pose.linear().col(0), by = o.pose.linear().col(1);
    return widthAlong(body, bx) <= o.size.x() - 2.0 * o.wall && widthAlong(body, by) <= o.size.y() - 2.0 * o.wall;
  }
  return false;
}

}  // namespace

bool SimWorldOptions::IsValid(std::string* error) const {
  if (!(tool_offset >= 0.0 && tool_offset < 0.5)) return optionInvalid(error, "tool_offset must be in [0, 0.5) m");
  if (!(max_opening > 0.0 && max_opening < 0.5)) return optionInvalid(error, "max_opening must be in (0, 0.5) m");
  if (!(grasp_margin >= 0.0)) return optionInvalid(error, "grasp_margin must be >= 0");
  if (!(max_align_deg >= 0.0 && max_align_deg <= 45.0)) return optionInvalid(error, "max_align_deg must be in [0, 45]");
  if (!(settle_reach >= 0.0)) return optionInvalid(error, "settle_reach must be >= 0");
  if (!(finger_radius > 0.0 && palm_radius > 0.0 && palm_offset >= 0.0))
    return optionInvalid(error, "finger_radius and palm_radius must be positive, palm_offset >= 0");
  return true;
}

const char* toString(WorldEvent::Kind kind) {
  switch (kind) {
    case WorldEvent::Kind::kGrasped: return "grasped";
    case WorldEvent::Kind::kReleased: return "released";
    case WorldEvent::Kind::kGraspMissed: return "grasp missed";
    case WorldEvent::Kind::kPushed: return "pushed";
    case WorldEvent::Kind::kDropped: return "dropped";
    case WorldEvent::Kind::kPhysicsUnstable: return "physics unstable";
    case WorldEvent::Kind::kArmInTable: return "arm in table";
  }
  return "unknown";
}

std::optional<std::string> firstInstability(const std::vector<WorldEvent>& events) {
  for (const WorldEvent& e : events)
    if (e.kind == WorldEvent::Kind::kPhysicsUnstable) return e.detail;
  return std::nullopt;
}

SimWorld::SimWorld(SimRobot& robot, World world, SimWorldOptions options)
    : robot_(robot), options_(options), world_(std::move(world)) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("SimWorld options: " + why);
  for (Arm arm : kArms) gripper_[static_cast<std::size_t>(arm)] = robot_.gripperState(arm);
  robot_.setMotionListener([this](const std::array<Eigen::VectorXd, 2>& q) { onMotion(q); });
  robot_.setGripperListener(
      [this](Arm arm, GripperState state, const std::array<Eigen::VectorXd, 2>& q) { onGripper(arm, state, q); });
}

SimWorld::~SimWorld() {
  robot_.setMotionListener(nullptr);
  robot_.setGripperListener(nullptr);
}

World SimWorld::world() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return world_;
}

std::optional<std::string> SimWorld::held(Arm arm) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto& h = held_[static_cast<std::size_t>(arm)];
  if (!h) return std::nullopt;
  return h->object;
}

std::vector<WorldEvent> SimWorld::events() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return events_;
}

Status SimWorld::setWorld(World world) {
  std::lock_guard<std::mutex> lock(mutex_);
  world_ = std::move(world);
  for (auto& h : held_) h.reset();
  for (auto& t : last_tool_) t.reset();
  events_.clear();
  return Status::Ok();
}

Status SimWorld::moveObject(const std::string& name, const Pose& pose) {
  std::lock_guard<std::mutex> lock(mutex_);
  WorldObject* object = world_.find(name);
  if (!object) return Status::Error("no object called '" + name + "' in scene '" + world_.name + "'");
  for (Arm arm : kArms) {
    const auto& h = held_[static_cast<std::size_t>(arm)];
    if (h && h->object == name)
      return Status::Error("object '" + name + "' is held by the " + std::string(toString(arm)) +
                           " gripper: open it first");
  }
  object->body.pose = pose;
  return Status::Ok();
}

Pose SimWorld::toolPose(Arm arm, const Eigen::VectorXd& q) const {
  const planning::ChainModel& chain = robot_.armChain(arm);
  planning::ChainData data(chain);
  planning::forwardKinematics(chain, data, q);
  return robot_.torsoPose() * data.tip * Eigen::Translation3d(options_.tool_offset, 0, 0);
}

void SimWorld::onGripper(Arm arm, GripperState state, const std::array<Eigen::VectorXd, 2>& q) {
  const Pose tool = toolPose(arm, q[static_cast<std::size_t>(arm)]);
  std::lock_guard<std::mutex> lock(mutex_);
  gripper_[static_cast<std::size_t>(arm)] = state;
  if (state == GripperState::kClosed) grasp(arm, tool);
  else release(arm);
}

void SimWorld::grasp(Arm arm, const Pose& tool) {
  auto& slot = held_[static_cast<std::size_t>(arm)];
  if (slot) return;
  const Eigen::Vector3d p = tool.translation();
  const Eigen::Vector3d across = tool.linear().col(1);  // the fingers close along the tool's y
  WorldObject* best = nullptr;
  bool best_by_handle = false;
  std::optional<FingerSpan> best_rim;  // set when held by the part between the fingers
  double best_distance = std::numeric_limits<double>::infinity();
  for (auto& o : world_.objects) {
    if (held_[0] && held_[0]->object == o.name()) continue;
    if (held_[1] && held_[1]->object == o.name()) continue;
    const Eigen::Vector3d local = o.body.pose.inverse() * p;
    const Eigen::Vector3d margin = Eigen::Vector3d::Constant(options_.grasp_margin);
    const Eigen::Vector3d h = halfExtents(o.body) + margin;
    const bool in_reach = (local.cwiseAbs().array() <= h.array()).all();
    bool at_body = in_reach && widthAlong(o.body, across) <= options_.max_opening;
    // ... or, for a container too wide to squeeze whole, by the part of it between the
    // fingers (a plate or bowl by its rim, a bin by a wall).
    std::optional<FingerSpan> rim;
    if (in_reach && !at_body && isContainer(o.body.shape)) {
      FingerSlab slab;
      slab.tool_point = p;
      slab.across = across;
      slab.along = tool.linear().col(0);
      slab.opening = options_.max_opening;
      slab.half_thickness = options_.grasp_margin;
      rim = partBetweenFingers(o.body, slab);
      at_body = rim.has_value();
    }
    // ... or by its handle (a knob), whose own width must fit between the fingers.
    bool at_handle = false;
    if (o.body.hasHandle()) {
      const Eigen::Vector3d hl = local - o.body.handle_offset;
      const Eigen::Vector3d ha = 0.5 * o.body.handle_size + margin;
      const Eigen::Vector3d a = o.body.pose.linear().transpose() * across;
      const double handle_width = std::abs(a.x()) * o.body.handle_size.x() + std::abs(a.y()) * o.body.handle_size.y() +
                                  std::abs(a.z()) * o.body.handle_size.z();
      at_handle = (hl.cwiseAbs().array() <= ha.array()).all() && handle_width <= options_.max_opening;
    }
    if (!at_body && !at_handle) continue;
    const Eigen::Vector3d held_at = rim              ? Eigen::Vector3d(p + rim->centre() * across)
                                    : at_body        ? Eigen::Vector3d(o.body.pose.translation())
                                                     : Eigen::Vector3d(o.body.pose * o.body.handle_offset);
    const double d = (held_at - p).norm();
    if (d < best_distance) {
      best_distance = d;
      best = &o;
      best_by_handle = !at_body;
      best_rim = rim;
    }
  }
  if (!best) {
    events_.push_back({WorldEvent::Kind::kGraspMissed, arm, "", ""});
    return;
  }
  Pose& pose = best->body.pose;
  // The squeeze: a box face nearly parallel to the fingers turns flush with them,
  // about the box centre.
  if (best->body.shape == Shape::kBox && !best_by_handle) {
    const Eigen::Matrix3d& R = pose.linear();
    int axis = 0;
    double best_dot = 0.0;
    for (int i = 0; i < 3; ++i)
      if (std::abs(R.col(i).dot(across)) > std::abs(best_dot)) {
        best_dot = R.col(i).dot(across);
        axis = i;
      }
    const Eigen::Vector3d a = best_dot >= 0 ? Eigen::Vector3d(R.col(axis)) : Eigen::Vector3d(-R.col(axis));
    if (options_.max_align_deg > 0.0 && std::acos(std::clamp(a.dot(across), -1.0, 1.0)) <= options_.max_align_deg * kDeg)
      pose.linear() = rotationBetween(a, across) * R;
  }
  // ... and centres it (or the handle or rim held) between the fingers.
  if (options_.center_on_grasp) {
    const Eigen::Vector3d centre = best_rim         ? Eigen::Vector3d(p + best_rim->centre() * across)
                                   : best_by_handle ? Eigen::Vector3d(pose * best->body.handle_offset)
                                                    : Eigen::Vector3d(pose.translation());
    const double offset = (centre - p).dot(across);
    pose.translation() -= offset * across;
  }
  slot = Held{best->name(), tool.inverse() * pose};
  events_.push_back({WorldEvent::Kind::kGrasped, arm, best->name(), ""});
}

void SimWorld::release(Arm arm) {
  auto& slot = held_[static_cast<std::size_t>(arm)];
  if (!slot) return;
  WorldObject* obj = world_.find(slot->object);
  const std::string name = slot->object;
  slot.reset();
  if (!obj) return;
  SceneObject& body = obj->body;
  // The object axis nearest the vertical becomes vertical.
  const Eigen::Matrix3d R = body.pose.linear();
  int axis = 2;
  for (int i = 0; i < 3; ++i)
    if (std::abs(R.col(i).z()) > std::abs(R.col(axis).z())) axis = i;
  const Eigen::Vector3d a = R.col(axis).z() >= 0 ? Eigen::Vector3d(R.col(axis)) : Eigen::Vector3d(-R.col(axis));
  body.pose.linear() = rotationBetween(a, Eigen::Vector3d::UnitZ()) * R;
  const double half = halfHeight(body);
  const Eigen::Vector3d c = body.pose.translation();
  const double bottom = c.z() - half;
  const double reach = bottom + options_.settle_reach;
  double rest = 0.0;  // the floor
  std::string on = "floor";
  const Eigen::Vector3d on_table = world_.table.pose.inverse() * c;
  if (std::abs(on_table.x()) <= 0.5 * world_.table.size.x() && std::abs(on_table.y()) <= 0.5 * world_.table.size.y() &&
      world_.table.pose.translation().z() <= reach) {
    rest = world_.table.pose.translation().z();
    on = "table";
  }
  for (const auto& other : world_.objects) {
    if (other.name() == name) continue;
    const SceneObject& o = other.body;
    const double o_half = halfHeight(o);
    const double o_top = o.pose.translation().z() + o_half;
    const bool fits_inside = holdsInside(o, body, c);
    double surface = 0.0;
    std::string what;
    if (fits_inside) {
      surface = o.pose.translation().z() - o_half + o.wall;
      what = "inside " + other.name();
    } else if (overFootprint(o, c, 0.0)) {
      surface = o_top;
      what = other.name();
    } else {
      continue;
    }
    if (surface <= reach && surface > rest) {
      rest = surface;
      on = what;
    }
  }
  body.pose.translation().z() = rest + half;
  events_.push_back({WorldEvent::Kind::kReleased, arm, name, on});
}

void SimWorld::push(const Pose& wrist, const Pose& tool, GripperState gripper, std::size_t arm_index) {
  struct Sphere {
    Eigen::Vector3d c;
    double r;
  };
  std::vector<Sphere> spheres = {{wrist * Eigen::Vector3d(options_.palm_offset, 0, 0), options_.palm_radius}};
  const Eigen::Vector3d across = tool.linear().col(1);
  if (gripper == GripperState::kClosed) {
    spheres.push_back({tool.translation(), options_.finger_radius});
  } else {
    const double h = 0.5 * options_.max_opening;
    spheres.push_back({tool.translation() + h * across, options_.finger_radius});
    spheres.push_back({tool.translation() - h * across, options_.finger_radius});
  }
  Eigen::Vector3d motion = Eigen::Vector3d::Zero();
  if (last_tool_[arm_index]) motion = tool.translation() - *last_tool_[arm_index];
  motion.z() = 0.0;
  for (auto& o : world_.objects) {
    if ((held_[0] && held_[0]->object == o.name()) || (held_[1] && held_[1]->object == o.name())) continue;
    bool moved = false;
    for (const Sphere& s : spheres) {
      bool inside = false;
      const Eigen::Vector3d q = closestOnBox(o.body, s.c, &inside);
      Eigen::Vector3d shift = Eigen::Vector3d::Zero();
      if (inside) {
        shift = motion;
      } else {
        Eigen::Vector3d d = q - s.c;
        const double dist = d.norm();
        if (dist >= s.r) continue;
        Eigen::Vector3d horizontal(d.x(), d.y(), 0.0);
        // Touching the top only (the hand above it): nothing moves sideways.
        if (horizontal.norm() < 1e-9) continue;
        // Move out until the sphere just touches the box, along the horizontal.
        const double vertical = std::abs(d.z());
        const double needed = std::sqrt(std::max(0.0, s.r * s.r - vertical * vertical));
        shift = horizontal.normalized() * (needed - horizontal.norm());
      }
      if (shift.squaredNorm() > 0.0) {
        o.body.pose.translation() += shift;
        moved = true;
      }
    }
    if (moved && (events_.empty() || events_.back().kind != WorldEvent::Kind::kPushed ||
                  events_.back().object != o.name()))
      events_.push_back({WorldEvent::Kind::kPushed, static_cast<Arm>(arm_index), o.name(), ""});
  }
  last_tool_[arm_index] = tool.translation();
}

void SimWorld::onMotion(const std::array<Eigen::VectorXd, 2>& q) {
  std::array<Pose, 2> wrist, tool;
  for (Arm arm : kArms) {
    const std::size_t i = static_cast<std::size_t>(arm);
    const planning::ChainModel& chain = robot_.armChain(arm);
    planning::ChainData data(chain);
    planning::forwardKinematics(chain, data, q[i]);
    wrist[i] = robot_.torsoPose() * data.tip;
    tool[i] = wrist[i] * Eigen::Translation3d(options_.tool_offset, 0, 0);
  }
  std::lock_guard<std::mutex> lock(mutex_);
  for (std::size_t i = 0; i < 2; ++i) {
    if (held_[i]) {
      if (WorldObject* o = world_.find(held_[i]->object)) o->body.pose = tool[i] * held_[i]->tool_T_object;
    }
    if (options_.pushing) push(wrist[i], tool[i], gripper_[i], i);
    if (world_.success && world_.success->kind == SuccessCriterion::Kind::kWiped)
      if (WorldObject* o = world_.find(world_.success->object)) markWiped(*o, tool[i].translation(), *world_.success);
  }
}

}  // namespace pbd::sim
