// Depth images <-> organized clouds. OpenCV is used only here (PNG codec).
#include <cmath>
#include <filesystem>
#include <limits>
#include <opencv2/imgcodecs.hpp>

#include "pbd/perception/cloud.h"

namespace pbd::perception {

Status loadDepthImage(const std::string& path, const CameraIntrinsics& k, PointCloud* cloud) {
  *cloud = PointCloud();
  std::string why;
  if (!k.IsValid(&why)) return Status::Error("cannot read depth image '" + path + "': bad intrinsics: " + why);
  if (!std::filesystem::exists(path)) return Status::Error("cannot read depth image '" + path + "': file not found");
  cv::Mat img;
  try {
    img = cv::imread(path, cv::IMREAD_ANYDEPTH);
  } catch (const cv::Exception& e) {
    return Status::Error("cannot read depth image '" + path + "': " + e.what());
  }
  if (img.empty()) return Status::Error("cannot read depth image '" + path + "': not a readable image (corrupt or truncated?)");
  if (img.type() != CV_16UC1)
    return Status::Error("cannot read depth image '" + path + "': expected a 16-bit single-channel image (depth in mm)");
  if (img.cols != k.width || img.rows != k.height)
    return Status::Error("cannot read depth image '" + path + "': image is " + std::to_string(img.cols) + "x" +
                         std::to_string(img.rows) + " but the intrinsics are for " + std::to_string(k.width) + "x" +
                         std::to_string(k.height));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  cloud->width = img.cols;
  cloud->height = img.rows;
  cloud->frame = "camera";
  cloud->points.resize(static_cast<std::size_t>(img.cols) * img.rows);
  for (int v = 0; v < img.rows; ++v) {
    const auto* row = img.ptr<std::uint16_t>(v);
    for (int u = 0; u < img.cols; ++u) {
      const std::uint16_t d = row[u];
      auto& p = cloud->points[static_cast<std::size_t>(v) * img.cols + u];
      if (d == 0) {
        p = Eigen::Vector3f(nan, nan, nan);
        continue;
      }
      const double z = d / k.depth_scale;
      p = Eigen::Vector3f(static_cast<float>((u - k.cx) * z / k.fx), static_cast<float>((v - k.cy) * z / k.fy),
                          static_cast<float>(z));
    }
  }
  return Status::Ok();
}

Status writeDepthImage(const std::string& path, const PointCloud& cloud, const CameraIntrinsics& k) {
  if (!cloud.organized() || cloud.width != k.width || cloud.height != k.height)
    return Status::Error("cannot write depth image '" + path + "': cloud is not organized at the intrinsics' size");
  cv::Mat img(cloud.height, cloud.width, CV_16UC1, cv::Scalar(0));
  for (int v = 0; v < cloud.height; ++v)
    for (int u = 0; u < cloud.width; ++u) {
      const auto& p = cloud.points[static_cast<std::size_t>(v) * cloud.width + u];
      if (!std::isfinite(p.z()) || p.z() <= 0) continue;
      const double d = std::round(p.z() * k.depth_scale);
      if (d > 0 && d < 65536) img.at<std::uint16_t>(v, u) = static_cast<std::uint16_t>(d);
    }
  try {
    if (!cv::imwrite(path, img)) return Status::Error("cannot write depth image '" + path + "'");
  } catch (const cv::Exception& e) {
    return Status::Error("cannot write depth image '" + path + "': " + e.what());
  }
  return Status::Ok();
}

}  // namespace pbd::perception

#include "pbd/perception/svg.h"

namespace pbd::perception {

Status writeSegmentationImage(const std::string& path, const PointCloud& cloud, const SegmentationResult& r) {
  if (!cloud.organized()) return Status::Error("cannot write '" + path + "': the cloud is not organized");
  if (r.point_class.size() != cloud.size()) return Status::Error("cannot write '" + path + "': no segmentation");
  static const int kColors[10][3] = {{31, 119, 180}, {255, 127, 14}, {44, 160, 44},  {214, 39, 40},  {148, 103, 189},
                                     {140, 86, 75},  {227, 119, 194}, {127, 127, 127}, {188, 189, 34}, {23, 190, 207}};
  cv::Mat img(cloud.height, cloud.width, CV_8UC3, cv::Scalar(0, 0, 0));
  for (int v = 0; v < cloud.height; ++v)
    for (int u = 0; u < cloud.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * cloud.width + u;
      int rr = 0, gg = 0, bb = 0;
      if (!cloud.rgb.empty()) {
        rr = (cloud.rgb[i] >> 16) & 255, gg = (cloud.rgb[i] >> 8) & 255, bb = cloud.rgb[i] & 255;
      } else if (std::isfinite(cloud.points[i].z())) {
        rr = gg = bb = 160;
      }
      const int c = r.point_class[i];
      if (c == SegmentationResult::kTablePoint) {
        rr = (rr + 222) / 2, gg = (gg + 184) / 2, bb = bb / 2;
      } else if (c >= 0) {
        rr = kColors[c % 10][0], gg = kColors[c % 10][1], bb = kColors[c % 10][2];
      }
      img.at<cv::Vec3b>(v, u) = cv::Vec3b(static_cast<unsigned char>(bb), static_cast<unsigned char>(gg),
                                          static_cast<unsigned char>(rr));
    }
  try {
    if (!cv::imwrite(path, img)) return Status::Error("cannot write '" + path + "'");
  } catch (const cv::Exception& e) {
    return Status::Error("cannot write '" + path + "': " + e.what());
  }
  return Status::Ok();
}

}  // namespace pbd::perception
