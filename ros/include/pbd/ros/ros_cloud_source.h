// pbd/ros/ros_cloud_source.h -- the landmarks the PR2's head Kinect sees, over ROS 1.
//
// perceive() takes the next sensor_msgs/PointCloud2 on `topic` (the one that arrives after
// the call, so the landmarks are of the scene now), looks up its frame in base_link with
// tf2 at the cloud's stamp, and segments it with perception's tabletop segmentation (paper
// Sec. III-A: one object landmark per cluster on the table). Needs a connected RosRobot in
// the process (the ROS node it started).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "pbd/core/robot.h"
#include "pbd/core/status.h"

namespace pbd::ros {

struct RosCloudSourceOptions {
  // The PR2 head Kinect's registered cloud. Default "/head_mount_kinect/depth_registered/points".
  std::string topic = "/head_mount_kinect/depth_registered/points";
  // The frame landmarks are expressed in. Default "base_link".
  std::string base_frame = "base_link";
  // How long perceive() waits for a cloud, and then for its transform, s. Defaults 3 and 1.
  double cloud_timeout = 3.0;
  double transform_timeout = 1.0;
  bool IsValid(std::string* error) const;
};

class RosCloudSource : public LandmarkSource {
 public:
  // Subscribes; errors when ROS is not initialized (connect a RosRobot first) or the options are bad.
  static Status create(const RosCloudSourceOptions& options, std::unique_ptr<RosCloudSource>* out);
  ~RosCloudSource() override;
  // Errors name the topic (no cloud in time), the frames (no transform) or say why
  // segmentation failed (no table plane, ...).
  Status perceive(std::vector<Landmark>* landmarks) override;

 private:
  struct Impl;
  explicit RosCloudSource(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace pbd::ros
