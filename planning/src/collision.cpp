// The collision world (FCL + OctoMap) and collision-aware IK.
//
// The only translation unit that includes FCL and OctoMap (their templates are slow to
// compile; see ../shared/NOTES.md).
#include "pbd/planning/collision.h"

#include <fcl/geometry/octree/octree.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/distance.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <unordered_set>

#include "pbd/planning/kinematics.h"

namespace pbd::planning {

bool CollisionOptions::IsValid(std::string* error) const {
  auto fail = [&](const char* what) {
    if (error) *error = what;
    return false;
  };
  if (!(octomap_resolution > 0) || !std::isfinite(octomap_resolution))
    return fail("octomap_resolution must be positive and finite");
  if (!(margin >= 0) || !std::isfinite(margin)) return fail("margin must be >= 0 and finite");
  if (!(activation_distance > 0) || !std::isfinite(activation_distance))
    return fail("activation_distance must be positive and finite");
  if (!(push >= 0) || !std::isfinite(push)) return fail("push must be >= 0 and finite");
  if (!(arm_margin >= 0 && arm_margin <= margin)) return fail("arm_margin must be in [0, margin]");
  return true;
}

namespace {

using GeometryPtr = std::shared_ptr<fcl::CollisionGeometryd>;

// FCL geometry of a primitive grown by `grow` on every side (a box grown this way holds
// the rounded box, so clearance tests on it are conservative). Meshes: null (pbd collides
// primitives only).
GeometryPtr makeGeometry(const CollisionShape& s, double grow) {
  switch (s.type) {
    case ShapeType::kBox:
      return std::make_shared<fcl::Boxd>(s.box_size.x() + 2 * grow, s.box_size.y() + 2 * grow, s.box_size.z() + 2 * grow);
    case ShapeType::kSphere: return std::make_shared<fcl::Sphered>(s.radius + grow);
    case ShapeType::kCylinder: return std::make_shared<fcl::Cylinderd>(s.radius + grow, s.length + 2 * grow);
    case ShapeType::kCapsule: return std::make_shared<fcl::Capsuled>(s.radius + grow, s.length);
    case ShapeType::kMesh: return nullptr;
  }
  return nullptr;
}

enum class ItemKind { kObject, kOctree, kBody };

// One thing the arm may hit.
struct Item {
  ItemKind kind;
  std::string name;  // object name, "octomap", or the robot link
  std::unique_ptr<fcl::CollisionObjectd> object;
  bool hand_may_touch = false;  // setHandOnlyObjects: the hand's shapes ignore it
  bool other_arm = false;       // a link of the other arm (setOtherArmLinks): arm_margin
};

// Distance between two AABBs (0 when they overlap).
double aabbDistance(const fcl::AABBd& a, const fcl::AABBd& b) {
  Eigen::Vector3d gap = Eigen::Vector3d::Zero();
  for (int i = 0; i < 3; ++i) gap[i] = std::max({0.0, a.min_[i] - b.max_[i], b.min_[i] - a.max_[i]});
  return gap.norm();
}

// Signed distance between two placed objects (m; negative: the deepest penetration of
// their contacts, as FCL's signed distance is not exact once they intersect).
double pairSignedDistance(fcl::CollisionObjectd& a, fcl::CollisionObjectd& b) {
  fcl::DistanceRequestd dreq;
  dreq.enable_signed_distance = true;
  fcl::DistanceResultd dres;
  const double d = fcl::distance(&a, &b, dreq, dres);
  if (d > 0.0) return d;
  fcl::CollisionRequestd creq(8, true);
  fcl::CollisionResultd cres;
  fcl::collide(&a, &b, creq, cres);
  double depth = 0.0;
  for (std::size_t i = 0; i < cres.numContacts(); ++i) depth = std::max(depth, cres.getContact(i).penetration_depth);
  return -depth;
}

// Signed distance from point c (world frame) to primitive s placed at T (world frame),
// and its gradient with respect to c (unit length; for a box inside, the nearest face's
// normal). Used for the voxels of the cloud: a voxel is the sphere around its centre
// that holds it, so the caller subtracts that radius.
double pointSignedDistance(const CollisionShape& s, const Pose& T, const Eigen::Vector3d& c, Eigen::Vector3d* grad) {
  const Eigen::Vector3d l = T.inverse() * c;
  Eigen::Vector3d g_local = Eigen::Vector3d::UnitZ();
  double d = 0.0;
  switch (s.type) {
    case ShapeType::kSphere: {
      const double r = l.norm();
      d = r - s.radius;
      if (r > 1e-12) g_local = l / r;
      break;
    }
    case ShapeType::kCapsule: {
      const double h = 0.5 * s.length;
      const Eigen::Vector3d a(0, 0, std::clamp(l.z(), -h, h));
      const Eigen::Vector3d v = l - a;
      const double r = v.norm();
      d = r - s.radius;
      if (r > 1e-12) g_local = v / r;
      break;
    }
    case ShapeType::kCylinder: {
      const double rho = std::hypot(l.x(), l.y());
      const double dr = rho - s.radius, dz = std::abs(l.z()) - 0.5 * s.length;
      const Eigen::Vector3d radial = rho > 1e-12 ? Eigen::Vector3d(l.x() / rho, l.y() / rho, 0) : Eigen::Vector3d::UnitX();
      const Eigen::Vector3d axial(0, 0, l.z() >= 0 ? 1.0 : -1.0);
      if (dr <= 0 && dz <= 0) {
        d = std::max(dr, dz);
        g_local = dr > dz ? radial : axial;
      } else {
        const double er = std::max(dr, 0.0), ez = std::max(dz, 0.0);
        d = std::hypot(er, ez);
        g_local = (er * radial + ez * axial) / d;
      }
      break;
    }
    case ShapeType::kBox:
    case ShapeType::kMesh: {
      const Eigen::Vector3d h = 0.5 * s.box_size;
      const Eigen::Vector3d q = l.cwiseAbs() - h;
      const Eigen::Vector3d sign(l.x() >= 0 ? 1 : -1, l.y() >= 0 ? 1 : -1, l.z() >= 0 ? 1 : -1);
      if (q.maxCoeff() <= 0) {
        Eigen::Index axis = 0;
        d = q.maxCoeff(&axis);
        g_local = Eigen::Vector3d::Zero();
        g_local[axis] = sign[axis];
      } else {
        const Eigen::Vector3d e = q.cwiseMax(0.0);
        d = e.norm();
        g_local = sign.cwiseProduct(e) / d;
      }
      break;
    }
  }
  *grad = T.linear() * g_local;
  return d;
}

}  // namespace

struct CollisionWorld::Impl {
  struct Object {
    std::string name;
    CollisionShape shape;  // kBox or kCylinder, origin = pose in the root frame
  };
  std::vector<double> joint_values;  // per robot.joints() index
  std::map<std::string, Pose> link_poses;
  std::vector<Object> objects;
  std::shared_ptr<octomap::OcTree> octree;
  int occupied = 0;

