// pbd/sim/world.h -- the simulated world: a table with named objects, loaded from a
// scene file, with the variation ranges and the success criterion of a trial.
//
// The paper's test protocol (Alexandrova et al. 2014, Sec. IV) demonstrates an action
// once and then executes it after the objects were moved and turned; a scene file
// says where the objects start, how far a trial may move and turn each of them, and
// when the task counts as done (`pbd trial`).
//
// Scene file (JSON). Units: metres and degrees; poses in base_link (x forward, z up).
//   {
//     "name": "tabletop",                          optional, default: the file's stem
//     "needs_physics": "why",                      optional: the task cannot be done by the
//                                                  kinematic world's rules (sim_world.h), only
//                                                  by a contact-physics world; the reason
//     "table": {                                   required
//       "center": [x, y, z],                       required: centre of the top surface
//       "size": [depth_x, width_y],                optional, default [0.8, 1.2]
//       "yaw_deg": 0,                              optional, default 0
//       "thickness": 0.03                          optional, default 0.03
//     },
//     "objects": [ {                               required, at least one, unique names
//       "name": "box",                             required, not "base"
//       "shape": "box",                            required: box | cylinder | cup | bowl | plate
//                                                  | bin (a plate is a shallow bowl; a bin is an
//                                                  open box: floor and four walls)
//       "size": [sx, sy, sz],                      required, positive; round shapes: [2r, 2r, h]
//       "wall": 0.004,                             optional (cups, bowls, plates, bins), default 0.004
//       "position": [x, y] | [x, y, z],            required; [x, y] rests it on the table
//       "yaw_deg": 0,                              optional, default 0
//       "roll_deg": 0, "pitch_deg": 0,             optional tilt (R = Rz(yaw) Ry(pitch) Rx(roll)),
//                                                  default 0: e.g. an open lunchbox lid
//       "joint": {"type": "hinge" | "screw",       optional: how the object is attached to
//                 "parent": "lunchbox",            another one (for a physics world; the
//                 "anchor": [x, y, z],             kinematic world keeps objects free). anchor:
//                 "axis": [x, y, z],               a point of the axis, axis: its direction,
//                 "range_deg": [lo, hi],           both in the parent's frame; range: the
//                 "pitch": 0.004,                  joint's travel (default [0, 360]); pitch:
//                 "at_deg": 0},                    screws only, m per turn (default 0.004);
//                                                  at_deg: hinges only, the hinge's angle in
//                                                  the file's pose (default: range lo).
//                                                  A hinge's angle turns the object about
//                                                  the axis (right hand). A screw is a
//                                                  right-hand thread: its angle is how far
//                                                  the object has turned onto it (clockwise
//                                                  looking down the axis at the parent);
//                                                  anchor: where the object's origin is when
//                                                  seated (angle hi), its z along the axis;
//                                                  at angle a the origin is pitch (hi-a)/2pi
//                                                  out along the axis; below lo it is free
//       "handle": {"size": [sx, sy, sz], "offset": [x, y, z]},
//                                                  optional knob or handle outside the body
//                                                  (a pan lid's knob), a box; offset in the
//                                                  object's frame, default: on the middle of
//                                                  the top face. Grippers may grasp it.
//       "markers": [ {"id": 3, "face": "+z", "size": 0.04} ],
//                                                  optional AprilTag (tag36h11) stickers on the
//                                                  box faces +x -x +y -y +z; size default 0.04
//       "vary": {"x": [lo, hi], "y": [lo, hi], "yaw_deg": [lo, hi]} | {"with": "pan"}
//                                                  optional offsets a trial draws uniformly
//                                                  (default [0, 0] each); "with": the object
//                                                  rides along with another (a lid on its pan:
//                                                  it keeps its pose relative to that object)
//       "vary_wide": {"x": [lo, hi], "y": [lo, hi], "yaw_deg": [lo, hi]}
//                                                  optional wider ranges, as a person testing
//                                                  an action sets objects across the table
//                                                  (`pbd benchmark tasks --protocol wide`;
//                                                  useWideVariation); not for riders
//     } ],
//     "success": {                                 optional (needed by `pbd trial`)
//       "object": "box",                           required: the object the task moves
//       one of:
//       "target": {"position": [x, y] | [x, y, z], "yaw_deg": 0, "relative_to": "base"},
//           the object's final pose; [x, y] = resting on the table; relative_to names
//           an object (its final pose) or "base" (default);
//           with "position_tolerance" (m, default 0.01) and "yaw_tolerance_deg" (default 5;
//           yaw compared modulo the object's symmetry)
//       "relation": "on_top_of" | "inside", "other": "plate"
//           ("objects": [...] instead of "object": all of them inside the other);
//           with "min_turn_deg": the object must also have turned that much about its own
//           z axis since the start (a lid screwed on: judged only by a physics world)
//       "relation": "stacked", "objects": ["cup 1", "cup 2", ...]
//           all of them in one stack wherever it is: each but the lowest rests on top of
//           or inside another one of the list, the lowest on the table
//       "relation": "at_edge", "edge": "+x" | "-x" | "+y" | "-y", "within": 0.02
//           the object resting on the table (bottom at the top, centre over it) with its
//           footprint's extreme towards that edge of the table (base_link axes) within
//           `within` m of the edge, inside or beyond it (a box pushed to the edge)
//       "relation": "wiped", "radius": 0.03, "above": 0.04, "coverage": 0.9
//           at least `coverage` of the object's top passed over by a tool point within
//           `radius` (m, horizontally) and at most `above` (m) over the top (wiping.h;
//           the kinematic world only)
//       "relation": "lifted", "height": 0.1 ("object" or "objects")
//           every object's bottom at least `height` (m) above the table top and upright
//           (a tray lifted with both arms, a plate picked up)
//     }
//   }
// Errors name the file and the field ("tabletop.json: objects[1].size: needs 3 positive numbers").
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "pbd/core/se3.h"
#include "pbd/core/status.h"
#include "pbd/sim/depth_camera.h"

