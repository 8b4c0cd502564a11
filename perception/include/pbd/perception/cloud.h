// pbd/perception/cloud.h -- point clouds in, point clouds out.
//
// A PointCloud is pbd's own, dependency-free cloud: positions (metres), optional
// packed colours and optional integer labels (the mOSD ground truth), kept in the
// sensor's organized layout when the file has one (width x height, row-major, missing
// returns as NaN). Readers never throw and never crash on bad input: they return a
// Status whose message names the file and the reason (missing, truncated, corrupt,
// unsupported).
//
// Formats: PCD v0.7 (DATA ascii, binary, binary_compressed; organized or not; any
// FIELDS that include x y z, optional rgb/rgba and label), PLY (ascii,
// binary_little_endian, binary_big_endian; vertex x y z [red green blue]), and a
// 16-bit depth image (PNG, millimetres) with pinhole intrinsics.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "pbd/core/camera.h"
#include "pbd/core/se3.h"
#include "pbd/core/status.h"

namespace pbd::perception {

struct PointCloud {
  // Organized clouds: width * height == points.size(), row-major; height == 1 otherwise.
  int width = 0;
  int height = 1;
  std::vector<Eigen::Vector3f> points;
  // 0x00RRGGBB per point, or empty.
  std::vector<std::uint32_t> rgb;
  // Per-point integer label (PCD field "label"), or empty.
  std::vector<std::uint32_t> labels;
  // Name of the frame the points are in (e.g. "head_mount_kinect_rgb_optical_frame",
  // "base_link"); informational.
  std::string frame;

  std::size_t size() const { return points.size(); }
  bool empty() const { return points.empty(); }
  bool organized() const { return height > 1; }
  // Number of points with finite x, y, z.
  std::size_t countFinite() const;
};

// The one intrinsics type of pbd (core/camera.h); defaults: Kinect v1 at 640x480.
using CameraIntrinsics = ::pbd::CameraIntrinsics;

// Reads one cloud; the format is chosen by extension (.pcd, .ply, .png). A .png needs
// `intrinsics` (a depth image alone is not a cloud); without it the Kinect v1 defaults
// are used. On error `cloud` is left empty.
Status loadCloud(const std::string& path, PointCloud* cloud,
                 const std::optional<CameraIntrinsics>& intrinsics = std::nullopt);
Status loadPcd(const std::string& path, PointCloud* cloud);
Status loadPly(const std::string& path, PointCloud* cloud);
Status loadDepthImage(const std::string& path, const CameraIntrinsics& intrinsics, PointCloud* cloud);
// Parses PCD bytes already in memory (`name` is used in messages).
Status parsePcd(const std::string& bytes, const std::string& name, PointCloud* cloud);

enum class PcdEncoding { kAscii, kBinary, kBinaryCompressed };
// Writes x y z [rgb] [label] with the cloud's width/height (organized clouds stay organized).
Status writePcd(const std::string& path, const PointCloud& cloud, PcdEncoding encoding = PcdEncoding::kBinary);
// Writes a 16-bit depth PNG (millimetres by intrinsics.depth_scale) from an organized cloud
// in the camera frame; missing points become 0.
Status writeDepthImage(const std::string& path, const PointCloud& cloud, const CameraIntrinsics& intrinsics);

// Returns `cloud` with every finite point mapped by `transform` (NaN stays NaN).
PointCloud transformCloud(const PointCloud& cloud, const Pose& transform, const std::string& new_frame);

// LZF (the PCD binary_compressed codec). Decompress returns false on corrupt input.
bool lzfDecompress(const std::uint8_t* in, std::size_t in_size, std::uint8_t* out, std::size_t out_size);
std::vector<std::uint8_t> lzfCompress(const std::uint8_t* in, std::size_t in_size);

}  // namespace pbd::perception