  void updateLinkPoses(const RobotModel& robot) {
    link_poses.clear();
    std::map<std::string, std::size_t> joint_index;
    for (std::size_t i = 0; i < robot.joints().size(); ++i) joint_index[robot.joints()[i].name] = i;
    std::vector<std::string> stack{robot.rootLink()};
    link_poses[robot.rootLink()] = Pose::Identity();
    while (!stack.empty()) {
      const std::string name = stack.back();
      stack.pop_back();
      const Link* link = robot.findLink(name);
      const Pose parent = link_poses[name];
      for (const auto& jn : link->child_joints) {
        const std::size_t ji = joint_index[jn];
        const Joint& j = robot.joints()[ji];
        double q = joint_values[ji];
        if (j.mimic) q = j.mimic->multiplier * joint_values[joint_index[j.mimic->joint]] + j.mimic->offset;
        link_poses[j.child_link] = parent * j.origin * RobotModel::jointMotion(j, q);
        stack.push_back(j.child_link);
      }
    }
  }
};

CollisionWorld::CollisionWorld(const RobotModel& robot, CollisionOptions options)
    : robot_(robot), options_(options), impl_(std::make_unique<Impl>()) {
  for (const auto& j : robot.joints())
    impl_->joint_values.push_back(j.movable() ? std::clamp(0.0, j.limits.lower, j.limits.upper) : 0.0);
  impl_->updateLinkPoses(robot_);
}

CollisionWorld::~CollisionWorld() = default;

Status CollisionWorld::setJointPositions(const std::map<std::string, double>& positions) {
  for (const auto& [name, value] : positions) {
    const Joint* j = robot_.findJoint(name);
    if (!j) return Status::Error("collision world: '" + name + "' is not a joint of robot '" + robot_.name() + "'");
    if (!std::isfinite(value)) return Status::Error("collision world: joint '" + name + "' position is not finite");
  }
  for (std::size_t i = 0; i < robot_.joints().size(); ++i) {
    auto it = positions.find(robot_.joints()[i].name);
    if (it != positions.end()) impl_->joint_values[i] = it->second;
  }
  impl_->updateLinkPoses(robot_);
  ++version_;
  return Status::Ok();
}

double CollisionWorld::jointPosition(const std::string& joint) const {
  for (std::size_t i = 0; i < robot_.joints().size(); ++i)
    if (robot_.joints()[i].name == joint) return impl_->joint_values[i];
  return 0.0;
}

Pose CollisionWorld::linkPose(const std::string& link) const {
  auto it = impl_->link_poses.find(link);
  return it == impl_->link_poses.end() ? Pose::Identity() : it->second;
}

// Both add calls end here once their shape is checked: an object of the same name is
// replaced, and the version moves so cached collision results are redone.
Status CollisionWorld::addObject(const std::string& name, const CollisionShape& shape) {
  removeObject(name);
  impl_->objects.push_back({name, shape});
  ++version_;
  return Status::Ok();
}

Status CollisionWorld::addBox(const std::string& name, const Pose& pose, const Eigen::Vector3d& size) {
  if (name.empty()) return Status::Error("collision world: an object needs a name");
  if (!(size.minCoeff() > 0) || !size.allFinite())
    return Status::Error("collision world: box '" + name + "' needs a positive finite size");
  if (!isRigidTransform(pose)) return Status::Error("collision world: box '" + name + "' pose is not rigid");
  CollisionShape s;
  s.type = ShapeType::kBox;
  s.box_size = size;
  s.origin = pose;
  return addObject(name, s);
}

Status CollisionWorld::addCylinder(const std::string& name, const Pose& pose, double radius, double length) {
  if (name.empty()) return Status::Error("collision world: an object needs a name");
  if (!(radius > 0 && length > 0) || !std::isfinite(radius) || !std::isfinite(length))
    return Status::Error("collision world: cylinder '" + name + "' needs a positive finite radius and length");
  if (!isRigidTransform(pose)) return Status::Error("collision world: cylinder '" + name + "' pose is not rigid");
  CollisionShape s;
  s.type = ShapeType::kCylinder;
  s.radius = radius;
  s.length = length;
  s.origin = pose;
  return addObject(name, s);
}

bool CollisionWorld::removeObject(const std::string& name) {
  auto& v = impl_->objects;
  auto it = std::remove_if(v.begin(), v.end(), [&](const Impl::Object& o) { return o.name == name; });
  const bool found = it != v.end();
  v.erase(it, v.end());
  if (found) ++version_;
  return found;
}

void CollisionWorld::clearObjects() {
  impl_->objects.clear();
  ++version_;
}

std::vector<std::string> CollisionWorld::objectNames() const {
  std::vector<std::string> out;
  for (const auto& o : impl_->objects) out.push_back(o.name);
  return out;
}

int CollisionWorld::setPointCloud(const std::vector<Eigen::Vector3f>& points) {
  const double res = options_.octomap_resolution;
  auto tree = std::make_shared<octomap::OcTree>(res);
  // Voxelize first: one hash insert per point, then the (fewer) voxel centres are tested
  // against the known objects and written into the tree once each.
  std::unordered_set<octomap::OcTreeKey, octomap::OcTreeKey::KeyHash> keys;
  keys.reserve(points.size() / 4 + 16);
  octomap::OcTreeKey key;
  for (const auto& p : points) {
    if (!p.allFinite()) continue;
    if (tree->coordToKeyChecked(octomap::point3d(p.x(), p.y(), p.z()), key)) keys.insert(key);
  }
  // Objects as (inverse pose, half extents grown by a voxel) for the inside test.
  struct Inside {
    Pose inv;
    CollisionShape shape;
  };
  std::vector<Inside> known;
  for (const auto& o : impl_->objects) known.push_back({o.shape.origin.inverse(), o.shape});
  const float max_log = tree->getClampingThresMaxLog();
  int occupied = 0;
  for (const auto& k : keys) {
    const octomap::point3d c = tree->keyToCoord(k);
    const Eigen::Vector3d centre(c.x(), c.y(), c.z());
    bool covered = false;
    for (const auto& kn : known) {
      const Eigen::Vector3d l = kn.inv * centre;
      if (kn.shape.type == ShapeType::kBox) {
        covered = (l.cwiseAbs() - (0.5 * kn.shape.box_size + Eigen::Vector3d::Constant(res))).maxCoeff() <= 0;
      } else {
        covered = std::hypot(l.x(), l.y()) <= kn.shape.radius + res && std::abs(l.z()) <= 0.5 * kn.shape.length + res;
      }
      if (covered) break;
    }
    if (covered) continue;
    tree->setNodeValue(k, max_log, /*lazy_eval=*/true);
    ++occupied;
  }
  tree->updateInnerOccupancy();
  impl_->octree = occupied > 0 ? tree : nullptr;
  impl_->occupied = occupied;
  ++version_;
  return occupied;
}

void CollisionWorld::clearPointCloud() {
  impl_->octree.reset();
  impl_->occupied = 0;
  ++version_;
}

int CollisionWorld::occupiedVoxels() const { return impl_->occupied; }

// ---------------------------------------------------------------------------------------

struct ArmCollisionChecker::Impl {
  Impl(const CollisionWorld& w, const ChainModel& c) : world(w), chain(c), data(c), jac(3, c.numJoints()) {}

