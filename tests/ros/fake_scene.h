// The tabletop the ROS tests' simulated head Kinect sees: two boxes on a table in front of
// the PR2 (shared by the fake PR2 node and the tests that check its landmarks).
#pragma once

#include "pbd/perception/cloud.h"
#include "pbd/sim/depth_camera.h"
#include "pbd/sim/pr2_camera.h"

namespace pbd::rostest {

inline sim::Scene fakeScene() {
  sim::Scene scene;
  scene.table.pose = makePose(0.75, 0, 0.72);
  sim::SceneObject a;
  a.id = "a";
  a.size = Eigen::Vector3d(0.12, 0.08, 0.10);
  a.pose = makePose(0.65, 0.15, 0.77, 0, 0, 0.3);
  sim::SceneObject b = a;
  b.id = "b";
  b.size = Eigen::Vector3d(0.10, 0.10, 0.06);
  b.pose = makePose(0.7, -0.2, 0.75, 0, 0, -0.5);
  scene.objects = {a, b};
  return scene;
}

// The scene from the PR2 head's default pose (pr2HeadKinectPose()), 320 x 240, Kinect noise.
inline perception::PointCloud fakeKinectCloud(std::uint64_t seed = 3) {
  sim::SimCamera camera;
  camera.width = 320, camera.height = 240, camera.fx = camera.fy = 262.5, camera.cx = 159.5, camera.cy = 119.5;
  const sim::DepthFrame f = sim::renderDepth(fakeScene(), sim::pr2HeadKinectPose(), camera, {}, seed);
  perception::PointCloud cloud;
  cloud.width = f.width;
  cloud.height = f.height;
  cloud.points = f.points;
  cloud.frame = "head_mount_kinect_rgb_optical_frame";
  return cloud;
}

}  // namespace pbd::rostest
