// pbd/sim/pr2_camera.h -- where the PR2's head Kinect looks from.
//
// Until pbd ships its own PR2 description (robots/), the head camera's extrinsics are
// these constants, read off the expanded description in
// ../shared/data/pr2_description/expanded/pr2_kinect1.urdf (PR2/pr2_common):
//   base_link -> torso_lift_link       xyz (-0.05, 0, 0.739675) + torso lift along z (0..0.33 m)
//   torso_lift_link -> head_pan_link   xyz (-0.01707, 0, 0.38145), revolute about z (pan)
//   head_pan_link -> head_tilt_link    xyz (0.068, 0, 0), revolute about y (tilt, + looks down)
//   head_tilt_link -> head_plate_frame xyz (0.0232, 0, 0.0645)
//   head_plate_frame -> head_mount_link xyz (-0.138, 0, 0.091)
//   head_mount_link -> head_mount_kinect_ir_link xyz (-0.032267, 0.0125, 0.136453)
//   head_mount_kinect_ir_link -> head_mount_kinect_rgb_link xyz (0, -0.03, 0)
//   head_mount_kinect_rgb_link -> head_mount_kinect_rgb_optical_frame rpy (-pi/2, 0, -pi/2)
#pragma once

#include "pbd/core/se3.h"

namespace pbd::sim {

struct HeadState {
  double torso_lift = 0.2;  // m, torso_lift_joint in [0, 0.33]
  double pan = 0.0;         // rad, head_pan_joint
  double tilt = 0.8;        // rad, head_tilt_joint (+ down) in [-0.47, 1.40]
};

// T_base_camera: the head_mount_kinect_rgb_optical_frame in base_link (z forward,
// x right, y down in the image).
Pose pr2HeadKinectPose(const HeadState& head = {});

// The PR2 head's default pose for tabletop work in pbd (torso 0.2 m, no pan, tilt 0.8
// rad looks at a 0.75 m table ~0.7 m in front of the base).
inline constexpr double kDefaultTorsoLift = 0.2;
inline constexpr double kDefaultHeadTilt = 0.8;

}  // namespace pbd::sim
