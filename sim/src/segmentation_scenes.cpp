// The generated segmentation scenes (segmentation_scenes.h): one arrangement maker per
// failure class, a check that the scene's objects stand on the table, and for occluded
// scenes a visibility check by noise-free renders.
#include "pbd/sim/segmentation_scenes.h"

#include "pbd/sim/object_scenes.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <utility>

namespace pbd::sim {

const char* toString(SegmentationClass c) {
  switch (c) {
    case SegmentationClass::kStacked: return "stacked";
    case SegmentationClass::kTouching: return "touching";
    case SegmentationClass::kOccluded: return "occluded";
    case SegmentationClass::kGrazing: return "grazing";
    case SegmentationClass::kCluttered: return "cluttered";
  }
  return "?";
}

namespace {

// The table of every scene: 0.8 x 1.2 m centred 0.75 m in front of the robot.
constexpr double kTableX = 0.75, kTableHalfX = 0.40, kTableHalfY = 0.60;
// Objects keep this far inside the table's edges.
constexpr double kEdgeMargin = 0.05;

double footprintRadius(const SceneObject& o) { return 0.5 * std::hypot(o.size.x(), o.size.y()); }
// The largest circle about the centre that the top face holds.
double inscribedRadius(const SceneObject& o) { return 0.5 * std::min(o.size.x(), o.size.y()); }
Eigen::Vector2d footOf(const SceneObject& o) { return o.pose.translation().head<2>(); }

SceneObject makeObject(Shape shape, const Eigen::Vector3d& size) {
  SceneObject o;
  o.shape = shape;
  o.kind = shape == Shape::kBox ? "box" : "cylinder";
  o.size = size;
  return o;
}

// An item of the catalogue that fits in a hand (object_scenes.h), scaled by 0.8-1.2.
SceneObject randomEverydayObject(Rng& rng) {
  static const char* const kinds[] = {"sponge", "bottle", "cup", "block", "jar", "bowl"};
  const std::string kind = kinds[rng.integer(0, 5)];
  for (const CatalogueItem& item : objectCatalogue()) {
    if (item.kind != kind) continue;
    SceneObject o;
    o.shape = item.shape;
    o.kind = item.kind;
    o.size = item.size * rng.uniform(0.8, 1.2);
    o.wall = item.wall;
    return o;
  }
  return makeObject(Shape::kBox, {0.05, 0.05, 0.05});  // not reached: every kind is in the catalogue
}

// A box or cylinder sized like a household item (m).
SceneObject randomObject(Rng& rng) {
  if (rng.uniform() < 0.5) {
    const double x = rng.uniform(0.05, 0.25);
    return makeObject(Shape::kBox, {x, rng.uniform(0.04, std::min(x, 0.18)), rng.uniform(0.04, 0.20)});
  }
  const double d = rng.uniform(0.05, 0.12);
  return makeObject(Shape::kCylinder, {d, d, rng.uniform(0.05, 0.22)});
}

// Stands `o` with its bottom at height `base_z`, centre (x, y), turned by yaw.
void standAt(SceneObject* o, double x, double y, double base_z, double yaw) {
  o->pose = makePose(x, y, base_z + 0.5 * o->size.z(), 0, 0, yaw);
}

// True when `o`'s footprint circle is on the table (with the margin) and clear of every
// object in `others` standing on the table by `gap`.
bool freeOnTable(const SceneObject& o, const std::vector<SceneObject>& others, double gap) {
  const Eigen::Vector2d c = footOf(o);
  const double r = footprintRadius(o);
  if (std::abs(c.x() - kTableX) > kTableHalfX - kEdgeMargin - r || std::abs(c.y()) > kTableHalfY - kEdgeMargin - r)
    return false;
  for (const auto& q : others)
    if ((footOf(q) - c).norm() < r + footprintRadius(q) + gap) return false;
  return true;
}

// One more object standing apart from `objs` (up to 100 draws; none if all fail).
void addApart(Rng& rng, double table_z, std::vector<SceneObject>* objs) {
  for (int attempt = 0; attempt < 100; ++attempt) {
    SceneObject o = randomObject(rng);
    standAt(&o, rng.uniform(0.50, 0.95), rng.uniform(-0.35, 0.35), table_z, rng.uniform(-M_PI, M_PI));
    if (freeOnTable(o, *objs, 0.05)) {
      objs->push_back(o);
      return;
    }
  }
}

// An object for the top of `below`: its footprint circle within the top face's
// inscribed circle, offset at random within what is left; false when the top face is
// too small (its inscribed circle under 2.5 cm in radius).
bool stackOn(Rng& rng, const SceneObject& below, SceneObject* top) {
  const double a = inscribedRadius(below);
  if (a < 0.025) return false;
  const double r = rng.uniform(0.025, a);
  if (rng.uniform() < 0.5) {
    const double alpha = rng.uniform(20.0, 45.0) * M_PI / 180;
    *top = makeObject(Shape::kBox, {2 * r * std::cos(alpha), 2 * r * std::sin(alpha), rng.uniform(0.04, 0.12)});
  } else {
    const double d = 2 * r * rng.uniform(0.7, 1.0);
    *top = makeObject(Shape::kCylinder, {d, d, rng.uniform(0.04, 0.12)});
  }
  const double off = rng.uniform(0.0, a - footprintRadius(*top) > 0 ? a - footprintRadius(*top) : 0.0);
  const double dir = rng.uniform(-M_PI, M_PI);
  const Eigen::Vector3d base = below.pose.translation();
  standAt(top, base.x() + off * std::cos(dir), base.y() + off * std::sin(dir), base.z() + 0.5 * below.size.z(),
          rng.uniform(-M_PI, M_PI));
  return true;
}

std::vector<SceneObject> stackedObjects(Rng& rng, double table_z) {
  for (;;) {
    // The base: a box or a wide cylinder, low enough for the pile to stay in view.
    SceneObject base;
    if (rng.uniform() < 0.6) {
      base = makeObject(Shape::kBox, {rng.uniform(0.12, 0.25), rng.uniform(0.10, 0.18), rng.uniform(0.04, 0.12)});
    } else {
      const double d = rng.uniform(0.10, 0.14);
      base = makeObject(Shape::kCylinder, {d, d, rng.uniform(0.05, 0.12)});
    }
    standAt(&base, rng.uniform(0.55, 0.85), rng.uniform(-0.25, 0.25), table_z, rng.uniform(-M_PI, M_PI));
    if (!freeOnTable(base, {}, 0)) continue;
    std::vector<SceneObject> objs{base};
    SceneObject middle, top;
    if (!stackOn(rng, base, &middle)) continue;
    objs.push_back(middle);
    if (rng.uniform() < 0.5 && stackOn(rng, middle, &top)) objs.push_back(top);
    addApart(rng, table_z, &objs);
    return objs;
  }
}

std::vector<SceneObject> touchingObjects(Rng& rng, double table_z) {
  for (;;) {
    const int n = rng.integer(2, 4);
    const double row_yaw = rng.uniform(-M_PI, M_PI);
    const Eigen::Vector2d along(std::cos(row_yaw), std::sin(row_yaw)), across(-along.y(), along.x());
    std::vector<SceneObject> row;
    std::vector<double> half;  // each object's half extent along the row
    for (int k = 0; k < n; ++k) {
      if (rng.uniform() < 0.5) {
        row.push_back(makeObject(Shape::kBox, {rng.uniform(0.05, 0.14), rng.uniform(0.05, 0.15), rng.uniform(0.05, 0.20)}));
      } else {
        const double d = rng.uniform(0.05, 0.10);
        row.push_back(makeObject(Shape::kCylinder, {d, d, rng.uniform(0.06, 0.22)}));
      }
      half.push_back(0.5 * row.back().size.x());
    }
    const Eigen::Vector2d centre(rng.uniform(0.60, 0.85), rng.uniform(-0.25, 0.25));
    double length = 0;
    std::vector<double> s(n);
    for (int k = 0; k < n; ++k) {
      if (k > 0) length += half[k - 1] + rng.uniform(0.0, 0.002) + half[k];
      s[k] = length;
    }
    bool ok = true;
    for (int k = 0; k < n; ++k) {
      const Eigen::Vector2d p = centre + (s[k] - 0.5 * length) * along + rng.uniform(-0.02, 0.02) * across;
      // Boxes turned with the row: x along it, faces flush with their neighbours'.
      standAt(&row[k], p.x(), p.y(), table_z, row_yaw);
      ok = ok && freeOnTable(row[k], {}, 0);
    }
    if (!ok) continue;
    addApart(rng, table_z, &row);
    return row;
  }
}

// Pixels each object covers in a noise-free half-resolution render of `objects` (the
// visibility check needs shares, not detail).
std::vector<int> coverage(const Scene& base, const std::vector<SceneObject>& objects, const Pose& T_base_camera) {
  Scene s = base;
  s.objects = objects;
  SimCamera cam;
  cam.width = 320, cam.height = 240, cam.fx = cam.fy = 262.5, cam.cx = 159.5, cam.cy = 119.5;
  KinectNoise exact;
  exact.enabled = false;
  return renderDepth(s, T_base_camera, cam, exact, 1).visible_pixels;
}

// True when every object of the occluded chain is seen, and each behind the first one
// is hidden for 15-70% of what it shows alone.
bool occlusionHolds(const Scene& scene, const Pose& T_base_camera) {
  const std::vector<int> together = coverage(scene, scene.objects, T_base_camera);
  for (int k = 0; k < static_cast<int>(scene.objects.size()); ++k) {
    const int alone = coverage(scene, {scene.objects[k]}, T_base_camera)[0];
    if (alone < 50) return false;
    const double hidden = 1.0 - double(together[k]) / alone;
    if (hidden > 0.70 || (k > 0 && hidden < 0.15)) return false;
  }
  return true;
}

// A chain of 2-3 objects, each behind the previous one along the sensor's line of sight
// from `sensor` (xy), shifted sideways so it is only partly hidden.
std::vector<SceneObject> occludedObjects(Rng& rng, double table_z, const Eigen::Vector2d& sensor) {
  for (;;) {
    const int n = rng.integer(2, 3);
    std::vector<SceneObject> objs{randomObject(rng)};
    standAt(&objs[0], rng.uniform(0.52, 0.70), rng.uniform(-0.25, 0.25), table_z, rng.uniform(-M_PI, M_PI));
    bool ok = freeOnTable(objs[0], {}, 0);
    for (int k = 1; k < n && ok; ++k) {
      const SceneObject& front = objs.back();
      SceneObject o = randomObject(rng);
      const Eigen::Vector2d ray = (footOf(front) - sensor).normalized(), side(-ray.y(), ray.x());
      const double reach = footprintRadius(front) + footprintRadius(o);
      const Eigen::Vector2d p = footOf(front) + (reach + rng.uniform(0.005, 0.06)) * ray +
                                rng.uniform(-0.6, 0.6) * reach * side;
      standAt(&o, p.x(), p.y(), table_z, rng.uniform(-M_PI, M_PI));
      ok = freeOnTable(o, objs, 0.005);
      objs.push_back(o);
    }
    if (ok) return objs;
  }
}

// A single box one of whose visible sides the sensor at `camera` sees at 72-84 deg.
std::vector<SceneObject> grazingObjects(Rng& rng, double table_z, const Pose& T_base_camera) {
  const double x = rng.uniform(0.10, 0.30);
  SceneObject box = makeObject(Shape::kBox, {x, rng.uniform(0.06, std::min(x, 0.20)), rng.uniform(0.05, 0.20)});
  const Eigen::Vector2d foot(rng.uniform(0.55, 0.85), rng.uniform(-0.25, 0.25));
  const Eigen::Vector3d centre(foot.x(), foot.y(), table_z + 0.5 * box.size.z());
  const Eigen::Vector3d ray = (centre - T_base_camera.translation()).normalized();
  const double beta = std::atan2(ray.y(), ray.x()), cos_elev = std::hypot(ray.x(), ray.y());
  // A side's normal n is horizontal at azimuth phi: cos(incidence) = cos(elev) |cos(phi -
  // beta)|, and the side faces the sensor when n points back along the ray.
  const double incidence = rng.uniform(72.0, 84.0) * M_PI / 180;
  const double turn = std::acos(std::min(1.0, std::cos(incidence) / cos_elev));
  const double phi = beta + M_PI + (rng.uniform() < 0.5 ? turn : -turn);
  // The grazed side is the box's +x side or its +y side.
  const double yaw = rng.uniform() < 0.5 ? phi : phi - M_PI / 2;
  standAt(&box, foot.x(), foot.y(), table_z, yaw);
  return {box};
}

// The footprint on the table as a convex polygon, counter-clockwise (round shapes as 24-gons).
std::vector<Eigen::Vector2d> footprintPolygon(const SceneObject& o) {
  const Eigen::Vector2d c = footOf(o);
  const Eigen::Matrix3d R = o.pose.rotation();
  const Eigen::Vector2d ax = R.col(0).head<2>().normalized(), ay(-ax.y(), ax.x());
  std::vector<Eigen::Vector2d> poly;
  if (o.shape == Shape::kBox || o.shape == Shape::kBin) {
    const double hx = 0.5 * o.size.x(), hy = 0.5 * o.size.y();
    for (const auto& [sx, sy] : {std::pair{1, 1}, {-1, 1}, {-1, -1}, {1, -1}}) poly.push_back(c + sx * hx * ax + sy * hy * ay);
  } else {
    for (int k = 0; k < 24; ++k) {
      const double a = 2 * M_PI * k / 24;
      poly.push_back(c + 0.5 * o.size.x() * Eigen::Vector2d(std::cos(a), std::sin(a)));
    }
  }
  return poly;
}

double pointSegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (a + t * ab - p).norm();
}

// True when some edge of `a` separates it from `b` (separating axis theorem, convex polygons).
bool separatedByAnEdgeOf(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b) {
  for (std::size_t i = 0; i < a.size(); ++i) {
    const Eigen::Vector2d e = a[(i + 1) % a.size()] - a[i], outward(e.y(), -e.x());
    bool all_outside = true;
    for (const auto& q : b) all_outside = all_outside && outward.dot(q - a[i]) > 0;
    if (all_outside) return true;
  }
  return false;
}

// The gap between two footprints on the table (m); negative when they overlap.
double footprintGap(const SceneObject& p, const SceneObject& q) {
  const auto a = footprintPolygon(p), b = footprintPolygon(q);
  if (!separatedByAnEdgeOf(a, b) && !separatedByAnEdgeOf(b, a)) return -1.0;
  double d = 1e9;
  for (std::size_t i = 0; i < a.size(); ++i)
    for (const auto& v : b) d = std::min(d, pointSegmentDistance(v, a[i], a[(i + 1) % a.size()]));
  for (std::size_t i = 0; i < b.size(); ++i)
    for (const auto& v : a) d = std::min(d, pointSegmentDistance(v, b[i], b[(i + 1) % b.size()]));
  return d;
}

// 9 objects packed close together: each new object is slid toward one placed before it
// along a random direction, in 2 mm steps, and kept where its nearest neighbour first
// comes within a gap drawn in 0.5-3 cm (footprints, exact; dropped if it would come
// closer than 5 mm to any object first).
std::vector<SceneObject> clutteredObjects(Rng& rng, double table_z) {
  constexpr int kObjects = 9;
  constexpr double kMinGap = 0.005, kMaxGap = 0.03;
  for (;;) {
    std::vector<SceneObject> objs;
    SceneObject first = rng.uniform() < 0.7 ? randomEverydayObject(rng) : randomObject(rng);
    standAt(&first, rng.uniform(0.66, 0.78), rng.uniform(-0.10, 0.10), table_z, rng.uniform(-M_PI, M_PI));
    objs.push_back(first);
    for (int attempt = 0; attempt < 400 && static_cast<int>(objs.size()) < kObjects; ++attempt) {
      SceneObject o = rng.uniform() < 0.7 ? randomEverydayObject(rng) : randomObject(rng);
      if (o.size.x() > 0.16 || o.size.y() > 0.16) continue;  // hand-sized: a long box would leave no cluster
      const SceneObject& anchor = objs[rng.integer(0, static_cast<int>(objs.size()) - 1)];
      const double dir = rng.uniform(-M_PI, M_PI), yaw = rng.uniform(-M_PI, M_PI);
      const Eigen::Vector2d u(std::cos(dir), std::sin(dir));
      const double gap = rng.uniform(kMinGap, kMaxGap);
      std::optional<SceneObject> kept;
      for (double t = footprintRadius(anchor) + footprintRadius(o) + kMaxGap; t > 0 && !kept; t -= 0.002) {
        const Eigen::Vector2d p = footOf(anchor) + t * u;
        standAt(&o, p.x(), p.y(), table_z, yaw);
        double nearest = 1e9;
        for (const auto& q : objs) nearest = std::min(nearest, footprintGap(o, q));
        if (nearest < kMinGap) break;
        if (nearest <= gap && freeOnTable(o, {}, 0)) kept = o;
      }
      if (kept) objs.push_back(*kept);
    }
    if (static_cast<int>(objs.size()) == kObjects) return objs;
  }
}

Eigen::Vector3d centroidOf(const std::vector<SceneObject>& objs) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& o : objs) c += o.pose.translation();
  return c / static_cast<double>(objs.size());
}

