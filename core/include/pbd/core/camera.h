// pbd/core/camera.h -- pinhole camera intrinsics, the one type every module uses
// (perception reads and writes them, sim renders with them).
#pragma once

#include <string>
#include <vector>

namespace pbd {

// Defaults: the Kinect v1 (and the PR2's head Kinect) at 640x480 as registered by
// OpenNI, f = 525 px, centre (319.5, 239.5), no distortion: the values ROS' openni
// driver publishes for an uncalibrated Kinect.
struct CameraIntrinsics {
  int width = 640;
  int height = 480;
  double fx = 525.0;
  double fy = 525.0;
  double cx = 319.5;
  double cy = 239.5;
  // OpenCV order (k1, k2, p1, p2[, k3[, k4, k5, k6[, s1..s4[, tx, ty]]]]); empty = none.
  std::vector<double> distortion;
  // Depth image units per metre: 1000 for the millimetre PNGs Kinect drivers write.
  double depth_scale = 1000.0;

  // Positive size, positive finite focal lengths, finite centre, 0/4/5/8/12/14 finite
  // distortion coefficients, positive finite depth scale. `why` names the problem.
  bool IsValid(std::string* why) const;
  bool hasDistortion() const;
};

}  // namespace pbd
