#include "pbd/execution/ik_cache.h"

#include <cmath>

namespace pbd {
namespace {

std::int64_t rounded(double v) { return static_cast<std::int64_t>(std::llround(v * 1e7)); }

void append(std::string* out, std::int64_t v) { out->append(reinterpret_cast<const char*>(&v), sizeof v); }

}  // namespace

std::uint64_t roundedSignature(const std::vector<double>& values) {
  // FNV-1a, 64-bit (offset basis and prime from Fowler, Noll, Vo).
  std::uint64_t h = 1469598103934665603ull;
  for (double v : values) {
    const std::int64_t r = rounded(v);
    const auto* bytes = reinterpret_cast<const unsigned char*>(&r);
    for (std::size_t i = 0; i < sizeof r; ++i) {
      h ^= bytes[i];
      h *= 1099511628211ull;
    }
  }
  return h;
}

std::string IkCache::encode(const IkCacheKey& key) {
  std::string s = key.action;
  s.push_back('\0');
  append(&s, static_cast<std::int64_t>(key.step));
  append(&s, static_cast<std::int64_t>(key.arm));
  const Eigen::Matrix4d m = key.target.matrix();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) append(&s, rounded(m(r, c)));
  append(&s, static_cast<std::int64_t>(key.scene_signature));
  return s;
}

std::optional<planning::IkResult> IkCache::find(const IkCacheKey& key) {
  const std::string k = encode(key);
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = entries_.find(k);
  if (it == entries_.end()) {
    ++misses_;
    return std::nullopt;
  }
  ++hits_;
  return it->second;
}

void IkCache::store(const IkCacheKey& key, const planning::IkResult& result) {
  if (!result.success) return;
  std::string k = encode(key);
  std::lock_guard<std::mutex> lock(mutex_);
  if (entries_.size() >= capacity_ && !entries_.count(k)) entries_.clear();
  entries_[std::move(k)] = result;
}

void IkCache::clear() {
  std::lock_guard<std::mutex> lock(mutex_);
  entries_.clear();
}

IkCache::Stats IkCache::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return {hits_, misses_, entries_.size()};
}

}  // namespace pbd
