// apps/serve_world.h -- the world `pbd serve` shows and lets people rearrange.
//
// The server treats the world (the table and the objects on it) as a provider of a
// JSON snapshot and one "move object" call, so that the simulated world of sim/
// (branch `world`) or a real robot's perception can be plugged in without changing
// the server or the GUI. The provider also perceives: its LandmarkSource is what the
// session's RECORD OBJECT POSES and EXECUTE ACTION see (paper Sec. II-D step 1).
//
// Snapshot document (what GET /api/state returns under "world"; the GUI draws it):
//   { "frame": "base_link",
//     "table": { "pose": <pose>, "size": [x, y, z] },        // pose = centre of the top surface
//     "objects": [ { "name": "box 1", "pose": <pose>, "size": [x, y, z] }, ... ] }
// <pose> is { "position": [x, y, z], "orientation": {"x","y","z","w"} } as in
// docs/json-format.md; object poses are box centres in base_link, size is the full box
// extent along the object's own axes (metres).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "pbd/core/robot.h"
#include "pbd/core/se3.h"
#include "pbd/core/status.h"

namespace pbd::serve {

class WorldProvider {
 public:
  virtual ~WorldProvider() = default;
  // The snapshot document above, one line of JSON. Thread-safe.
  virtual std::string snapshotJson() const = 0;
  // Moves the object called `name` to `pose` (its centre, base_link). An error Status
  // naming the object when there is none of that name or the pose is not allowed
  // (not rigid, not above the table); nothing moves then. Thread-safe.
  virtual Status moveObject(const std::string& name, const Pose& pose) = 0;
  // What the robot perceives of this world now.
  virtual LandmarkSource& landmarkSource() = 0;
  // Empty when objects may be moved from the page (a simulated world); otherwise why not
  // (a real robot's table: people move the objects), the message of the 409 that
  // /api/world/move and /api/world/shuffle answer.
  virtual std::string rearrangeRefusal() const { return {}; }
  // A new situation drawn from the scene's own variation ranges (what `pbd trial` draws:
  // each object's ranges about its pose in the scene file, no overlaps, on the table):
  // the objects that move and their new poses, and a sentence saying what moved. Draws
  // are deterministic in `seed`. Nothing moves here; the caller moves them. An error
  // when the world has no ranges or no draw fits. Default: refused with
  // rearrangeRefusal() (or "this world has no variation ranges").
  virtual Status drawSituation(std::uint64_t seed, std::vector<std::pair<std::string, Pose>>* poses,
                               std::string* sentence) const;
  // Whether the scene's success criterion holds now, for a world that knows one (a
  // simulated scene with "success"): OK, or an error saying by how much it is missed.
  // nullopt when there is no criterion to judge (a real table). Default: nullopt.
  virtual std::optional<Status> judgeSuccessNow() const { return std::nullopt; }
};

inline Status WorldProvider::drawSituation(std::uint64_t, std::vector<std::pair<std::string, Pose>>*,
                                           std::string*) const {
  const std::string why = rearrangeRefusal();
  return Status::Error(why.empty() ? "this world has no variation ranges" : why);
}

}  // namespace pbd::serve
