// pbd/sim/object_scenes.h -- tabletop scenes of the paper's objects, for generated
// evaluation sets with ground truth (pbd dataset objects).
//
// A set is made of groups. A group is one table with 4 objects drawn from the
// catalogue; it is seen in `kArrangements` object arrangements (the objects moved and
// turned on the table, as between a demonstration and an execution) times
// `kViewpoints` robot viewpoints (base displaced and turned, torso height, head aimed at
// the objects). View 0 of a group (arrangement 0, viewpoint 0) is its demonstration.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pbd/sim/depth_camera.h"
#include "pbd/sim/pr2_camera.h"

namespace pbd::sim {

// The paper's objects (Alexandrova et al. 2014, Sec. IV) as primitives, with typical
// sizes of such household items (m).
struct CatalogueItem {
  std::string kind;
  Shape shape;
  Eigen::Vector3d size;
  double wall = 0.004;
};
const std::vector<CatalogueItem>& objectCatalogue();

inline constexpr int kArrangements = 3;
inline constexpr int kViewpoints = 4;
inline constexpr int kObjectsPerGroup = 4;

struct PlannedView {
  std::string name;  // "view_0007"
  int group = 0, arrangement = 0, viewpoint = 0;
  Scene scene;          // in base_link of this view
  HeadState head;
  Pose T_world_base = Pose::Identity();  // where the robot stood (world = table frame)
  Pose T_base_camera = Pose::Identity();
  std::uint64_t render_seed = 0;
};

// `views` views from `seed` (same seed: same plan). Objects keep their id across the
// views of their group.
std::vector<PlannedView> planObjectViews(std::uint64_t seed, int views);

// Head pan/tilt that aim the head Kinect's optical axis at `target` (base_link).
HeadState aimHead(const Eigen::Vector3d& target, double torso_lift);

}  // namespace pbd::sim
