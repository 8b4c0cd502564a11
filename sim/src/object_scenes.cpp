#include "pbd/sim/object_scenes.h"

#include <algorithm>
#include <cmath>

namespace pbd::sim {

const std::vector<CatalogueItem>& objectCatalogue() {
  // Sizes: ordinary examples of each item, measured or from retail listings; the paper
  // does not list its objects' sizes.
  static const std::vector<CatalogueItem> items = {
      {"sponge", Shape::kBox, {0.140, 0.090, 0.045}},
      {"bottle", Shape::kCylinder, {0.070, 0.070, 0.220}},
      {"tray", Shape::kBox, {0.380, 0.260, 0.030}},
      {"plate", Shape::kBowl, {0.240, 0.240, 0.025}, 0.005},
      {"cup", Shape::kCup, {0.080, 0.080, 0.100}},
      {"block", Shape::kBox, {0.050, 0.050, 0.050}},
      {"box", Shape::kBox, {0.220, 0.160, 0.110}},
      {"pan", Shape::kCup, {0.220, 0.220, 0.060}, 0.004},
      {"jar", Shape::kCylinder, {0.100, 0.100, 0.130}},
      {"lunchbox", Shape::kBox, {0.240, 0.170, 0.080}},
      {"bowl", Shape::kBowl, {0.160, 0.160, 0.070}, 0.005},
  };
  return items;
}

HeadState aimHead(const Eigen::Vector3d& target, double torso) {
  HeadState h;
  h.torso_lift = torso;
  const Eigen::Vector3d pan_axis(-0.05 - 0.01707, 0, 0.739675 + torso + 0.38145);
  h.pan = std::atan2(target.y() - pan_axis.y(), target.x() - pan_axis.x());
  h.tilt = 0.8;
  // The camera sits above and behind the tilt axis: correct the tilt until the optical
  // axis passes through the target (converges in a few steps).
  for (int it = 0; it < 20; ++it) {
    const Pose T = pr2HeadKinectPose(h);
    const Eigen::Vector3d to = (T.inverse() * target).normalized();  // target in the optical frame
    // Optical y is down: a target below the axis (to.y > 0) needs more tilt.
    const double err = std::atan2(to.y(), to.z());
    const double pan_err = std::atan2(to.x(), to.z());
    h.tilt = std::clamp(h.tilt + err, -0.47, 1.39);
    h.pan -= pan_err;  // optical x is to the right; +pan turns left
    if (std::abs(err) < 1e-6 && std::abs(pan_err) < 1e-6) break;
  }
  return h;
}

namespace {

struct Placement {
  double x, y, yaw;
};

// Footprint radius of an object (for non-overlap).
double footprintRadius(const SceneObject& o) { return 0.5 * std::hypot(o.size.x(), o.size.y()); }

bool place(Rng& rng, const std::vector<SceneObject>& objs, std::vector<Placement>* out) {
  out->clear();
  for (std::size_t k = 0; k < objs.size(); ++k) {
    bool ok = false;
    for (int attempt = 0; attempt < 500 && !ok; ++attempt) {
      // World (table) frame: the table's near edge is at x = 0.35, objects within reach.
      Placement p{rng.uniform(0.47, 0.92), rng.uniform(-0.40, 0.40), rng.uniform(-M_PI, M_PI)};
      ok = true;
      for (std::size_t j = 0; j < out->size(); ++j)
        if (std::hypot(p.x - (*out)[j].x, p.y - (*out)[j].y) < footprintRadius(objs[k]) + footprintRadius(objs[j]) + 0.04)
          ok = false;
      if (ok) out->push_back(p);
    }
    if (!ok) return false;
  }
  return true;
}

}  // namespace

std::vector<PlannedView> planObjectViews(std::uint64_t seed, int views) {
  std::vector<PlannedView> out;
  Rng rng(seed);
  const auto& cat = objectCatalogue();
  const int per_group = kArrangements * kViewpoints;
  for (int g = 0; static_cast<int>(out.size()) < views; ++g) {
    // Table (world frame = on the floor below the table's near edge centre line).
    const double table_h = rng.uniform(0.68, 0.80);
    Table table;
    table.size = Eigen::Vector2d(0.8, 1.2);
    table.pose = makePose(0.75, 0, table_h);
    // Distinct kinds, sizes within +-10% of the catalogue's.
    std::vector<int> kinds(cat.size());
    for (std::size_t i = 0; i < kinds.size(); ++i) kinds[i] = static_cast<int>(i);
    for (std::size_t i = kinds.size(); i > 1; --i) std::swap(kinds[i - 1], kinds[rng.integer(0, static_cast<int>(i) - 1)]);
    std::vector<SceneObject> objs;
    for (int k = 0; k < kObjectsPerGroup; ++k) {
      const auto& item = cat[kinds[k]];
      SceneObject o;
      o.kind = item.kind;
      o.shape = item.shape;
      o.id = "g" + std::to_string(g) + "_" + item.kind;
      const double s = rng.uniform(0.9, 1.1);
      o.size = item.size * s;
      if (item.shape != Shape::kBox) o.size.y() = o.size.x();
      o.wall = item.wall;
      objs.push_back(o);
    }
    std::vector<std::vector<Placement>> arrangements(kArrangements);
    for (auto& a : arrangements)
      if (!place(rng, objs, &a)) {
        // Too crowded: drop the last object and retry (rare with 4 objects).
        objs.pop_back();
        for (auto& b : arrangements) place(rng, objs, &b);
        break;
      }
    for (int a = 0; a < kArrangements; ++a) {
      for (int v = 0; v < kViewpoints && static_cast<int>(out.size()) < views; ++v) {
        PlannedView pv;
        pv.group = g, pv.arrangement = a, pv.viewpoint = v;
        pv.name = "view_" + std::string(4 - std::min<std::size_t>(4, std::to_string(out.size()).size()), '0') +
                  std::to_string(out.size());
        // Viewpoint 0 of every arrangement is the robot's nominal stand; the others move it.
        const bool nominal = v == 0;
        pv.T_world_base = nominal ? Pose::Identity()
                                  : makePose(rng.uniform(-0.10, 0.05), rng.uniform(-0.20, 0.20), 0, 0, 0,
                                             rng.uniform(-0.35, 0.35));
        const Pose T_base_world = pv.T_world_base.inverse();
        pv.scene.table = table;
        pv.scene.table.pose = T_base_world * table.pose;
        Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
        for (std::size_t k = 0; k < objs.size(); ++k) {
          SceneObject o = objs[k];
          const auto& p = arrangements[a][k];
          o.pose = T_base_world * makePose(p.x, p.y, table_h + 0.5 * o.size.z(), 0, 0, p.yaw);
          centroid += o.pose.translation();
          pv.scene.objects.push_back(o);
        }
        centroid /= static_cast<double>(objs.size());
        const double torso = nominal ? kDefaultTorsoLift : rng.uniform(0.05, 0.30);
        const Eigen::Vector3d aim = centroid + Eigen::Vector3d(rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), 0);
        pv.head = aimHead(aim, torso);
        pv.T_base_camera = pr2HeadKinectPose(pv.head);
        pv.render_seed = rng.next();
        out.push_back(pv);
      }
    }
    (void)per_group;
  }
  return out;
}

}  // namespace pbd::sim
