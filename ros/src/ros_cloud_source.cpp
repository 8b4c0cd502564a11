#include "pbd/ros/ros_cloud_source.h"

#include <ros/ros.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>

#include "pbd/core/option_check.h"
#include "pbd/perception/segmentation.h"
#include "pbd/ros/bag.h"
#include "pointcloud2.h"

namespace pbd::ros {

bool RosCloudSourceOptions::IsValid(std::string* error) const {
  if (topic.empty()) return optionInvalid(error, "topic is empty");
  if (base_frame.empty()) return optionInvalid(error, "base_frame is empty");
  if (!(cloud_timeout > 0 && std::isfinite(cloud_timeout))) return optionInvalid(error, "cloud_timeout must be > 0 s");
  if (!(transform_timeout > 0 && std::isfinite(transform_timeout)))
    return optionInvalid(error, "transform_timeout must be > 0 s");
  return true;
}

struct RosCloudSource::Impl {
  RosCloudSourceOptions options;
  std::unique_ptr<::ros::NodeHandle> nh;
  ::ros::Subscriber sub;
  std::unique_ptr<tf2_ros::Buffer> tf;
  std::unique_ptr<tf2_ros::TransformListener> listener;
  std::mutex mutex;
  std::condition_variable arrived;
  sensor_msgs::PointCloud2::ConstPtr latest;
  std::uint64_t count = 0;
};

RosCloudSource::RosCloudSource(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
RosCloudSource::~RosCloudSource() = default;

Status RosCloudSource::create(const RosCloudSourceOptions& options, std::unique_ptr<RosCloudSource>* out) {
  std::string error;
  if (!options.IsValid(&error)) return Status::Error("ROS cloud source options: " + error);
  if (!::ros::isInitialized() || !::ros::isStarted())
    return Status::Error("ROS cloud source: the ROS node is not running (connect the RosRobot first)");
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  impl->nh = std::make_unique<::ros::NodeHandle>();
  impl->tf = std::make_unique<tf2_ros::Buffer>();
  impl->listener = std::make_unique<tf2_ros::TransformListener>(*impl->tf, *impl->nh);
  Impl* raw = impl.get();
  impl->sub = impl->nh->subscribe<sensor_msgs::PointCloud2>(options.topic, 1,
                                                            [raw](const sensor_msgs::PointCloud2::ConstPtr& m) {
                                                              std::lock_guard<std::mutex> lock(raw->mutex);
                                                              raw->latest = m;
                                                              ++raw->count;
                                                              raw->arrived.notify_all();
                                                            });
  out->reset(new RosCloudSource(std::move(impl)));
  return Status::Ok();
}

Status RosCloudSource::perceive(std::vector<Landmark>* landmarks) {
  landmarks->clear();
  sensor_msgs::PointCloud2::ConstPtr msg;
  {
    std::unique_lock<std::mutex> lock(impl_->mutex);
    const std::uint64_t seen = impl_->count;
    if (!impl_->arrived.wait_for(lock, std::chrono::duration<double>(impl_->options.cloud_timeout),
                                 [&] { return impl_->count > seen; }))
      return Status::Error("no point cloud on " + impl_->options.topic + " within " +
                           std::to_string(impl_->options.cloud_timeout) + " s (is the head camera running?)");
    msg = impl_->latest;
  }
  geometry_msgs::TransformStamped t;
  try {
    t = impl_->tf->lookupTransform(impl_->options.base_frame, msg->header.frame_id, msg->header.stamp,
                                   ::ros::Duration(impl_->options.transform_timeout));
  } catch (const std::exception& e) {
    return Status::Error("no transform from " + msg->header.frame_id + " to " + impl_->options.base_frame + " (" +
                         e.what() + ")");
  }
  const auto& tr = t.transform.translation;
  const auto& rq = t.transform.rotation;
  Pose T_base_cloud = Pose::Identity();
  T_base_cloud.translation() = Eigen::Vector3d(tr.x, tr.y, tr.z);
  T_base_cloud.linear() = Eigen::Quaterniond(rq.w, rq.x, rq.y, rq.z).normalized().toRotationMatrix();
  perception::PointCloud cloud;
  if (Status s = pointCloudFromMessage(*msg, impl_->options.topic, &cloud); !s) return s;
  perception::SegmentationResult r = perception::segmentTabletop(cloud, T_base_cloud, {}, impl_->options.topic);
  if (!r.status) return r.status;
  for (const auto& o : r.objects) landmarks->push_back(o.landmark);
  return Status::Ok();
}

}  // namespace pbd::ros
