#include "pbd/sim/world.h"

#include "pbd/sim/wiping.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

#include "pbd/core/data_dir.h"

namespace pbd::sim {
namespace {

using nlohmann::json;
constexpr double kDeg = M_PI / 180.0;

// Parse errors carry the field path; parseWorld prefixes the file name. Exceptions
// stay inside this file (the parse boundary).
struct FieldError {
  std::string message;
};

[[noreturn]] void fail(const std::string& field, const std::string& why) { throw FieldError{field + ": " + why}; }

double number(const json& j, const std::string& field) {
  if (!j.is_number()) fail(field, "must be a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) fail(field, "must be finite");
  return v;
}

double optionalNumber(const json& obj, const char* key, const std::string& prefix, double fallback) {
  if (!obj.contains(key)) return fallback;
  return number(obj.at(key), prefix + "." + key);
}

std::vector<double> numbers(const json& j, const std::string& field, std::size_t min_count, std::size_t max_count) {
  const std::string want = min_count == max_count ? std::to_string(min_count)
                                                  : std::to_string(min_count) + " or " + std::to_string(max_count);
  if (!j.is_array() || j.size() < min_count || j.size() > max_count) fail(field, "needs " + want + " numbers");
  std::vector<double> out;
  for (std::size_t i = 0; i < j.size(); ++i) out.push_back(number(j[i], field + "[" + std::to_string(i) + "]"));
  return out;
}

const json& required(const json& obj, const char* key, const std::string& prefix) {
  if (!obj.is_object()) fail(prefix.empty() ? "scene" : prefix, "must be a JSON object");
  if (!obj.contains(key)) fail(prefix.empty() ? key : prefix + "." + key, "is missing");
  return obj.at(key);
}

std::string text(const json& j, const std::string& field) {
  if (!j.is_string() || j.get<std::string>().empty()) fail(field, "must be a non-empty string");
  return j.get<std::string>();
}

Eigen::Vector2d range(const json& j, const std::string& field, double scale) {
  const auto v = numbers(j, field, 2, 2);
  if (v[0] > v[1]) fail(field, "lower bound above upper bound");
  return Eigen::Vector2d(v[0], v[1]) * scale;
}

double tableTop(const Table& t) { return t.pose.translation().z(); }

// A 2- or 3-vector position; with 2 values the object rests on the table top.
Eigen::Vector3d position(const json& j, const std::string& field, const Table& table, double half_height) {
  const auto v = numbers(j, field, 2, 3);
  return Eigen::Vector3d(v[0], v[1], v.size() == 3 ? v[2] : tableTop(table) + half_height);
}

void checkNoUnknownKeys(const json& obj, const std::set<std::string>& known, const std::string& prefix) {
  for (auto it = obj.begin(); it != obj.end(); ++it)
    if (!known.count(it.key())) fail(prefix.empty() ? it.key() : prefix + "." + it.key(), "is not a known field");
}

WorldObject parseObject(const json& j, const std::string& p, const Table& table) {
  checkNoUnknownKeys(j, {"name", "shape", "size", "wall", "position", "yaw_deg", "roll_deg", "pitch_deg", "markers",
                         "vary", "vary_wide", "joint", "handle"},
                     p);
  WorldObject o;
  o.body.id = text(required(j, "name", p), p + ".name");
  if (o.body.id == "base") fail(p + ".name", "'base' is the robot base landmark's name");
  const std::string shape = text(required(j, "shape", p), p + ".shape");
  o.body.kind = shape;
  if (shape == "box") o.body.shape = Shape::kBox;
  else if (shape == "cylinder") o.body.shape = Shape::kCylinder;
  else if (shape == "cup") o.body.shape = Shape::kCup;
  else if (shape == "bowl" || shape == "plate") o.body.shape = Shape::kBowl;
  else if (shape == "bin") o.body.shape = Shape::kBin;
  else fail(p + ".shape", "'" + shape + "' is not one of box, cylinder, cup, bowl, plate, bin");
  const auto size = numbers(required(j, "size", p), p + ".size", 3, 3);
  for (double s : size)
    if (!(s > 0.0)) fail(p + ".size", "needs 3 positive numbers");
  o.body.size = Eigen::Vector3d(size[0], size[1], size[2]);
  if (o.body.shape != Shape::kBox && o.body.shape != Shape::kBin && std::abs(size[0] - size[1]) > 1e-9)
    fail(p + ".size", "a " + shape + " is round: its first two sizes (the diameter) must be equal");
  o.body.wall = optionalNumber(j, "wall", p, 0.004);
  if (o.body.shape == Shape::kCup || o.body.shape == Shape::kBowl || o.body.shape == Shape::kBin) {
    if (!(o.body.wall > 0.0) || o.body.wall >= 0.5 * std::min({size[0], size[1], size[2]}))
      fail(p + ".wall", "must be positive and thinner than half the width and the height");
  }
  const double yaw = optionalNumber(j, "yaw_deg", p, 0.0) * kDeg;
  const double roll = optionalNumber(j, "roll_deg", p, 0.0) * kDeg;
  const double pitch = optionalNumber(j, "pitch_deg", p, 0.0) * kDeg;
  o.body.pose = makePose(0, 0, 0, roll, pitch, yaw);
  // Resting on the table: the tilted box's half extent along the vertical.
  const Eigen::Vector3d xyz = position(required(j, "position", p), p + ".position", table, halfHeight(o.body));
  o.body.pose.translation() = xyz;
  if (j.contains("handle")) {
    const json& h = j.at("handle");
    const std::string hp = p + ".handle";
    checkNoUnknownKeys(h, {"size", "offset"}, hp);
    const auto hs = numbers(required(h, "size", hp), hp + ".size", 3, 3);
    for (double v : hs)
      if (!(v > 0.0)) fail(hp + ".size", "needs 3 positive numbers");
    o.body.handle_size = Eigen::Vector3d(hs[0], hs[1], hs[2]);
    // Default: standing on the middle of the top face (a knob).
    o.body.handle_offset = Eigen::Vector3d(0, 0, 0.5 * size[2] + 0.5 * hs[2]);
    if (h.contains("offset")) {
      const auto ho = numbers(h.at("offset"), hp + ".offset", 3, 3);
      o.body.handle_offset = Eigen::Vector3d(ho[0], ho[1], ho[2]);
    }
  }
  if (j.contains("markers")) {
    const json& ms = j.at("markers");
    if (!ms.is_array()) fail(p + ".markers", "must be a list");
    for (std::size_t i = 0; i < ms.size(); ++i) {
      const std::string mp = p + ".markers[" + std::to_string(i) + "]";
      checkNoUnknownKeys(ms[i], {"id", "face", "size"}, mp);
      WorldMarker m;
      const json& id = required(ms[i], "id", mp);
      if (!id.is_number_integer() || id.get<int>() < 0) fail(mp + ".id", "must be an integer >= 0");
      m.id = id.get<int>();
      if (ms[i].contains("face")) m.face = text(ms[i].at("face"), mp + ".face");
      if (m.face != "+x" && m.face != "-x" && m.face != "+y" && m.face != "-y" && m.face != "+z")
        fail(mp + ".face", "'" + m.face + "' is not one of +x -x +y -y +z");
      m.size = optionalNumber(ms[i], "size", mp, 0.04);
      if (!(m.size > 0.0)) fail(mp + ".size", "must be positive");
      o.markers.push_back(m);
    }
  }
  if (j.contains("vary")) {
    const json& v = j.at("vary");
    const std::string vp = p + ".vary";
    if (!v.is_object()) fail(vp, "must be a JSON object");
    checkNoUnknownKeys(v, {"x", "y", "yaw_deg", "with"}, vp);
    if (v.contains("with")) {
      if (v.size() != 1) fail(vp + ".with", "rides along with another object: no ranges of its own beside it");
      o.vary_with = text(v.at("with"), vp + ".with");
      if (o.vary_with == o.body.id) fail(vp + ".with", "an object cannot ride along with itself");
    }
    if (v.contains("x")) o.vary.x = range(v.at("x"), vp + ".x", 1.0);
    if (v.contains("y")) o.vary.y = range(v.at("y"), vp + ".y", 1.0);
    if (v.contains("yaw_deg")) o.vary.yaw = range(v.at("yaw_deg"), vp + ".yaw_deg", kDeg);
  }
  if (j.contains("vary_wide")) {
    const json& v = j.at("vary_wide");
    const std::string vp = p + ".vary_wide";
    if (!v.is_object()) fail(vp, "must be a JSON object");
    checkNoUnknownKeys(v, {"x", "y", "yaw_deg"}, vp);
    if (!o.vary_with.empty()) fail(vp, "the object rides along with '" + o.vary_with + "': no ranges of its own");
    ObjectVariation wide;
    if (v.contains("x")) wide.x = range(v.at("x"), vp + ".x", 1.0);
    if (v.contains("y")) wide.y = range(v.at("y"), vp + ".y", 1.0);
    if (v.contains("yaw_deg")) wide.yaw = range(v.at("yaw_deg"), vp + ".yaw_deg", kDeg);
    o.vary_wide = wide;
  }
  if (j.contains("joint")) {
    const json& jj = j.at("joint");
    const std::string jp = p + ".joint";
    checkNoUnknownKeys(jj, {"type", "parent", "anchor", "axis", "range_deg", "pitch", "at_deg"}, jp);
    ObjectJoint joint;
    const std::string type = text(required(jj, "type", jp), jp + ".type");
    if (type == "hinge") joint.type = ObjectJoint::Type::kHinge;
    else if (type == "screw") joint.type = ObjectJoint::Type::kScrew;
    else fail(jp + ".type", "'" + type + "' is not one of hinge, screw");
    joint.parent = text(required(jj, "parent", jp), jp + ".parent");
    if (joint.parent == o.body.id) fail(jp + ".parent", "an object cannot be jointed to itself");
    if (jj.contains("anchor")) {
      const auto a = numbers(jj.at("anchor"), jp + ".anchor", 3, 3);
      joint.anchor = Eigen::Vector3d(a[0], a[1], a[2]);
    }
    if (jj.contains("axis")) {
      const auto a = numbers(jj.at("axis"), jp + ".axis", 3, 3);
      const Eigen::Vector3d axis(a[0], a[1], a[2]);
      if (!(axis.norm() > 1e-9)) fail(jp + ".axis", "must not be the zero vector");
      joint.axis = axis.normalized();
    }
    if (jj.contains("range_deg")) joint.range = range(jj.at("range_deg"), jp + ".range_deg", kDeg);
    if (jj.contains("pitch")) {
      if (joint.type != ObjectJoint::Type::kScrew) fail(jp + ".pitch", "only a screw joint has a pitch");
      joint.pitch = number(jj.at("pitch"), jp + ".pitch");
      if (!(joint.pitch > 0.0)) fail(jp + ".pitch", "must be positive");
    }
    joint.at = joint.range[0];
    if (jj.contains("at_deg")) {
      if (joint.type != ObjectJoint::Type::kHinge) fail(jp + ".at_deg", "only a hinge has an angle in the file");
      joint.at = number(jj.at("at_deg"), jp + ".at_deg") * kDeg;
      if (joint.at < joint.range[0] - 1e-9 || joint.at > joint.range[1] + 1e-9)
        fail(jp + ".at_deg", "must be within range_deg");
    }
    o.joint = joint;
  }
  return o;
}

// "object" or "objects" (one of them): every name an object of the scene, no repeats.
std::vector<std::string> criterionObjects(const json& j, const std::string& p, const World& w) {
  const bool one = j.contains("object"), many = j.contains("objects");
  if (one == many) fail(p, "needs exactly one of 'object' and 'objects'");
  std::vector<std::string> names;
  if (one) {
    names.push_back(text(j.at("object"), p + ".object"));
    if (!w.find(names[0])) fail(p + ".object", "'" + names[0] + "' is not an object of the scene");
    return names;
  }
  const json& list = j.at("objects");
  if (!list.is_array() || list.empty()) fail(p + ".objects", "needs a list of at least one object name");
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string f = p + ".objects[" + std::to_string(i) + "]";
    const std::string n = text(list[i], f);
    if (!w.find(n)) fail(f, "'" + n + "' is not an object of the scene");
    if (std::find(names.begin(), names.end(), n) != names.end()) fail(f, "'" + n + "' is listed twice");
    names.push_back(n);
  }
  return names;
}

SuccessCriterion parseSuccess(const json& j, const World& w) {
  const std::string p = "success";
  if (!j.is_object()) fail(p, "must be a JSON object");
  checkNoUnknownKeys(j, {"object", "objects", "target", "position_tolerance", "yaw_tolerance_deg", "relation", "other",
                         "height", "min_turn_deg", "edge", "within", "radius", "above", "coverage"},
                     p);
  SuccessCriterion c;
  c.objects = criterionObjects(j, p, w);
  c.object = c.objects.front();
  const WorldObject* obj = w.find(c.object);
  const bool has_target = j.contains("target"), has_relation = j.contains("relation");
  if (has_target == has_relation) fail(p, "needs exactly one of 'target' and 'relation'");
  const std::string rel = has_relation ? text(j.at("relation"), p + ".relation") : "";
  auto only_for = [&](const char* key, const std::string& kinds) {
    if (j.contains(key)) fail(p + "." + key, "only with " + kinds);
  };
  if (rel != "on_top_of") only_for("min_turn_deg", "relation on_top_of");
  if (rel != "lifted") only_for("height", "relation lifted");
  if (rel != "at_edge") only_for("edge", "relation at_edge"), only_for("within", "relation at_edge");
  if (rel != "wiped")
    only_for("radius", "relation wiped"), only_for("above", "relation wiped"), only_for("coverage", "relation wiped");
  if (has_target && c.objects.size() > 1) fail(p + ".objects", "a target pose is for one object: use 'object'");
  if (has_target) {
    const json& t = j.at("target");
    const std::string tp = p + ".target";
    checkNoUnknownKeys(t, {"position", "yaw_deg", "relative_to"}, tp);
    c.kind = SuccessCriterion::Kind::kPose;
    if (t.contains("relative_to")) {
      c.other = text(t.at("relative_to"), tp + ".relative_to");
      if (c.other == "base") c.other.clear();
      else if (!w.find(c.other)) fail(tp + ".relative_to", "'" + c.other + "' is not an object of the scene");
    }
    const auto v = numbers(required(t, "position", tp), tp + ".position", 2, 3);
    if (v.size() == 2 && !c.other.empty())
      fail(tp + ".position", "a target relative to an object needs [x, y, z]");
    const double z = v.size() == 3 ? v[2] : tableTop(w.table) + halfHeight(obj->body);
    c.target = makePose(v[0], v[1], z, 0, 0, optionalNumber(t, "yaw_deg", tp, 0.0) * kDeg);
    c.position_tolerance = optionalNumber(j, "position_tolerance", p, 0.01);
    c.yaw_tolerance = optionalNumber(j, "yaw_tolerance_deg", p, 5.0) * kDeg;
    if (!(c.position_tolerance > 0.0)) fail(p + ".position_tolerance", "must be positive");
    if (!(c.yaw_tolerance > 0.0)) fail(p + ".yaw_tolerance_deg", "must be positive");
  } else if (rel == "stacked") {
    c.kind = SuccessCriterion::Kind::kStacked;
    only_for("other", "relations on_top_of and inside");
    if (c.objects.size() < 2) fail(p + ".objects", "a stack needs at least 2 objects");
  } else if (rel == "at_edge") {
    c.kind = SuccessCriterion::Kind::kAtEdge;
    only_for("other", "relations on_top_of and inside");
    if (c.objects.size() > 1) fail(p + ".objects", "at_edge is for one object: use 'object'");
    c.edge = text(required(j, "edge", p), p + ".edge");
    if (c.edge != "+x" && c.edge != "-x" && c.edge != "+y" && c.edge != "-y")
      fail(p + ".edge", "'" + c.edge + "' is not one of +x, -x, +y, -y");
    c.within = optionalNumber(j, "within", p, 0.02);
    if (!(c.within > 0.0)) fail(p + ".within", "must be positive");
  } else if (rel == "wiped") {
    c.kind = SuccessCriterion::Kind::kWiped;
    only_for("other", "relations on_top_of and inside");
    if (c.objects.size() > 1) fail(p + ".objects", "wiped is for one object: use 'object'");
    c.wipe_radius = optionalNumber(j, "radius", p, 0.03);
    c.wipe_above = optionalNumber(j, "above", p, 0.04);
    c.coverage = optionalNumber(j, "coverage", p, 0.9);
    if (!(c.wipe_radius > 0.0)) fail(p + ".radius", "must be positive");
    if (!(c.wipe_above > 0.0)) fail(p + ".above", "must be positive");
    if (!(c.coverage > 0.0 && c.coverage <= 1.0)) fail(p + ".coverage", "must be in (0, 1]");
  } else if (rel == "lifted") {
    c.kind = SuccessCriterion::Kind::kLifted;
    only_for("other", "relations on_top_of and inside");
    c.height = number(required(j, "height", p), p + ".height");
    if (!(c.height > 0.0)) fail(p + ".height", "must be positive");
  } else {
    if (rel == "on_top_of") c.kind = SuccessCriterion::Kind::kOnTopOf;
    else if (rel == "inside") c.kind = SuccessCriterion::Kind::kInside;
    else fail(p + ".relation", "'" + rel + "' is not one of on_top_of, inside, stacked, lifted, at_edge, wiped");
    if (c.kind == SuccessCriterion::Kind::kOnTopOf && c.objects.size() > 1)
      fail(p + ".objects", "on_top_of is for one object: use 'object' (or relation stacked)");
    c.other = text(required(j, "other", p), p + ".other");
    const WorldObject* other = w.find(c.other);
    if (!other) fail(p + ".other", "'" + c.other + "' is not an object of the scene");
    if (std::find(c.objects.begin(), c.objects.end(), c.other) != c.objects.end())
      fail(p + ".other", "must differ from the judged object(s)");
    if (c.kind == SuccessCriterion::Kind::kInside && other->body.shape != Shape::kCup &&
        other->body.shape != Shape::kBowl && other->body.shape != Shape::kBin)
      fail(p + ".other",
           "'" + c.other + "' is a " + other->body.kind + ": only cups, bowls, plates and bins hold things");
    if (j.contains("min_turn_deg")) {
      c.min_turn = number(j.at("min_turn_deg"), p + ".min_turn_deg") * kDeg;
      if (!(c.min_turn > 0.0)) fail(p + ".min_turn_deg", "must be positive");
    }
  }
  return c;
}

double footprintRadius(const SceneObject& o) { return 0.5 * std::hypot(o.size.x(), o.size.y()); }

// Whether a base-frame point's xy lies within the object's footprint (its box, or its
// circle for round shapes), shrunk by `margin`.
bool overFootprint(const SceneObject& o, const Eigen::Vector3d& p, double margin) {
  const Eigen::Vector3d local = o.pose.inverse() * p;
  if (o.shape == Shape::kBox || o.shape == Shape::kBin)
    return std::abs(local.x()) <= 0.5 * o.size.x() - margin && std::abs(local.y()) <= 0.5 * o.size.y() - margin;
  return std::hypot(local.x(), local.y()) <= 0.5 * o.size.x() - margin;
}

double tilt(const Pose& p) { return std::acos(std::clamp(p.linear().col(2).z(), -1.0, 1.0)); }

}  // namespace

const WorldObject* World::find(const std::string& n) const {
  for (const auto& o : objects)
    if (o.name() == n) return &o;
  return nullptr;
}
WorldObject* World::find(const std::string& n) {
  for (auto& o : objects)
    if (o.name() == n) return &o;
  return nullptr;
}

Scene World::scene() const {
  Scene s;
  s.table = table;
  for (const auto& o : objects) s.objects.push_back(o.body);
  return s;
}

double halfHeight(const SceneObject& o) {
  const Eigen::Matrix3d& R = o.pose.linear();
  // Extent of the oriented box along base z: sum of |R_zi| * half size_i.
  return 0.5 * (std::abs(R(2, 0)) * o.size.x() + std::abs(R(2, 1)) * o.size.y() + std::abs(R(2, 2)) * o.size.z());
}

Status parseWorld(const std::string& input, const std::string& name, World* world) {
  json j;
  try {
    j = json::parse(input);
  } catch (const json::exception& e) {
    // parse_error, and out_of_range for a number too large for a double (1e777).
    return Status::Error(name + ": not valid JSON (" + e.what() + ")");
  }
  try {
    World w;
    checkNoUnknownKeys(j, {"name", "needs_physics", "table", "objects", "success"}, "");
    w.name = j.contains("name") ? text(j.at("name"), "name") : name;
    if (j.contains("needs_physics")) w.needs_physics = text(j.at("needs_physics"), "needs_physics");
    const json& t = required(j, "table", "");
    checkNoUnknownKeys(t, {"center", "size", "yaw_deg", "thickness"}, "table");
    const auto c = numbers(required(t, "center", "table"), "table.center", 3, 3);
    w.table.pose = makePose(c[0], c[1], c[2], 0, 0, optionalNumber(t, "yaw_deg", "table", 0.0) * kDeg);
    if (t.contains("size")) {
      const auto s = numbers(t.at("size"), "table.size", 2, 2);
      if (!(s[0] > 0 && s[1] > 0)) fail("table.size", "needs 2 positive numbers");
      w.table.size = Eigen::Vector2d(s[0], s[1]);
    }
    w.table.thickness = optionalNumber(t, "thickness", "table", 0.03);
    if (!(w.table.thickness > 0.0)) fail("table.thickness", "must be positive");
    const json& objs = required(j, "objects", "");
    if (!objs.is_array() || objs.empty()) fail("objects", "needs a list of at least one object");
    for (std::size_t i = 0; i < objs.size(); ++i) {
      const std::string p = "objects[" + std::to_string(i) + "]";
      WorldObject o = parseObject(objs[i], p, w.table);
      if (w.find(o.name())) fail(p + ".name", "'" + o.name() + "' is used by an earlier object");
      w.objects.push_back(std::move(o));
    }
    // Names other objects refer to exist, and riding along does not go round in a circle.
    for (std::size_t i = 0; i < w.objects.size(); ++i) {
      const std::string p = "objects[" + std::to_string(i) + "]";
      const WorldObject& o = w.objects[i];
      if (!o.vary_with.empty() && !w.find(o.vary_with))
        fail(p + ".vary.with", "'" + o.vary_with + "' is not an object of the scene");
      if (o.joint && !w.find(o.joint->parent))
        fail(p + ".joint.parent", "'" + o.joint->parent + "' is not an object of the scene");
    }
    for (std::size_t i = 0; i < w.objects.size(); ++i) {
      std::string at = w.objects[i].vary_with;
      for (std::size_t hops = 0; !at.empty(); ++hops) {
        if (hops >= w.objects.size())
          fail("objects[" + std::to_string(i) + "].vary.with", "objects riding along with each other form a circle");
        at = w.find(at)->vary_with;
      }
    }
    if (j.contains("success")) w.success = parseSuccess(j.at("success"), w);
    *world = std::move(w);
  } catch (const FieldError& e) {
    return Status::Error(name + ": " + e.message);
  } catch (const json::exception& e) {
    return Status::Error(name + ": " + e.what());
  }
  return Status::Ok();
}

Status loadWorld(const std::string& path, World* world) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::Error("scene file '" + path + "': cannot be opened (missing or unreadable)");
  std::ostringstream bytes;
  bytes << in.rdbuf();
  if (in.bad()) return Status::Error("scene file '" + path + "': read error");
  std::string stem = path.substr(path.find_last_of('/') == std::string::npos ? 0 : path.find_last_of('/') + 1);
  Status s = parseWorld(bytes.str(), "scene file '" + path + "'", world);
  if (s.ok() && world->name == "scene file '" + path + "'") world->name = stem.substr(0, stem.rfind('.'));
  return s;
}