  struct ArmShape {
    int frame;
    Pose offset;
    std::string link;
    bool skip_body;  // mounted on the body: not checked against it
    bool hand;       // after the chain's last joint (setHandOnlyObjects)
    CollisionShape shape;
    std::unique_ptr<fcl::CollisionObjectd> real, with_margin;
  };

  const CollisionWorld& world;
  const ChainModel& chain;
  ChainData data;
  Eigen::Matrix<double, 3, Eigen::Dynamic> jac;
  std::vector<ArmShape> shapes;
  std::vector<Item> items;
  unsigned long built_version = 0;
  std::vector<std::string> ignored;
  std::vector<std::string> hand_only;
  std::vector<std::string> other_arm_links;
  std::vector<std::string> excluded_links;
  Pose root_base = Pose::Identity();
  // setStartContacts: the tolerated pairs, whether each was met by the current call.
  mutable std::vector<StartContact> start_contacts;
  mutable std::vector<bool> start_met;
  double depth_tolerance = 1e-3;
  // setKeptContacts: the pairs of the action's start, each with its least distance.
  std::vector<StartContact> kept_contacts;
  double kept_tolerance = 1e-3;
  const StartContact* findKept(const std::string& link, const std::string& other, bool other_arm) const {
    for (const auto& c : kept_contacts)
      if (c.other_arm == other_arm && c.arm_link == link && c.other == other) return &c;
    return nullptr;
  }
  // How much nearer than the margin a kept pair may come (0 for every other pair).
  double keptCredit(const std::string& link, const std::string& other, double margin) const {
    const StartContact* c = findKept(link, other, false);
    return c ? std::max(0.0, margin - (c->distance - kept_tolerance)) : 0.0;
  }