namespace pbd::sim {

// An AprilTag sticker on one face of an object's bounding box (its centre).
struct WorldMarker {
  int id = 0;
  std::string face = "+z";  // +x -x +y -y +z
  double size = 0.04;       // edge of the black square, m
};

// Offsets a trial adds to an object's nominal pose, drawn uniformly in [lo, hi].
struct ObjectVariation {
  Eigen::Vector2d x = Eigen::Vector2d::Zero();    // m
  Eigen::Vector2d y = Eigen::Vector2d::Zero();    // m
  Eigen::Vector2d yaw = Eigen::Vector2d::Zero();  // rad
  bool none() const { return x.isZero() && y.isZero() && yaw.isZero(); }
};

// How an object is attached to another (a lunchbox lid's hinge, a lid's thread). The
// kinematic world keeps every object free; a physics world models these as joints.
struct ObjectJoint {
  enum class Type { kHinge, kScrew };
  Type type = Type::kHinge;
  std::string parent;
  Eigen::Vector3d anchor = Eigen::Vector3d::Zero();  // in the parent's frame, m
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();   // unit, in the parent's frame
  Eigen::Vector2d range = Eigen::Vector2d(0.0, 2.0 * 3.14159265358979323846);  // rad
  double pitch = 0.004;  // screws: m of travel per turn
  double at = 0.0;       // hinges: the angle in the file's pose, rad (within range)
};

// A joint's state as a physics world simulates it (MujocoWorld::world()); the kinematic
// world reports none.
struct JointState {
  // Hinge: its angle; screw: how far the object has turned onto the thread (rad).
  double position = 0.0;
  // Screw: whether the object is on the thread (false: it came off or never went on).
  bool engaged = true;
  // Screw: the net turn onto the thread since the world was set, rad (tightening > 0).
  double turned = 0.0;
};

struct WorldObject {
  // body.id is the object's name; body.kind the shape word of the file ("plate", ...).
  SceneObject body;
  std::vector<WorldMarker> markers;
  ObjectVariation vary;
  // The scene's "vary_wide" ranges, when it has them (useWideVariation).
  std::optional<ObjectVariation> vary_wide;
  // Not empty: the object rides along with that one in a variation ("vary": {"with": ...}).
  std::string vary_with;
  std::optional<ObjectJoint> joint;
  // Set by a physics world for an object with a joint (see JointState).
  std::optional<JointState> joint_state;
  // "wiped" scenes: the cells of its top the tool point passed over (wiping.h), empty
  // before the first mark.
  std::vector<std::uint8_t> wiped;
  const std::string& name() const { return body.id; }
};

struct SuccessCriterion {
  enum class Kind { kPose, kOnTopOf, kInside, kStacked, kLifted, kAtEdge, kWiped };
  Kind kind = Kind::kPose;
  // The object the task moves (the first of `objects` when several are given).
  std::string object;
  // Every object judged (at least `object`); kStacked: the cups of the stack.
  std::vector<std::string> objects;
  // kLifted: how far above the table top every object's bottom must be, m.
  double height = 0.0;
  // kAtEdge: the table edge ("+x", "-x", "+y", "-y") and how near it, m.
  std::string edge;
  double within = 0.02;
  // kWiped: the tool's reach across (m), how far above the top it wipes (m), and the
  // fraction of the top to cover.
  double wipe_radius = 0.03;
  double wipe_above = 0.04;
  double coverage = 0.9;
  // kOnTopOf: the turn about its z the object must have made since the start, rad
  // (0 = none asked). Only a physics world tracks a round lid's turn: judgeSuccess
  // judges it from the object's JointState (a screw's net turn onto its thread, the lid
  // still on it) and refuses without one.
  double min_turn = 0.0;
  // kPose: the target pose of `object` (z up), in base_link or relative to `other`'s final
  // pose when `other` is not empty.
  Pose target = Pose::Identity();
  double position_tolerance = 0.01;
  double yaw_tolerance = 5.0 * 3.14159265358979323846 / 180.0;
  // kPose: the frame of the target (empty = base_link); relations: the other object.
  std::string other;
};

struct World {
  std::string name;
  // Not empty: the task needs a contact-physics world; why (the scene's "needs_physics").
  std::string needs_physics;
  Table table;
  std::vector<WorldObject> objects;
  std::optional<SuccessCriterion> success;