std::string datasetsDir() { return dataDir(DataKind::kDatasets); }

std::string defaultScenePath() { return datasetsDir() + "/scenes/tabletop.json"; }

namespace {

// The object an object rides along with in the end (itself when it rides with none).
const WorldObject& rootOf(const World& w, const WorldObject& o) {
  const WorldObject* at = &o;
  while (!at->vary_with.empty()) at = w.find(at->vary_with);
  return *at;
}

}  // namespace

Status varyWorld(const World& nominal, std::uint64_t seed, World* varied) {
  Rng rng(seed ^ 0x5eed5eedull);
  for (int attempt = 0; attempt < 200; ++attempt) {
    World w = nominal;
    // Each moving object's rigid change, new pose * old pose^-1; riders take their root's.
    std::vector<Pose> change(w.objects.size(), Pose::Identity());
    for (std::size_t i = 0; i < w.objects.size(); ++i) {
      WorldObject& o = w.objects[i];
      if (o.vary.none() || !o.vary_with.empty()) continue;
      const Pose offset_pose = makePose(rng.uniform(o.vary.x[0], o.vary.x[1]), rng.uniform(o.vary.y[0], o.vary.y[1]),
                                        0, 0, 0, 0);
      const double yaw = rng.uniform(o.vary.yaw[0], o.vary.yaw[1]);
      Pose p = offset_pose * o.body.pose;
      p.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * p.linear();
      change[i] = p * o.body.pose.inverse();
      o.body.pose = p;
    }
    std::vector<std::string> root(w.objects.size());
    std::vector<bool> moves(w.objects.size());
    for (std::size_t i = 0; i < w.objects.size(); ++i) {
      const WorldObject& r = rootOf(nominal, nominal.objects[i]);
      root[i] = r.name();
      moves[i] = !r.vary.none();
      if (!nominal.objects[i].vary_with.empty()) {
        const std::size_t ri = static_cast<std::size_t>(&r - nominal.objects.data());
        w.objects[i].body.pose = change[ri] * w.objects[i].body.pose;
      }
    }
    bool ok = true;
    const Pose table_inv = w.table.pose.inverse();
    for (std::size_t a = 0; a < w.objects.size() && ok; ++a) {
      const SceneObject& A = w.objects[a].body;
      const Eigen::Vector3d local = table_inv * A.pose.translation();
      const double r = footprintRadius(A);
      if (std::abs(local.x()) + r > 0.5 * w.table.size.x() || std::abs(local.y()) + r > 0.5 * w.table.size.y())
        ok = false;
      for (std::size_t b = a + 1; b < w.objects.size() && ok; ++b) {
        const SceneObject& B = w.objects[b].body;
        // Only objects that move may be pushed apart by resampling; nominal overlaps
        // (an object placed on another in the file, a lid riding on its pan) are kept
        // as the file says.
        if (!moves[a] && !moves[b]) continue;
        if (root[a] == root[b]) continue;
        const Eigen::Vector2d d = (A.pose.translation() - B.pose.translation()).head<2>();
        if (d.norm() < r + footprintRadius(B) + 0.01) ok = false;
      }
    }
    if (ok) {
      *varied = std::move(w);
      return Status::Ok();
    }
  }
  return Status::Error("scene '" + nominal.name +
                       "': no arrangement within the variation ranges keeps the objects apart and on the table (200 draws)");
}