  void build() {
    if (built_version == world.version()) return;
    built_version = world.version();
    root_base = world.linkPose(chain.baseLink());
    items.clear();
    std::vector<std::string> arm_links;
    for (const auto& s : chain.attachedShapes()) arm_links.push_back(s.link);
    for (const auto& link : world.robot().links()) {
      if (std::find(arm_links.begin(), arm_links.end(), link.name) != arm_links.end()) continue;
      if (std::find(excluded_links.begin(), excluded_links.end(), link.name) != excluded_links.end()) continue;
      const Pose T = world.linkPose(link.name);
      for (const auto& shape : link.collisions) {
        GeometryPtr g = makeGeometry(shape, 0.0);
        if (!g) continue;
        auto obj = std::make_unique<fcl::CollisionObjectd>(g, T * shape.origin);
        obj->computeAABB();
        const bool other_arm =
            std::find(other_arm_links.begin(), other_arm_links.end(), link.name) != other_arm_links.end();
        items.push_back({ItemKind::kBody, link.name, std::move(obj), false, other_arm});
      }
    }
    for (const auto& o : world.impl_->objects) {
      if (std::find(ignored.begin(), ignored.end(), o.name) != ignored.end()) continue;
      auto obj = std::make_unique<fcl::CollisionObjectd>(makeGeometry(o.shape, 0.0), o.shape.origin);
      obj->computeAABB();
      const bool hand_may_touch = std::find(hand_only.begin(), hand_only.end(), o.name) != hand_only.end();
      items.push_back({ItemKind::kObject, o.name, std::move(obj), hand_may_touch});
    }
    if (world.impl_->octree) {
      auto g = std::make_shared<fcl::OcTreed>(std::shared_ptr<const octomap::OcTree>(world.impl_->octree));
      auto obj = std::make_unique<fcl::CollisionObjectd>(g, Pose::Identity());
      obj->computeAABB();
      items.push_back({ItemKind::kOctree, "octomap", std::move(obj)});
    }
  }

  // The voxels of the cloud near a placed shape, as spheres: FCL's shape-octree distance
  // visits every voxel the query's bounds allow and cost ~1 ms per shape here, while the
  // voxels within reach of the shape's grown box are few; each is a closed-form test.
  double voxelDistance(const ArmShape& s, const Pose& T, double horizon, Eigen::Vector3d* point,
                       Eigen::Vector3d* normal) const {
    const auto& tree = world.impl_->octree;
    if (!tree) return horizon;
    const double res = tree->getResolution();
    const double cell_radius = 0.5 * std::sqrt(3.0) * res;
    const fcl::AABBd& box = s.real->getAABB();
    const double grow = horizon + cell_radius;
    const octomap::point3d lo(static_cast<float>(box.min_.x() - grow), static_cast<float>(box.min_.y() - grow),
                              static_cast<float>(box.min_.z() - grow));
    const octomap::point3d hi(static_cast<float>(box.max_.x() + grow), static_cast<float>(box.max_.y() + grow),
                              static_cast<float>(box.max_.z() + grow));
    double best = horizon;
    for (auto it = tree->begin_leafs_bbx(lo, hi), end = tree->end_leafs_bbx(); it != end; ++it) {
      if (!tree->isNodeOccupied(*it)) continue;
      const Eigen::Vector3d c(it.getX(), it.getY(), it.getZ());
      // A leaf may be a merged block of voxels: its own half-diagonal.
      const double r = 0.5 * std::sqrt(3.0) * it.getSize();
      Eigen::Vector3d g;
      const double d = pointSignedDistance(s.shape, T, c, &g) - r;
      if (d < best) {
        best = d;
        *normal = -g;  // the shape moving along -g gets farther from the voxel
        *point = c - (d + r) * g;
      }
    }
    return best;
  }

