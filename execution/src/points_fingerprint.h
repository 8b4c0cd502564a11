// A fingerprint of a landmark's points: FNV-1a over their bytes. A landmark demonstrated
// anew under the same name has other points, so what was prepared or kept for the old one
// must not be used for it (icp_refiner.cpp's models, refinement_reuse.cpp's refinements).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace pbd::execution_detail {

inline std::uint64_t pointsFingerprint(const std::vector<Eigen::Vector3f>& points) {
  // FNV-1a 64-bit offset basis and prime (Fowler, Noll, Vo; IETF draft-eastlake-fnv).
  std::uint64_t h = 1469598103934665603ull;
  for (const auto& p : points) {
    const auto* bytes = reinterpret_cast<const unsigned char*>(p.data());
    for (std::size_t k = 0; k < sizeof(float) * 3; ++k) h = (h ^ bytes[k]) * 1099511628211ull;
  }
  return h;
}

}  // namespace pbd::execution_detail