  // nullptr when there is no object called `name`.
  const WorldObject* find(const std::string& name) const;
  WorldObject* find(const std::string& name);
  // The depth camera's view of it (table, objects, floor).
  Scene scene() const;
};

// Reads a scene file (schema above). `world` is untouched on error.
Status loadWorld(const std::string& path, World* world);
// Parses scene JSON text; `name` (usually the file name) is used in messages.
Status parseWorld(const std::string& text, const std::string& name, World* world);

// <datasets>/scenes/tabletop.json: the default scene.
std::string defaultScenePath();
// pbd's datasets/ folder: pbd::dataDir(DataKind::kDatasets) (core/data_dir.h: $PBD_DATASETS_DIR,
// the install's share/pbd/datasets, the checkout).
std::string datasetsDir();

// One trial's scene: every object's nominal pose moved by offsets drawn from its
// ranges (same world and seed: same result). Objects must not overlap (footprint
// circles apart) nor leave the table: up to 200 draws, then an error saying so.
Status varyWorld(const World& nominal, std::uint64_t seed, World* varied);

// The world with every object's "vary_wide" ranges in place of its "vary" ones (objects
// without wide ranges keep theirs).
World useWideVariation(const World& world);

// The smallest yaw difference between two poses, modulo the object's symmetry about
// its z axis (SceneObject::yawSymmetry; continuous symmetry gives 0).
double yawDifference(const SceneObject& object, const Pose& a, const Pose& b);

// Judges the final world by the criterion. OK when met; otherwise the message says by
// how much it was missed ("box is 0.034 m and 2.1 deg from its target"). A criterion
// with min_turn cannot be judged from poses alone: it needs the object's joint_state
// (a physics world's), else an error saying so.
Status judgeSuccess(const World& final_world, const SuccessCriterion& criterion);

// The height of the object's lowest point above its origin, along base z: half the
// extent of its bounding box along the world vertical.
double halfHeight(const SceneObject& object);

}  // namespace pbd::sim