World useWideVariation(const World& world) {
  World out = world;
  for (WorldObject& o : out.objects)
    if (o.vary_wide) o.vary = *o.vary_wide;
  return out;
}

double yawDifference(const SceneObject& object, const Pose& a, const Pose& b) {
  const Eigen::Vector3d xa = a.linear().col(0), xb = b.linear().col(0);
  double d = std::atan2(xb.y(), xb.x()) - std::atan2(xa.y(), xa.x());
  const int sym = object.yawSymmetry();
  if (sym == 0) return 0.0;
  const double period = 2.0 * M_PI / sym;
  d = std::fmod(d, period);
  if (d < 0) d += period;
  return std::min(d, period - d);
}

namespace {

// Whether `body` rests on `o` (on its top, or for a plate or bowl a little below its
// rim) or inside it (centre within its inner footprint, bottom below its rim).
bool restsOn(const SceneObject& body, const SceneObject& o) {
  const Eigen::Vector3d p = body.pose.translation();
  const double bottom = p.z() - halfHeight(body);
  const double top = o.pose.translation().z() + halfHeight(o);
  const double low = o.pose.translation().z() - halfHeight(o);
  return overFootprint(o, p, 0.0) && bottom <= top + 0.01 && bottom >= low - 0.01;
}

// For a stack: `body` rests on (or in) `o` and is the upper of the two. Two nested cups
// each stand within the other's footprint and height span, so restsOn() holds both ways
// round; the one inside sits on the other's floor, its bottom higher by the floor's
// thickness (at least the 2 mm the MuJoCo world gives any wall, mujoco_world/model.cpp), so
// half of that tells which is on top. Without it two nested cups counted as a stack on
// nothing while a third cup stood beside them (task 6, MuJoCo seed 1).
bool stacksOn(const SceneObject& body, const SceneObject& o) {
  const double bottom = body.pose.translation().z() - halfHeight(body);
  const double other_bottom = o.pose.translation().z() - halfHeight(o);
  return restsOn(body, o) && bottom > other_bottom + 0.001;
}

Status notUpright(const std::string& name, const SceneObject& body) {
  const double tilt_deg = tilt(body.pose) / kDeg;
  if (tilt_deg <= 10.0) return Status::Ok();
  std::ostringstream why;
  why.setf(std::ios::fixed);
  why.precision(0);
  why << name << " is not upright (tilted " << tilt_deg << " deg)";
  return Status::Error(why.str());
}

}  // namespace

