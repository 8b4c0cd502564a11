// The MuJoCo model builder: a World, the options and the hands' poses -> MJCF text
// (what the model holds is described in pbd/sim/mujoco_world.h). Pure: it touches no
// MuJoCo state and needs no MuJoCo library, so its output can be checked alone
// (tests/sim/mujoco_model_test.cpp). Internal to pbd::sim.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "mujoco_world/arm_links.h"
#include "pbd/core/se3.h"
#include "pbd/core/status.h"
#include "pbd/sim/mujoco_world.h"
#include "pbd/sim/world.h"

namespace pbd::sim::mujoco {

// The names in the generated model: the contract between the builder and the code that
// looks the ids up (physics.cpp).
//   - object i of the world: its body and joint "o<i>" (a free joint, or a hinged
//     object's hinge); its geoms "o<i>", "o<i>#k" (the boxes of a round solid),
//     "o<i>:bottom", "o<i>:bottom#k" (a container's bottom, k < 6), "o<i>:wall<k>",
//     "o<i>:handle";
//   - a threaded object i: the nut body "o<i>:nut" with its joints "o<i>:turn" (hinge)
//     and "o<i>:advance" (slide), the joint equality "o<i>:thread" and the nut-lid weld
//     "o<i>:on" (inactive in the model);
//   - arm tag t (kArmTag: "r" for the right arm, "l" the left): the mocap body
//     "mocap_t", the hand body and its free joint "hand_t", the palm geom "palm_t", the
//     fingers "lf_t" (at +y) and "rf_t", each a body, a slide joint, a geom and a
//     position actuator of that name;
//   - arm link shape k (ArmLinks::shapes[k]): the mocap body "arm<k>" and its geom
//     "arm<k>:<arm tag>:<link>" (e.g. "arm3:r:r_upper_arm_link");
//   - the static geoms "floor" and "table".
// Who touches whom (MuJoCo's contype/conaffinity bits, a contact when either geom's
// contype shares a bit with the other's conaffinity): objects, the table and the floor
// have contype 1, conaffinity 3; the hands 1 and 1; the arm links 2 and 0. So the arm
// links touch objects, the table and the floor, but not the hands (the wrist's disc sits
// inside the palm, the forearm meets the hand at the wrist) nor each other (neighbouring
// links overlap at their joints by construction).
inline constexpr const char* kArmTag[2] = {"r", "l"};
inline constexpr std::size_t kLeftFinger = 0, kRightFinger = 1;
std::string objectName(std::size_t index);
// The index i of the world's object `name` (which must be one of them).
std::size_t objectIndex(const World& world, const std::string& name);

// A lid that unscrewed this far past its thread's start (rad, ~6 deg: 0.06 mm of travel
// at a 4 mm pitch) is off the thread; the gap to catching it again (angle >= lo) keeps
// the two from alternating while the hand holds the lid at the start. The model's turn
// joint reaches 5 x this below the start.
inline constexpr double kThreadRelease = 0.1;

// Where a screw's thread starts (the lid's origin at angle 0), in the parent's frame, z
// along the axis: the pose of the nut body "o<i>:nut" in its parent.
Pose threadStart(const ObjectJoint& joint);

// The arm link shapes in the model and where they are (parallel vectors); empty when the
// arms do not collide (MujocoWorldOptions::arm_contact off).
struct ArmLinks {
  std::vector<ArmLinkShape> shapes;
  std::vector<Pose> poses;
};

// The MJCF text of `world` with the hands (mocap and hand bodies) at `hand_poses`
// (indexed by Arm), the fingers per `options` and the arm links of `arm`. Error (naming the scene and the
// object, *xml untouched) when a joint's parent is not an object of the scene or has a
// joint itself (the model has one level of joints). The options are assumed valid
// (MujocoWorldOptions::IsValid).
Status buildModelXml(const World& world, const MujocoWorldOptions& options, const std::array<Pose, 2>& hand_poses,
                     const ArmLinks& arm, std::string* xml);
// "arm<k>", the mocap body of arm link shape k.
std::string armLinkName(std::size_t k);

}  // namespace pbd::sim::mujoco
