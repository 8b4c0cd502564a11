#include "pbd/core/camera.h"

#include <cmath>

namespace pbd {

bool CameraIntrinsics::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (width <= 0 || height <= 0)
    return fail("image size " + std::to_string(width) + "x" + std::to_string(height) + " must be positive");
  if (!std::isfinite(fx) || !std::isfinite(fy) || fx <= 0.0 || fy <= 0.0)
    return fail("focal lengths fx, fy must be positive and finite");
  if (!std::isfinite(cx) || !std::isfinite(cy)) return fail("principal point cx, cy must be finite");
  const std::size_t n = distortion.size();
  if (!(n == 0 || n == 4 || n == 5 || n == 8 || n == 12 || n == 14))
    return fail("distortion must have 0, 4, 5, 8, 12 or 14 coefficients (OpenCV order), got " + std::to_string(n));
  for (double d : distortion)
    if (!std::isfinite(d)) return fail("distortion coefficients must be finite");
  if (!(depth_scale > 0.0) || !std::isfinite(depth_scale)) return fail("depth scale must be positive and finite");
  return true;
}

bool CameraIntrinsics::hasDistortion() const {
  for (double d : distortion)
    if (d != 0.0) return true;
  return false;
}

}  // namespace pbd
