// pbd/core/mirror.h -- an action mirrored through the robot's sagittal plane, so that
// the other arm does what the demonstrated one did (the paper's Sec. VI-B4 limit).
//
// The sagittal plane is the base frame's x-z plane (y = 0; base_link's y points to the
// robot's left). The reflection S = diag(1, -1, 1) maps a point p to S p, but a frame
// reflected that way is left-handed: its columns S r_x, S r_y, S r_z have det -1, so it
// is no gripper pose. The PR2 gripper is itself symmetric about its own x-z plane (the
// fingers close along its y axis), so the mirrored gripper is the reflected frame with
// its y axis turned back: R' = S R S, a proper rotation (det(S)^2 det(R) = +1), and
// the whole pose is T' = S T S (S as a 4x4 with the translation row untouched). The
// same conjugation applies in every frame: for a pose relative to a landmark,
// (S phi S)^-1 (S T S) = S (phi^-1 T) S, so mirroring the landmarks and the relative
// poses together is mirroring the absolute demonstration.
#pragma once

#include <vector>

#include "pbd/core/action.h"
#include "pbd/core/se3.h"

namespace pbd {

// S T S: the pose mirrored through the x-z plane of the frame it is expressed in,
// a proper rigid transform.
Pose mirrorPose(const Pose& pose);

// The arm that is not `arm`.
Arm otherArm(Arm arm);

struct MirrorOptions {
  // Per joint of an arm chain, the factor that turns one arm's joint position into the
  // mirrored other arm's (+1 or -1). Empty (default): the mirrored arm states keep no
  // joints (they only seed IK). pbd::execution gives the PR2's.
  std::vector<double> joint_signs;
};

// The action with the two arms' roles swapped and every pose mirrored: each step's
// right arm state becomes the left one's and back, with mirrorPose applied to its
// relative pose, the landmarks' poses mirrored (their boxes are unchanged; their model
// points, in their own frame, reflected in y) and the joints mapped by joint_signs
// (or dropped). Free dimensions keep their names: the reflection maps each coordinate
// axis onto itself. A one-arm action becomes the same task done by the other arm; a
// bimanual one, the task with the arms' roles exchanged. One exception keeps what the
// action does to the world: a base-frame step after the arm grasped something (closed its
// gripper at a landmark), up to its next step at a landmark with the gripper open, is a
// place in the world for the object (where task 11 puts the pan's lid), not a posture of
// the arm: the other arm takes that step's pose as demonstrated (its joints dropped), so the
// object goes where it was shown, not to the mirror of that place (not while the other arm
// holds the same object: two hands on one object stay mirrored). mirrorAction(mirrorAction(a))
// equals a (joints too when every sign is +-1 and no step is such a place).
Action mirrorAction(const Action& action, const MirrorOptions& options = {});

}  // namespace pbd