  void place(const ArmShape& s, fcl::CollisionObjectd& obj) const {
    obj.setTransform(root_base * data.frames[static_cast<std::size_t>(s.frame)] * s.offset);
    obj.computeAABB();
  }

  bool relevant(const ArmShape& s, const Item& item) const {
    return !(s.skip_body && item.kind == ItemKind::kBody) && !(s.hand && item.hand_may_touch);
  }

  // Whether anything's bounding box comes within `horizon` of the placed shape's: only
  // then is the exact distance worth computing (a cheap, conservative activation test).
  bool near(const ArmShape& s, double horizon) const {
    for (const auto& item : items)
      if (relevant(s, item) && aabbDistance(s.real->getAABB(), item.object->getAABB()) < horizon) return true;
    return false;
  }

  // Signed distance of arm shape s (its real shape placed) to one item of the world.
  double itemDistance(const ArmShape& s, const Item& item) const {
    if (item.kind != ItemKind::kOctree) return pairSignedDistance(*s.real, *item.object);
    Eigen::Vector3d p, n;
    return voxelDistance(s, s.real->getTransform(), 1.0, &p, &n);
  }

  // Whether a pair found within the margin is a start contact that has not gone deeper
  // (setStartContacts); `distance` computes its signed distance now, when listed.
  template <typename Distance>
  bool tolerated(const std::string& link, const std::string& other, bool other_arm, Distance distance) const {
    if (const StartContact* kept = findKept(link, other, other_arm))
      if (distance() >= kept->distance - kept_tolerance) return true;
    for (std::size_t i = 0; i < start_contacts.size(); ++i) {
      StartContact& c = start_contacts[i];
      if (c.other_arm != other_arm || c.arm_link != link || c.other != other) continue;
      start_met[i] = true;
      const double d = distance();
      if (d < c.distance - depth_tolerance) return false;
      c.distance = std::max(c.distance, d);
      return true;
    }
    return false;
  }

  // Whether a pair of this arm's shape and the other arm's found within the margin keeps
  // the arms' own clearance (CollisionOptions::arm_margin).
  bool armsClear(const ArmShape& s, const Item& item) const {
    place(s, *s.real);
    return pairSignedDistance(*s.real, *item.object) >= world.options().arm_margin;
  }

  // Before a call that checks one kind of pair (world or arms): no listed pair met yet.
  void beginStartContacts() const { start_met.assign(start_contacts.size(), false); }
  // After such a call found no hit: the pairs of that kind not met have left the margin.
  void dropLeftStartContacts(bool other_arm) const {
    std::vector<StartContact> kept;
    for (std::size_t i = 0; i < start_contacts.size(); ++i)
      if (start_contacts[i].other_arm != other_arm || start_met[i]) kept.push_back(start_contacts[i]);
    start_contacts = std::move(kept);
  }

  // Does shape geometry `obj` (placed) touch anything? Start contacts that keep their
  // depth do not count (setStartContacts).
  bool touches(const ArmShape& s, fcl::CollisionObjectd& obj, CollisionPair* pair) const {
    fcl::CollisionRequestd req;
    for (const auto& item : items) {
      if (!relevant(s, item)) continue;
      if (!obj.getAABB().overlap(item.object->getAABB())) continue;
      fcl::CollisionResultd res;
      if (fcl::collide(&obj, item.object.get(), req, res) > 0) {
        if (&obj == s.with_margin.get() && item.other_arm && armsClear(s, item)) continue;
        if (&obj == s.with_margin.get() && !(start_contacts.empty() && kept_contacts.empty()) &&
            tolerated(s.link, item.name, false, [&] {
              place(s, *s.real);
              return itemDistance(s, item);
            }))
          continue;
        if (pair) *pair = {s.link, item.name};
        return true;
      }
    }
    return false;
  }