SegmentationScene planOne(Rng& rng, SegmentationClass kind, int index) {
  SegmentationScene out;
  out.kind = kind;
  char name[48];
  std::snprintf(name, sizeof name, "%s_%03d", toString(kind), index);
  out.name = name;
  const double table_z = rng.uniform(0.68, 0.80);
  out.scene.table.pose = makePose(kTableX, 0, table_z);
  out.scene.table.size = Eigen::Vector2d(2 * kTableHalfX, 2 * kTableHalfY);
  const double torso = rng.uniform(0.05, 0.30);
  // The head before the objects are known (aimed at the table's middle): where the
  // occluded chain's lines of sight and the grazing side's incidence are taken from.
  const HeadState nominal = aimHead(Eigen::Vector3d(0.72, rng.uniform(-0.1, 0.1), table_z), torso);
  const Pose T_nominal = pr2HeadKinectPose(nominal);
  for (int attempt = 0; attempt < 50; ++attempt) {
    switch (kind) {
      case SegmentationClass::kStacked: out.scene.objects = stackedObjects(rng, table_z); break;
      case SegmentationClass::kTouching: out.scene.objects = touchingObjects(rng, table_z); break;
      case SegmentationClass::kOccluded:
        out.scene.objects = occludedObjects(rng, table_z, T_nominal.translation().head<2>());
        break;
      case SegmentationClass::kGrazing: out.scene.objects = grazingObjects(rng, table_z, T_nominal); break;
      case SegmentationClass::kCluttered: out.scene.objects = clutteredObjects(rng, table_z); break;
    }
    // Grazing keeps the nominal head (the incidence was set for it); the others look at
    // their objects.
    out.head = kind == SegmentationClass::kGrazing ? nominal : aimHead(centroidOf(out.scene.objects), torso);
    out.T_base_camera = pr2HeadKinectPose(out.head);
    if (kind != SegmentationClass::kOccluded || occlusionHolds(out.scene, out.T_base_camera)) break;
  }
  for (std::size_t k = 0; k < out.scene.objects.size(); ++k)
    out.scene.objects[k].id = out.name + "_" + out.scene.objects[k].kind + std::to_string(k);
  out.render_seed = rng.next();
  return out;
}

}  // namespace

std::vector<SegmentationScene> planSegmentationScenes(std::uint64_t seed, int per_class) {
  std::vector<SegmentationScene> out;
  Rng rng(seed);
  for (int i = 0; i < per_class; ++i)
    for (int c = 0; c < kSegmentationClasses; ++c)
      if (static_cast<SegmentationClass>(c) != SegmentationClass::kCluttered)
        out.push_back(planOne(rng, static_cast<SegmentationClass>(c), i));
  // Its own stream (a fixed offset of the seed): the other classes' scenes stay as they were.
  Rng cluttered_rng(seed ^ 0x9e3779b97f4a7c15ull);
  for (int i = 0; i < per_class; ++i) out.push_back(planOne(cluttered_rng, SegmentationClass::kCluttered, i));
  return out;
}

}  // namespace pbd::sim
