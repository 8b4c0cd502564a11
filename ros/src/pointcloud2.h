// Private to pbd::ros: sensor_msgs/PointCloud2 -> perception::PointCloud (bag input and the
// live head camera share it).
#pragma once

#include <sensor_msgs/PointCloud2.h>

#include <cstring>
#include <string>

#include "pbd/core/status.h"
#include "pbd/perception/cloud.h"

namespace pbd::ros {
namespace detail {
inline const sensor_msgs::PointField* findField(const sensor_msgs::PointCloud2& msg, const std::string& name) {
  for (const auto& f : msg.fields)
    if (f.name == name) return &f;
  return nullptr;
}

}  // namespace detail

// Reads float32 x, y, z (and rgb when float32/uint32); `where` names the source in errors.
inline Status pointCloudFromMessage(const sensor_msgs::PointCloud2& msg, const std::string& where, perception::PointCloud* cloud) {
  if (msg.is_bigendian) return Status::Error(where + ": big-endian PointCloud2 is not supported");
  const sensor_msgs::PointField* axes[3] = {detail::findField(msg, "x"), detail::findField(msg, "y"), detail::findField(msg, "z")};
  for (int a = 0; a < 3; ++a)
    if (!axes[a] || axes[a]->datatype != sensor_msgs::PointField::FLOAT32)
      return Status::Error(where + ": PointCloud2 needs float32 fields x, y and z");
  const sensor_msgs::PointField* rgb = detail::findField(msg, "rgb");
  if (!rgb) rgb = detail::findField(msg, "rgba");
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

// x, y, z float32 and rgb (float32 bits of 0x00RRGGBB) when the cloud has colours; organized
// clouds keep width x height. The caller checks size == width * height.
inline sensor_msgs::PointCloud2 messageFromPointCloud(const perception::PointCloud& cloud, ::ros::Time stamp) {
  sensor_msgs::PointCloud2 msg;
  msg.header.stamp = stamp;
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
  return msg;
}

}  // namespace pbd::ros