  // Signed distance of arm shape s (placed) to the world within `horizon`, with the
  // witness point on the arm and the direction in which the distance grows (root frame).
  double signedDistance(const ArmShape& s, double horizon, Eigen::Vector3d* point, Eigen::Vector3d* normal,
                        std::string* what) const {
    fcl::CollisionObjectd& obj = *s.real;
    double best = horizon;
    bool penetrating = false;
    fcl::DistanceRequestd dreq(true);  // nearest points
    dreq.enable_signed_distance = true;
    Eigen::Vector3d vp = Eigen::Vector3d::Zero(), vn = Eigen::Vector3d::UnitZ();
    const double dv = voxelDistance(s, obj.getTransform(), horizon, &vp, &vn);
    if (dv < best) {
      best = dv;
      *point = vp;
      *normal = vn;
      if (what) *what = s.link + " and octomap";
    }
    for (const auto& item : items) {
      if (!relevant(s, item) || item.kind == ItemKind::kOctree) continue;
      if (aabbDistance(obj.getAABB(), item.object->getAABB()) >= best) continue;
      fcl::DistanceResultd dres;
      // The other arm needs only arm_margin; a kept pair of the action's start only what
      // it had there: each counts as farther by what it may come nearer than the margin.
      const double margin = world.options().margin;
      const double credit = (item.other_arm ? margin - world.options().arm_margin : 0.0) +
                            (kept_contacts.empty() ? 0.0 : keptCredit(s.link, item.name, margin));
      const double raw = fcl::distance(&obj, item.object.get(), dreq, dres);
      if (raw <= 0.0 && credit == 0.0) {
        penetrating = true;
        break;
      }
      // A kept pair of the action's start counts as farther by what it may come nearer.
      const double d = raw + credit;  // credit >= 0
      if (d < best) {
        best = d;
        *point = dres.nearest_points[0];
        Eigen::Vector3d n = dres.nearest_points[0] - dres.nearest_points[1];
        *normal = n.norm() > 1e-12 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d::UnitZ();
        if (what) *what = s.link + " and " + item.name;
      }
    }
    if (!penetrating || best < 0.0) return best;
    // Intersecting: the deepest contact gives depth and direction (FCL's normal points
    // from the arm into the other object; the arm gets clear by moving against it).
    fcl::CollisionRequestd creq(8, true);
    double depth = 0.0;
    for (const auto& item : items) {
      if (!relevant(s, item) || item.kind == ItemKind::kOctree) continue;
      if (!obj.getAABB().overlap(item.object->getAABB())) continue;
      fcl::CollisionResultd cres;
      fcl::collide(&obj, item.object.get(), creq, cres);
      for (std::size_t i = 0; i < cres.numContacts(); ++i) {
        const auto& c = cres.getContact(i);
        if (c.penetration_depth > depth) {
          depth = c.penetration_depth;
          *point = c.pos;
          *normal = -c.normal.normalized();
          if (what) *what = s.link + " and " + item.name;
        }
      }
    }
    return -depth;
  }
};

ArmCollisionChecker::ArmCollisionChecker(const CollisionWorld& world, const ChainModel& chain)
    : impl_(std::make_unique<Impl>(world, chain)) {
  const double m = world.options().margin;
  for (const auto& s : chain.attachedShapes()) {
    GeometryPtr g = makeGeometry(s.shape, 0.0);
    if (!g) continue;
    Impl::ArmShape shape;
    shape.frame = s.frame;
    shape.offset = s.offset;
    shape.link = s.link;
    // The two links nearest the base (on the PR2: shoulder pan and lift) sit on the body.
    shape.skip_body = s.frame <= 1;
    shape.hand = s.frame == chain.numJoints() - 1;
    shape.shape = s.shape;
    shape.real = std::make_unique<fcl::CollisionObjectd>(g);
    shape.with_margin = std::make_unique<fcl::CollisionObjectd>(makeGeometry(s.shape, m));
    impl_->shapes.push_back(std::move(shape));
  }
}

ArmCollisionChecker::~ArmCollisionChecker() = default;

void ArmCollisionChecker::setIgnoredObject(const std::string& name) {
  setIgnoredObjects(name.empty() ? std::vector<std::string>{} : std::vector<std::string>{name});
}

void ArmCollisionChecker::setIgnoredObjects(const std::vector<std::string>& names) {
  if (names == impl_->ignored) return;  // the view stays valid
  impl_->ignored = names;
  impl_->built_version = 0;
}

void ArmCollisionChecker::setHandOnlyObjects(const std::vector<std::string>& names) {
  if (names == impl_->hand_only) return;
  impl_->hand_only = names;
  impl_->built_version = 0;
}

void ArmCollisionChecker::setOtherArmLinks(const std::vector<std::string>& links) {
  if (links == impl_->other_arm_links) return;
  impl_->other_arm_links = links;
  impl_->built_version = 0;
}

void ArmCollisionChecker::setExcludedLinks(const std::vector<std::string>& links) {
  if (links == impl_->excluded_links) return;
  impl_->excluded_links = links;
  impl_->built_version = 0;
}

int ArmCollisionChecker::size() const { return static_cast<int>(impl_->shapes.size()); }

void ArmCollisionChecker::evaluate(const ChainModel& chain, const ChainData& data, const Eigen::VectorXd& /*q*/,
                                   double* values, double* gradient) {
  Impl& s = *impl_;
  s.build();
  s.data.frames = data.frames;
  s.data.tip = data.tip;
  const double margin = s.world.options().margin + s.world.options().push;
  const double horizon = margin + s.world.options().activation_distance;
  const int n = chain.numJoints();
  const Eigen::Matrix3d R_base_root = s.root_base.linear().transpose();
  for (std::size_t k = 0; k < s.shapes.size(); ++k) {
    auto& shape = s.shapes[k];
    double* g = gradient ? gradient + k * static_cast<std::size_t>(n) : nullptr;
    if (g) std::fill(g, g + n, 0.0);
    s.place(shape, *shape.real);
    if (!s.near(shape, horizon)) {
      values[k] = margin - horizon;  // inactive
      continue;
    }
    Eigen::Vector3d point = Eigen::Vector3d::Zero(), normal = Eigen::Vector3d::UnitZ();
    const double d = s.signedDistance(shape, horizon, &point, &normal, nullptr);
    values[k] = margin - d;
    if (g && d < horizon) {
      // d(distance)/dq = normal . J(point); the Jacobian in the chain base frame.
      const Eigen::Vector3d p_base = s.root_base.inverse() * point;
      const Eigen::Vector3d n_base = R_base_root * normal;
      pointJacobian(chain, s.data, shape.frame, p_base, s.jac);
      for (int j = 0; j < n; ++j) g[j] = -n_base.dot(s.jac.col(j));
    }
  }
}

bool ArmCollisionChecker::feasible(const ChainModel& /*chain*/, const ChainData& data, const Eigen::VectorXd& /*q*/) {
  Impl& s = *impl_;
  s.build();
  s.data.frames = data.frames;
  for (auto& shape : s.shapes) {
    s.place(shape, *shape.with_margin);
    if (s.touches(shape, *shape.with_margin, static_cast<CollisionPair*>(nullptr))) return false;
  }
  return true;
}

bool ArmCollisionChecker::inCollision(const Eigen::VectorXd& q, bool with_margin, std::string* what) {
  CollisionPair pair;
  const bool hit = inCollision(q, with_margin, &pair);
  if (hit && what) *what = pair.text();
  return hit;
}

bool ArmCollisionChecker::inCollision(const Eigen::VectorXd& q, bool with_margin, CollisionPair* pair) {
  Impl& s = *impl_;
  s.build();
  forwardKinematics(s.chain, s.data, q);
  s.beginStartContacts();
  for (auto& shape : s.shapes) {
    fcl::CollisionObjectd& obj = with_margin ? *shape.with_margin : *shape.real;
    s.place(shape, obj);
    if (s.touches(shape, obj, pair)) return true;
  }
  if (with_margin) s.dropLeftStartContacts(/*other_arm=*/false);
  return false;
}

std::vector<StartContact> ArmCollisionChecker::marginContacts(const Eigen::VectorXd& q, ArmCollisionChecker* other,
                                                              const Eigen::VectorXd* q_other) {
  Impl& s = *impl_;
  s.build();
  forwardKinematics(s.chain, s.data, q);
  std::vector<StartContact> found;
  fcl::CollisionRequestd req;
  for (auto& shape : s.shapes) {
    s.place(shape, *shape.with_margin);
    s.place(shape, *shape.real);
    for (const auto& item : s.items) {
      if (!s.relevant(shape, item) || !shape.with_margin->getAABB().overlap(item.object->getAABB())) continue;
      fcl::CollisionResultd res;
      if (fcl::collide(shape.with_margin.get(), item.object.get(), req, res) == 0) continue;
      const double d = s.itemDistance(shape, item);
      if (!item.other_arm || d < s.world.options().arm_margin) found.push_back({shape.link, item.name, false, d});
    }
  }
  if (!other || !q_other) return found;
  Impl& b = *other->impl_;
  b.build();
  forwardKinematics(b.chain, b.data, *q_other);
  for (auto& theirs : b.shapes) b.place(theirs, *theirs.real);
  for (auto& shape : s.shapes)
    for (auto& theirs : b.shapes) {
      if (!shape.with_margin->getAABB().overlap(theirs.real->getAABB())) continue;
      fcl::CollisionResultd res;
      if (fcl::collide(shape.with_margin.get(), theirs.real.get(), req, res) == 0) continue;
      const double d = pairSignedDistance(*shape.real, *theirs.real);
      if (d < s.world.options().arm_margin) found.push_back({shape.link, theirs.link, true, d});
    }
  return found;
}

void ArmCollisionChecker::setKeptContacts(std::vector<StartContact> contacts, double depth_tolerance) {
  impl_->kept_contacts = std::move(contacts);
  impl_->kept_tolerance = depth_tolerance;
}

void ArmCollisionChecker::setStartContacts(std::vector<StartContact> contacts, double depth_tolerance) {
  impl_->start_contacts = std::move(contacts);
  impl_->start_met.assign(impl_->start_contacts.size(), false);
  impl_->depth_tolerance = depth_tolerance;
}

const std::vector<StartContact>& ArmCollisionChecker::startContacts() const { return impl_->start_contacts; }

bool ArmCollisionChecker::armsTouch(const Eigen::VectorXd& q, ArmCollisionChecker& other,
                                    const Eigen::VectorXd& q_other, bool with_margin, CollisionPair* pair) {
  Impl& a = *impl_;
  Impl& b = *other.impl_;
  a.build();
  b.build();
  forwardKinematics(a.chain, a.data, q);
  forwardKinematics(b.chain, b.data, q_other);
  for (auto& shape : b.shapes) b.place(shape, *shape.real);
  fcl::CollisionRequestd req;
  a.beginStartContacts();
  for (auto& shape : a.shapes) {
    fcl::CollisionObjectd& obj = with_margin ? *shape.with_margin : *shape.real;
    a.place(shape, obj);
    for (auto& theirs : b.shapes) {
      if (!obj.getAABB().overlap(theirs.real->getAABB())) continue;
      fcl::CollisionResultd res;
      if (fcl::collide(&obj, theirs.real.get(), req, res) > 0) {
        if (with_margin) a.place(shape, *shape.real);
        if (with_margin && pairSignedDistance(*shape.real, *theirs.real) >= a.world.options().arm_margin) continue;
        if (with_margin && !(a.start_contacts.empty() && a.kept_contacts.empty()) &&
            a.tolerated(shape.link, theirs.link, true, [&] {
              a.place(shape, *shape.real);
              return pairSignedDistance(*shape.real, *theirs.real);
            }))
          continue;
        if (pair) *pair = {shape.link, theirs.link};
        return true;
      }
    }
  }
  if (with_margin) a.dropLeftStartContacts(/*other_arm=*/true);
  return false;
}

double ArmCollisionChecker::minimumDistance(const Eigen::VectorXd& q, std::string* what) {
  Impl& s = *impl_;
  s.build();
  forwardKinematics(s.chain, s.data, q);
  double best = std::numeric_limits<double>::infinity();
  for (auto& shape : s.shapes) {
    s.place(shape, *shape.real);
    Eigen::Vector3d p, n;
    std::string w;
    // Distances beyond 1 m are reported as 1 m (the voxel search is bounded by it).
    const double d = s.signedDistance(shape, std::min(best, 1.0), &p, &n, &w);
    if (d < best) {
      best = d;
      if (what) *what = w;
    }
  }
  return best;
}

// The first pair within the margin at q and how near, for a refusal: "r_forearm_link and
// cup 4, 6.2 mm apart" (negative: "intersecting by").
void nearestPair(ArmCollisionChecker& checker, const Eigen::VectorXd& q, std::string* what) {
  CollisionPair pair;
  if (!checker.inCollision(q, /*with_margin=*/true, &pair)) return;
  double d = std::numeric_limits<double>::infinity();
  for (const auto& c : checker.marginContacts(q))
    if (c.arm_link == pair.arm_link && c.other == pair.other) d = std::min(d, c.distance);
  std::ostringstream text;
  text << pair.text();
  if (std::isfinite(d)) {
    text.setf(std::ios::fixed);
    text.precision(1);
    if (d >= 0) text << ", " << 1000 * d << " mm apart";
    else text << ", intersecting by " << -1000 * d << " mm";
  }
  *what = text.str();
}

// Share of the budget for phase 1 of solveCollisionFree.
constexpr double kAcceptancePhaseShare = 0.2;

IkResult solveCollisionFree(IkSolver& solver, ArmCollisionChecker& checker, const Pose& target,
                            const Eigen::VectorXd& seed) {
  const IkOptions original = solver.options();
  // Phase 1 (a fifth of the budget): the plain solve from the seed and random restarts,
  // each answer accepted only when clear (cheap: one collision test per answer).
  IkOptions o = original;
  o.time_budget = kAcceptancePhaseShare * original.time_budget;
  solver.setOptions(o);
  IkResult plain = solver.solve(target, seed, &checker, IkSolver::ConstraintUse::kAcceptanceOnly);
  solver.setOptions(original);
  if (plain.success) return plain;
  if (plain.reason == IkFailure::kOutOfReach || plain.reason == IkFailure::kInvalidInput) return plain;
  // Otherwise phase 1 either reached the pose only in collision, or ran out of its share.
  std::string what;
  if (plain.reason == IkFailure::kCollision) nearestPair(checker, plain.q, &what);

  // Phase 2: the clearance kept inside the optimization (SLSQP), from the pose-reaching
  // configuration phase 1 found (the optimizer then moves along the arm's redundancy to
  // get clear), then from random restarts, within what is left of the budget.
  o.time_budget = std::max(original.time_budget - plain.time_seconds, 1e-6);
  solver.setOptions(o);
  IkResult r = solver.solve(target, plain.q, &checker);
  solver.setOptions(original);
  r.time_seconds += plain.time_seconds;
  r.iterations += plain.iterations;
  r.restarts += plain.restarts + 1;
  if (r.success) {
    // Report closeness to the caller's seed, not to the intermediate start.
    return r;
  }
  if (r.reason == IkFailure::kCollision || plain.reason == IkFailure::kCollision) {
    r.reason = IkFailure::kCollision;
    if (what.empty()) nearestPair(checker, r.q, &what);
    r.message = "every configuration found for the pose is closer than the margin to something (first: " +
                (what.empty() ? std::string("?") : what) + "); " + r.message;
  }
  return r;
}

}  // namespace pbd::planning
