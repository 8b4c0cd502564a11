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
//     "table": {                                   required
//       "center": [x, y, z],                       required: centre of the top surface
//       "size": [depth_x, width_y],                optional, default [0.8, 1.2]
//       "yaw_deg": 0,                              optional, default 0
//       "thickness": 0.03                          optional, default 0.03
//     },
//     "objects": [ {                               required, at least one, unique names
//       "name": "box",                             required, not "base"
//       "shape": "box",                            required: box | cylinder | cup | bowl | plate
//                                                  (a plate is a shallow bowl)
//       "size": [sx, sy, sz],                      required, positive; round shapes: [2r, 2r, h]
//       "wall": 0.004,                             optional (cups, bowls, plates), default 0.004
//       "position": [x, y] | [x, y, z],            required; [x, y] rests it on the table
//       "yaw_deg": 0,                              optional, default 0
//       "markers": [ {"id": 3, "face": "+z", "size": 0.04} ],
//                                                  optional AprilTag (tag36h11) stickers on the
//                                                  box faces +x -x +y -y +z; size default 0.04
//       "vary": {"x": [lo, hi], "y": [lo, hi], "yaw_deg": [lo, hi]}
//                                                  optional offsets a trial draws uniformly
//                                                  (default [0, 0] each)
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

struct WorldObject {
  // body.id is the object's name; body.kind the shape word of the file ("plate", ...).
  SceneObject body;
  std::vector<WorldMarker> markers;
  ObjectVariation vary;
  const std::string& name() const { return body.id; }
};

struct SuccessCriterion {
  enum class Kind { kPose, kOnTopOf, kInside };
  Kind kind = Kind::kPose;
  std::string object;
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

// datasets/scenes/tabletop.json of this checkout ($PBD_DATASETS_DIR/scenes/tabletop.json
// when set): the default scene.
std::string defaultScenePath();
// datasets/ of this checkout ($PBD_DATASETS_DIR when set).
std::string datasetsDir();

// One trial's scene: every object's nominal pose moved by offsets drawn from its
// ranges (same world and seed: same result). Objects must not overlap (footprint
// circles apart) nor leave the table: up to 200 draws, then an error saying so.
Status varyWorld(const World& nominal, std::uint64_t seed, World* varied);

// The smallest yaw difference between two poses, modulo the object's symmetry about
// its z axis (SceneObject::yawSymmetry; continuous symmetry gives 0).
double yawDifference(const SceneObject& object, const Pose& a, const Pose& b);

// Judges the final world by the criterion. OK when met; otherwise the message says by
// how much it was missed ("box is 0.034 m and 2.1 deg from its target").
Status judgeSuccess(const World& final_world, const SuccessCriterion& criterion);

// The height of the object's lowest point above its origin, along base z: half the
// extent of its bounding box along the world vertical.
double halfHeight(const SceneObject& object);

}  // namespace pbd::sim
