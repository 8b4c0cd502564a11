#include "pbd/ros/bag.h"

#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/PointCloud2.h>

#include <algorithm>
#include <set>

#include "bag_structure.h"
#include "pointcloud2.h"

namespace pbd::ros {

Status listBagCloudTopics(const std::string& path, std::vector<std::string>* topics) {
  topics->clear();
  if (Status s = checkBagStructure(path); !s) return s;
  try {
    // Constructed, then opened: when open() throws, the Bag's destructor still runs and
    // frees the connections it read (the opening constructor leaked them: fuzz_rosbag).
    rosbag::Bag bag;
    bag.open(path, rosbag::bagmode::Read);
    rosbag::View view(bag);
    std::set<std::string> seen;
    for (const rosbag::ConnectionInfo* info : view.getConnections())
      if (info->datatype == "sensor_msgs/PointCloud2") seen.insert(info->topic);
    topics->assign(seen.begin(), seen.end());
  } catch (const std::exception& e) {
    return Status::Error(path + ": not a readable rosbag (" + e.what() + ")");
  }
  return Status::Ok();
}

Status readBagCloud(const std::string& path, const BagCloudOptions& options, perception::PointCloud* cloud) {
  *cloud = perception::PointCloud();
  if (options.index < 0) return Status::Error("bag message index must be >= 0");
  std::vector<std::string> topics;
  if (Status s = listBagCloudTopics(path, &topics); !s) return s;
  std::string topic = options.topic;
  auto joined = [&] {
    std::string out;
    for (const auto& t : topics) out += (out.empty() ? "" : ", ") + t;
    return out.empty() ? std::string("none") : out;
  };
  if (topic.empty()) {
    if (topics.size() != 1)
      return Status::Error(path + ": " + std::to_string(topics.size()) + " PointCloud2 topics (" + joined() +
                           "); choose one with --topic");
    topic = topics.front();
  } else if (std::find(topics.begin(), topics.end(), topic) == topics.end()) {
    return Status::Error(path + ": no PointCloud2 messages on " + topic + " (PointCloud2 topics: " + joined() + ")");
  }
  try {
    rosbag::Bag bag;  // as in listBagCloudTopics
    bag.open(path, rosbag::bagmode::Read);
    rosbag::View view(bag, rosbag::TopicQuery(topic));
    int k = 0;
    for (const rosbag::MessageInstance& m : view) {
      if (k++ != options.index) continue;
      sensor_msgs::PointCloud2::ConstPtr msg = m.instantiate<sensor_msgs::PointCloud2>();
      if (!msg) return Status::Error(path + ": message on " + topic + " is not a sensor_msgs/PointCloud2");
      Status s = pointCloudFromMessage(*msg, path + " (" + topic + ")", cloud);
      if (!s) *cloud = perception::PointCloud();
      return s;
    }
    return Status::Error(path + ": " + topic + " has " + std::to_string(k) + " message(s); index " +
                         std::to_string(options.index) + " asked");
  } catch (const std::exception& e) {
    *cloud = perception::PointCloud();
    return Status::Error(path + ": reading " + topic + " failed (" + e.what() + ")");
  }
}

Status writeBagCloud(const std::string& path, const std::string& topic, const perception::PointCloud& cloud,
                     double stamp) {
  if (cloud.size() != static_cast<std::size_t>(cloud.width) * static_cast<std::size_t>(cloud.height))
    return Status::Error("cloud size does not match width x height");
  const sensor_msgs::PointCloud2 msg = messageFromPointCloud(cloud, ::ros::Time(stamp));
  try {
    rosbag::Bag bag(path, rosbag::bagmode::Write);
    bag.write(topic, msg.header.stamp, msg);
    bag.close();
  } catch (const std::exception& e) {
    return Status::Error(path + ": writing the bag failed (" + e.what() + ")");
  }
  return Status::Ok();
}

}  // namespace pbd::ros