namespace {

// kAtEdge: resting on the table top, centre over the table, and the footprint's extreme
// towards the edge within c.within of it. The footprint is the object's box turned by
// its yaw (its extent along a base axis: |cos| sx/2 + |sin| sy/2).
Status judgeAtEdge(const World& w, const SuccessCriterion& c, const SceneObject& body) {
  const Pose local = w.table.pose.inverse(Eigen::Isometry) * body.pose;
  const int axis = c.edge[1] == 'x' ? 0 : 1;
  const double sign = c.edge[0] == '+' ? 1.0 : -1.0;
  const Eigen::Matrix3d R = local.linear();
  const double extent = 0.5 * (std::abs(R(axis, 0)) * body.size.x() + std::abs(R(axis, 1)) * body.size.y());
  const double half = 0.5 * w.table.size[axis];
  const Eigen::Vector3d p = local.translation();
  std::ostringstream why;
  why.setf(std::ios::fixed);
  why.precision(3);
  const double bottom = p.z() - halfHeight(body);
  if (std::abs(bottom) > 0.01 || std::abs(p.x()) > 0.5 * w.table.size[0] || std::abs(p.y()) > 0.5 * w.table.size[1]) {
    why << c.object << " is not resting on the table (centre at " << p.x() << ", " << p.y() << ", bottom " << bottom
        << " m from the top, table frame)";
    return Status::Error(why.str());
  }
  const double gap = half - (sign * p[axis] + extent);  // > 0: short of the edge; < 0: over it
  if (std::abs(gap) <= c.within) return Status::Ok();
  why << c.object << "'s side is " << std::abs(gap) << " m " << (gap > 0 ? "short of" : "beyond") << " the table's "
      << c.edge << " edge (tolerance " << c.within << " m)";
  return Status::Error(why.str());
}

}  // namespace

