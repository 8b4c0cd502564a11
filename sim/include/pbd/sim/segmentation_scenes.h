// pbd/sim/segmentation_scenes.h -- generated tabletop scenes of the arrangements a
// tabletop segmentation gets wrong, for `pbd dataset segmentation` and the
// segmentation's tests (ground truth exact: each pixel's surface is known).
//
// The failure classes are those seen on recorded cluttered tables (the Object
// Segmentation Database's "stacked", "occluded" and "complex" scenes, Richtsfeld et al.,
// IROS 2012): objects merged with a neighbour they touch or stand on, objects split where
// a face is seen nearly edge-on. One class per scene:
//   - kStacked: a pile of 2-3 boxes and cylinders, each standing on the one below, and
//     one object standing apart;
//   - kTouching: a row of 2-4 boxes and cylinders touching (gaps of 0-2 mm), boxes with
//     their faces flush along the row, and one object standing apart;
//   - kOccluded: 2-3 objects one behind the other as the sensor sees them, each behind
//     one hidden for 15-70% of its unoccluded pixels (so still there to be found);
//   - kGrazing: one box turned so that one of its visible sides is seen at 72-84 deg
//     incidence (the Kinect drops a rising share of returns past 70 deg, depth_camera.h);
//   - kCluttered: 9 everyday objects (the catalogue's items that fit in a hand: sponge,
//     bottle, cup, block, jar, bowl, each scaled by 0.8-1.2, and boxes and cylinders)
//     packed close together: each 0.5-3 cm from the nearest one already placed.
// Objects are primitives sized like household items (boxes 4-25 cm, cylinders 5-14 cm
// across). The robot stands at base_link's origin; the table (0.8 x 1.2 m, top at
// 0.68-0.80 m) is centred 0.75 m in front; the head is aimed at the scene's centre
// from a torso height drawn in [0.05, 0.30] m.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pbd/sim/depth_camera.h"
#include "pbd/sim/pr2_camera.h"

namespace pbd::sim {

enum class SegmentationClass { kStacked, kTouching, kOccluded, kGrazing, kCluttered };
inline constexpr int kSegmentationClasses = 5;
// "stacked", "touching", "occluded", "grazing", "cluttered".
const char* toString(SegmentationClass c);

struct SegmentationScene {
  std::string name;  // "<class>_<nnn>", e.g. "stacked_004"
  SegmentationClass kind = SegmentationClass::kStacked;
  Scene scene;  // in base_link
  HeadState head;
  Pose T_base_camera = Pose::Identity();
  std::uint64_t render_seed = 0;
};

// `per_class` scenes of each class (the first four classes interleaved: stacked,
// touching, occluded, grazing, stacked, ...; then the cluttered scenes, drawn from a
// stream of their own so that the other classes' scenes of a seed are the same as before
// the cluttered class existed), from `seed` (same seed: same scenes). Occluded scenes are
// drawn until their visibility holds (noise-free renders of each object alone and in
// the scene; at most 50 draws, else the last draw is kept).
std::vector<SegmentationScene> planSegmentationScenes(std::uint64_t seed, int per_class);

}  // namespace pbd::sim
