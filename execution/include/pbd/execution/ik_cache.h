// pbd/execution/ik_cache.h -- IK solutions kept per step and landmark configuration
// ("showing and re-running an action does not solve again").
//
// A key is everything a step's solution depends on: the action, the step, the arm,
// the absolute target in the chain frame (which changes whenever a landmark the step
// is relative to moved, was refined differently, or the step was edited) and a
// signature of the collision scene the solution was checked against (0 when IK was
// not collision-aware). Poses and signatures compare after rounding to 1e-7 (m, rad):
// the same perception gives bit-identical poses, and a landmark seen again with sensor
// noise moves by far more, so it misses and is solved anew. The seed is not part of
// the key: a cached solution reaches the same target whatever seed found it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "pbd/core/action.h"
#include "pbd/planning/ik.h"

namespace pbd {

struct IkCacheKey {
  std::string action;
  std::size_t step = 0;
  Arm arm = Arm::kRight;
  Pose target = Pose::Identity();  // in the arm chain's base frame
  std::uint64_t scene_signature = 0;
};

class IkCache {
 public:
  // At most `capacity` entries; when full, the cache starts over (actions are short:
  // a few dozen steps per arm). Default 4096.
  explicit IkCache(std::size_t capacity = 4096) : capacity_(capacity) {}

  // The stored solution for `key`, counting a hit or a miss.
  std::optional<planning::IkResult> find(const IkCacheKey& key);
  // Stores a successful solution (failed ones are not kept: a later solve with more
  // budget may find one).
  void store(const IkCacheKey& key, const planning::IkResult& result);
  void clear();

  struct Stats {
    std::size_t hits = 0, misses = 0, entries = 0;
  };
  Stats stats() const;

 private:
  static std::string encode(const IkCacheKey& key);
  std::size_t capacity_;
  mutable std::mutex mutex_;
  std::unordered_map<std::string, planning::IkResult> entries_;
  std::size_t hits_ = 0, misses_ = 0;
};

// Order-dependent 64-bit hash of values rounded to 1e-7 (FNV-1a over the rounded
// integers): the collision scene's signature.
std::uint64_t roundedSignature(const std::vector<double>& values);

}  // namespace pbd