Status judgeSuccess(const World& w, const SuccessCriterion& c) {
  std::vector<const WorldObject*> judged;
  for (const std::string& n : c.objects.empty() ? std::vector<std::string>{c.object} : c.objects) {
    const WorldObject* o = w.find(n);
    if (!o) return Status::Error("object '" + n + "' is not in the world");
    if (Status s = notUpright(n, o->body); !s) return s;
    judged.push_back(o);
  }
  std::ostringstream why;
  why.setf(std::ios::fixed);
  if (c.min_turn > 0.0) {
    const std::optional<JointState>& js = judged.front()->joint_state;
    if (!js || !judged.front()->joint || judged.front()->joint->type != ObjectJoint::Type::kScrew)
      return Status::Error("'" + c.object + "' must turn on its thread: the kinematic world cannot tell a round lid's " +
                           "turn (needs physics)");
    if (!js->engaged) return Status::Error(c.object + " is not on its thread");
    if (js->turned < c.min_turn - 1e-9) {
      why.precision(0);
      why << c.object << " turned " << js->turned / kDeg << " deg onto its thread, not " << c.min_turn / kDeg;
      return Status::Error(why.str());
    }
  }
  const double table_top = tableTop(w.table);
  if (c.kind == SuccessCriterion::Kind::kAtEdge) return judgeAtEdge(w, c, judged.front()->body);
  if (c.kind == SuccessCriterion::Kind::kWiped) {
    const double f = wipedFraction(*judged.front());
    if (f >= c.coverage) return Status::Ok();
    why.precision(0);
    why << 100.0 * f << "% of the top of " << c.object << " was wiped, not " << 100.0 * c.coverage << "%";
    return Status::Error(why.str());
  }
  if (c.kind == SuccessCriterion::Kind::kLifted) {
    for (const WorldObject* o : judged) {
      const double bottom = o->body.pose.translation().z() - halfHeight(o->body);
      if (bottom - table_top < c.height) {
        why.precision(3);
        why << o->name() << " is " << bottom - table_top << " m above the table, not lifted " << c.height << " m";
        return Status::Error(why.str());
      }
    }
    return Status::Ok();
  }
  if (c.kind == SuccessCriterion::Kind::kStacked) {
    // One stack: exactly one of them on the table, each other one on or in another of them.
    int on_table = 0;
    for (const WorldObject* o : judged) {
      bool on_other = false;
      for (const WorldObject* under : judged)
        if (under != o && stacksOn(o->body, under->body)) on_other = true;
      if (on_other) continue;
      const double bottom = o->body.pose.translation().z() - halfHeight(o->body);
      if (std::abs(bottom - table_top) > 0.01)
        return Status::Error(o->name() + " rests neither on the stack nor on the table");
      ++on_table;
    }
    if (on_table != 1) {
      why << on_table << " of the " << judged.size() << " objects stand on the table: not one stack";
      return Status::Error(why.str());
    }
    return Status::Ok();
  }
  const SceneObject& body = judged.front()->body;
  if (c.kind == SuccessCriterion::Kind::kPose) {
    Pose target = c.target;
    if (!c.other.empty()) {
      const WorldObject* other = w.find(c.other);
      if (!other) return Status::Error("object '" + c.other + "' is not in the world");
      target = other->body.pose * c.target;
    }
    const double dist = (body.pose.translation() - target.translation()).norm();
    const double dyaw = yawDifference(body, body.pose, target);
    if (dist <= c.position_tolerance && dyaw <= c.yaw_tolerance) return Status::Ok();
    why.precision(3);
    why << c.object << " is " << dist << " m and ";
    why.precision(1);
    why << dyaw / kDeg << " deg from its target (tolerances ";
    why.precision(3);
    why << c.position_tolerance << " m, ";
    why.precision(1);
    why << c.yaw_tolerance / kDeg << " deg)";
    return Status::Error(why.str());
  }
  const WorldObject* other = w.find(c.other);
  if (!other) return Status::Error("object '" + c.other + "' is not in the world");
  const SceneObject& o = other->body;
  if (c.kind == SuccessCriterion::Kind::kInside) {
    // Inside: every centre within the inner footprint and every bottom below the rim.
    const double other_top = o.pose.translation().z() + halfHeight(o);
    for (const WorldObject* j : judged) {
      if (!overFootprint(o, j->body.pose.translation(), o.wall))
        return Status::Error(j->name() + " is not inside " + c.other);
      if (j->body.pose.translation().z() - halfHeight(j->body) > other_top - 0.005)
        return Status::Error(j->name() + " is above " + c.other + "'s rim, not inside it");
    }
    return Status::Ok();
  }
  const Eigen::Vector3d p = body.pose.translation();
  const double bottom = p.z() - halfHeight(body);
  const double other_top = o.pose.translation().z() + halfHeight(o);
  const double other_bottom = o.pose.translation().z() - halfHeight(o);
  // On top of: centre over its footprint and bottom at (or, for a plate or bowl, below)
  // its rim.
  if (!overFootprint(o, p, 0.0)) return Status::Error(c.object + " is not over " + c.other);
  if (bottom > other_top + 0.01 || bottom < other_bottom - 0.01)
    return Status::Error(c.object + " is over " + c.other + " but not resting on it");
  return Status::Ok();
}

}  // namespace pbd::sim
