// pbd/ros/bag.h -- point clouds (sensor_msgs/PointCloud2) in and out of rosbag files.
//
// Recorded data: `pbd perceive --bag FILE [--topic T]` reads the cloud a PR2 recorded. The
// fields read are float32 x, y, z and, when present, rgb (float32 or uint32 packed
// 0x00RRGGBB); organized clouds keep width x height. Errors name the file and the topic.
#pragma once

#include <string>
#include <vector>

#include "pbd/core/status.h"
#include "pbd/perception/cloud.h"

namespace pbd::ros {

struct BagCloudOptions {
  // The PointCloud2 topic to read; empty: the bag's only PointCloud2 topic (an error
  // naming them when there are several). Default empty.
  std::string topic;
  // Which message of the topic, 0 = the first. Default 0.
  int index = 0;
};

// Reads one PointCloud2 message from `path` into `cloud` (frame = the message's frame_id).
Status readBagCloud(const std::string& path, const BagCloudOptions& options, perception::PointCloud* cloud);

// The PointCloud2 topics in `path` (for messages and --topic help).
Status listBagCloudTopics(const std::string& path, std::vector<std::string>* topics);

// Writes `cloud` as one PointCloud2 message on `topic` (x, y, z float32, rgb when the cloud
// has colours) at time `stamp` (s); creates or overwrites `path`.
Status writeBagCloud(const std::string& path, const std::string& topic, const perception::PointCloud& cloud,
                     double stamp = 1.0);

}  // namespace pbd::ros
