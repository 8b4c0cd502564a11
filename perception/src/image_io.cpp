// Image file I/O through OpenCV's imgcodecs (kept out of the public headers).
#include <cmath>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "pbd/perception/image.h"

namespace pbd::perception {
namespace {

Status checkReadable(const std::string& path, const char* what) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    return Status::Error(std::string(what) + " '" + path + "': no such file");
  if (std::filesystem::is_directory(path, ec))
    return Status::Error(std::string(what) + " '" + path + "': is a directory, not an image file");
  return Status::Ok();
}

}  // namespace

Status readImage(const std::string& path, bool grey, Image* image) {
  if (Status s = checkReadable(path, "image"); !s) return s;
  cv::Mat m;
  try {
    m = cv::imread(path, grey ? cv::IMREAD_GRAYSCALE : cv::IMREAD_COLOR);
  } catch (const cv::Exception& e) {
    return Status::Error("image '" + path + "': cannot be decoded: " + e.what());
  }
  if (m.empty()) return Status::Error("image '" + path + "': cannot be decoded (not an image OpenCV can read)");
  if (!grey) cv::cvtColor(m, m, cv::COLOR_BGR2RGB);
  Image out;
  out.width = m.cols;
  out.height = m.rows;
  out.channels = m.channels();
  out.data.resize(static_cast<std::size_t>(m.cols) * m.rows * m.channels());
  for (int y = 0; y < m.rows; ++y)
    std::copy(m.ptr<std::uint8_t>(y), m.ptr<std::uint8_t>(y) + m.cols * m.channels(),
              out.data.begin() + static_cast<std::ptrdiff_t>(y) * m.cols * m.channels());
  *image = std::move(out);
  return Status::Ok();
}

Status writeImage(const std::string& path, const Image& image) {
  if (image.empty() || (image.channels != 1 && image.channels != 3) ||
      image.data.size() != static_cast<std::size_t>(image.width) * image.height * image.channels)
    return Status::Error("image for '" + path + "': empty or inconsistent size");
  cv::Mat m(image.height, image.width, image.channels == 1 ? CV_8UC1 : CV_8UC3,
            const_cast<std::uint8_t*>(image.data.data()));
  cv::Mat bgr;
  if (image.channels == 3) cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);
  try {
    if (!cv::imwrite(path, image.channels == 3 ? bgr : m))
      return Status::Error("image '" + path + "': cannot be written");
  } catch (const cv::Exception& e) {
    return Status::Error("image '" + path + "': cannot be written: " + e.what());
  }
  return Status::Ok();
}

Status readDepthPng(const std::string& path, DepthImage* depth) {
  if (Status s = checkReadable(path, "depth image"); !s) return s;
  cv::Mat m;
  try {
    m = cv::imread(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_GRAYSCALE);
  } catch (const cv::Exception& e) {
    return Status::Error("depth image '" + path + "': cannot be decoded: " + e.what());
  }
  if (m.empty()) return Status::Error("depth image '" + path + "': cannot be decoded");
  if (m.type() != CV_16UC1)
    return Status::Error("depth image '" + path +
                         "': expected a 16-bit single-channel PNG in millimetres, got another pixel type");
  DepthImage out;
  out.width = m.cols;
  out.height = m.rows;
  out.depth_m.resize(static_cast<std::size_t>(m.cols) * m.rows);
  for (int y = 0; y < m.rows; ++y) {
    const auto* row = m.ptr<std::uint16_t>(y);
    for (int x = 0; x < m.cols; ++x) out.depth_m[static_cast<std::size_t>(y) * m.cols + x] = row[x] * 0.001f;
  }
  *depth = std::move(out);
  return Status::Ok();
}

Status writeDepthPng(const std::string& path, const DepthImage& depth) {
  if (depth.empty() || depth.depth_m.size() != static_cast<std::size_t>(depth.width) * depth.height)
    return Status::Error("depth image for '" + path + "': empty or inconsistent size");
  cv::Mat m(depth.height, depth.width, CV_16UC1);
  for (int y = 0; y < depth.height; ++y) {
    auto* row = m.ptr<std::uint16_t>(y);
    for (int x = 0; x < depth.width; ++x) {
      const double mm = std::round(depth.at(x, y) * 1000.0);
      row[x] = (std::isfinite(mm) && mm > 0.0 && mm <= 65535.0) ? static_cast<std::uint16_t>(mm) : 0;
    }
  }
  try {
    if (!cv::imwrite(path, m)) return Status::Error("depth image '" + path + "': cannot be written");
  } catch (const cv::Exception& e) {
    return Status::Error("depth image '" + path + "': cannot be written: " + e.what());
  }
  return Status::Ok();
}

Image toGrey(const Image& image) {
  if (image.channels == 1) return image;
  Image out;
  out.width = image.width;
  out.height = image.height;
  out.channels = 1;
  cv::Mat in(image.height, image.width, CV_8UC(image.channels), const_cast<std::uint8_t*>(image.data.data()));
  cv::Mat g;
  cv::cvtColor(in, g, image.channels == 4 ? cv::COLOR_RGBA2GRAY : cv::COLOR_RGB2GRAY);
  out.data.assign(g.data, g.data + static_cast<std::size_t>(g.total()));
  return out;
}

}  // namespace pbd::perception
