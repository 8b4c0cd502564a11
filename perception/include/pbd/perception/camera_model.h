// pbd/perception/camera_model.h -- pinhole camera intrinsics with lens distortion.
//
// The file formats (see loadIntrinsics):
//
// JSON (pbd's own, written by `pbd dataset markers`):
//   { "width": 640, "height": 480, "fx": 525.0, "fy": 525.0, "cx": 319.5, "cy": 239.5,
//     "distortion": [k1, k2, p1, p2, k3] }
//   "distortion" is optional (default: none) and uses OpenCV's / ROS's "plumb_bob" order;
//   4, 5, 8, 12 or 14 coefficients are accepted (OpenCV's models).
//
// YAML: a ROS camera_info calibration file (camera_calibration's output), of which
//   image_width, image_height, camera_matrix.data (9 values, row-major K) and
//   distortion_coefficients.data are read; other keys are ignored.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "pbd/core/camera.h"
#include "pbd/core/status.h"

namespace pbd::perception {

// The one intrinsics type of pbd (core/camera.h).
using CameraIntrinsics = ::pbd::CameraIntrinsics;

// Kinect v1 (and the PR2's head Kinect) RGB at 640x480, the values the simulated
// camera uses: fx = fy = 525, cx = 319.5, cy = 239.5, no distortion (the widely used
// defaults of the OpenNI/ROS driver for an uncalibrated Kinect).
CameraIntrinsics kinectV1Intrinsics();

// Loads JSON (.json) or ROS camera_info YAML (.yaml / .yml); errors name the file,
// the key and the reason, and the result is checked with IsValid.
Status loadIntrinsics(const std::string& path, CameraIntrinsics* intrinsics);
Status saveIntrinsicsJson(const std::string& path, const CameraIntrinsics& intrinsics);

// Undistorted pinhole projection of a camera-frame point (z > 0) to pixels.
Eigen::Vector2d projectPinhole(const CameraIntrinsics& k, const Eigen::Vector3d& p);
// The camera-frame point at depth z on the (undistorted) ray through pixel (u, v).
Eigen::Vector3d backprojectPinhole(const CameraIntrinsics& k, double u, double v, double z);

}  // namespace pbd::perception
