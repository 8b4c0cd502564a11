// pbd/perception/image.h -- plain image containers and their file I/O.
//
// Public headers speak Eigen and the standard library only (DESIGN.md): OpenCV
// stays inside perception/src. These structs are what the marker detector, the
// simulated camera and the command line exchange.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pbd/core/status.h"

namespace pbd::perception {

// An 8-bit image, row-major, channels interleaved (1 = grey, 3 = RGB).
struct Image {
  int width = 0;
  int height = 0;
  int channels = 1;
  std::vector<std::uint8_t> data;  // width * height * channels bytes

  bool empty() const { return width <= 0 || height <= 0 || data.empty(); }
  std::uint8_t at(int x, int y, int c = 0) const {
    return data[(static_cast<std::size_t>(y) * width + x) * channels + c];
  }
};

// A depth image registered to a colour image (same pixel grid), row-major, metres
// along the optical axis (z, not range); 0 marks a pixel without a measurement.
struct DepthImage {
  int width = 0;
  int height = 0;
  std::vector<float> depth_m;  // width * height values

  bool empty() const { return width <= 0 || height <= 0 || depth_m.empty(); }
  float at(int x, int y) const { return depth_m[static_cast<std::size_t>(y) * width + x]; }
};

// Reads any image OpenCV can decode (PNG, JPG, PGM, ...). `grey` converts to one
// channel (ITU-R BT.601 luma, OpenCV's conversion), otherwise colour images come
// back as 3-channel RGB. Errors name the file and the reason.
Status readImage(const std::string& path, bool grey, Image* image);
// Writes PNG (or whatever the extension says) through OpenCV.
Status writeImage(const std::string& path, const Image& image);

// Depth as a 16-bit PNG in millimetres (the Kinect/OpenNI convention; 0 = no data).
Status readDepthPng(const std::string& path, DepthImage* depth);
// Rounds to whole millimetres; values outside [0, 65.535] m are written as 0.
Status writeDepthPng(const std::string& path, const DepthImage& depth);

// Luma of an RGB image (BT.601 weights), or a copy of a grey one.
Image toGrey(const Image& image);

}  // namespace pbd::perception
