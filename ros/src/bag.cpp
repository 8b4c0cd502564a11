#include "pbd/ros/bag.h"

#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/PointCloud2.h>

#include <algorithm>
#include <cstring>
#include <limits>
#include <set>

namespace pbd::ros {
namespace {

const sensor_msgs::PointField* findField(const sensor_msgs::PointCloud2& msg, const std::string& name) {
  for (const auto& f : msg.fields)
    if (f.name == name) return &f;
  return nullptr;
}

Status fromMessage(const sensor_msgs::PointCloud2& msg, const std::string& where, perception::PointCloud* cloud) {
  if (msg.is_bigendian) return Status::Error(where + ": big-endian PointCloud2 is not supported");
  const sensor_msgs::PointField* axes[3] = {findField(msg, "x"), findField(msg, "y"), findField(msg, "z")};
  for (int a = 0; a < 3; ++a)
    if (!axes[a] || axes[a]->datatype != sensor_msgs::PointField::FLOAT32)
      return Status::Error(where + ": PointCloud2 needs float32 fields x, y and z");
  const sensor_msgs::PointField* rgb = findField(msg, "rgb");
  if (!rgb) rgb = findField(msg, "rgba");
  if (rgb && rgb->datatype != sensor_msgs::PointField::FLOAT32 && rgb->datatype != sensor_msgs::PointField::UINT32)
    rgb = nullptr;  // a colour encoding we do not read: points without colour
  const std::size_t n = static_cast<std::size_t>(msg.width) * msg.height;
  for (const auto* f : {axes[0], axes[1], axes[2], rgb})
    if (f && f->offset + 4 > msg.point_step) return Status::Error(where + ": a field lies beyond point_step");
  if (msg.row_step < static_cast<std::size_t>(msg.width) * msg.point_step ||
      msg.data.size() < static_cast<std::size_t>(msg.row_step) * msg.height)
    return Status::Error(where + ": PointCloud2 data is shorter than height x row_step (truncated message)");
  cloud->points.resize(n);
  cloud->rgb.clear();
  if (rgb) cloud->rgb.resize(n);
  cloud->labels.clear();
  for (std::uint32_t r = 0; r < msg.height; ++r)
    for (std::uint32_t c = 0; c < msg.width; ++c) {
      const std::uint8_t* p = msg.data.data() + static_cast<std::size_t>(r) * msg.row_step +
                              static_cast<std::size_t>(c) * msg.point_step;
      const std::size_t i = static_cast<std::size_t>(r) * msg.width + c;
      for (int a = 0; a < 3; ++a) std::memcpy(&cloud->points[i][a], p + axes[a]->offset, 4);
      if (rgb) {
        std::uint32_t v;
        std::memcpy(&v, p + rgb->offset, 4);  // PCL packs rgb as the float's bits
        cloud->rgb[i] = v & 0x00FFFFFFu;
      }
    }
  cloud->width = static_cast<int>(msg.width);
  cloud->height = static_cast<int>(msg.height);
  cloud->frame = msg.header.frame_id;
  return Status::Ok();
}

}  // namespace

Status listBagCloudTopics(const std::string& path, std::vector<std::string>* topics) {
  topics->clear();
  try {
    rosbag::Bag bag(path, rosbag::bagmode::Read);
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
    rosbag::Bag bag(path, rosbag::bagmode::Read);
    rosbag::View view(bag, rosbag::TopicQuery(topic));
    int k = 0;
    for (const rosbag::MessageInstance& m : view) {
      if (k++ != options.index) continue;
      sensor_msgs::PointCloud2::ConstPtr msg = m.instantiate<sensor_msgs::PointCloud2>();
      if (!msg) return Status::Error(path + ": message on " + topic + " is not a sensor_msgs/PointCloud2");
      Status s = fromMessage(*msg, path + " (" + topic + ")", cloud);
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
  sensor_msgs::PointCloud2 msg;
  msg.header.stamp = ::ros::Time(stamp);
  msg.header.frame_id = cloud.frame;
  msg.width = static_cast<std::uint32_t>(cloud.width);
  msg.height = static_cast<std::uint32_t>(cloud.height);
  const bool color = cloud.rgb.size() == cloud.size() && !cloud.rgb.empty();
  const char* names[4] = {"x", "y", "z", "rgb"};
  for (int f = 0; f < (color ? 4 : 3); ++f) {
    sensor_msgs::PointField field;
    field.name = names[f];
    field.offset = static_cast<std::uint32_t>(4 * f);
    field.datatype = sensor_msgs::PointField::FLOAT32;
    field.count = 1;
    msg.fields.push_back(field);
  }
  msg.point_step = color ? 16 : 12;
  msg.row_step = msg.point_step * msg.width;
  msg.is_bigendian = false;
  msg.is_dense = cloud.countFinite() == cloud.size();
  msg.data.resize(static_cast<std::size_t>(msg.row_step) * msg.height);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    std::uint8_t* p = msg.data.data() + i * msg.point_step;
    std::memcpy(p, cloud.points[i].data(), 12);
    if (color) std::memcpy(p + 12, &cloud.rgb[i], 4);
  }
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
