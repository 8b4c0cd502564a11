#include "pbd/registration/similarity.h"

#include <algorithm>
#include <cmath>

namespace pbd::registration {

const char* toString(DimensionNorm norm) {
  switch (norm) {
    case DimensionNorm::kL1: return "l1";
    case DimensionNorm::kL2: return "l2";
  }
  return "unknown";
}

bool SimilarityOptions::IsValid(std::string* error) const {
  if (!std::isfinite(object_threshold) || object_threshold <= 0.0) {
    if (error) *error = "similarity.object_threshold must be positive and finite (got " +
                        std::to_string(object_threshold) + ")";
    return false;
  }
  if (norm != DimensionNorm::kL1 && norm != DimensionNorm::kL2) {
    if (error) *error = "similarity.norm must be l1 or l2";
    return false;
  }
  return true;
}

double dimensionDistance(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const SimilarityOptions& options) {
  Eigen::Vector3d x = a, y = b;
  if (options.sort_dimensions) {
    // A box turned by 90 degrees about z reports (length, width, height): comparing the
    // sorted extents makes the descriptor independent of which side is called width.
    std::sort(x.data(), x.data() + 3);
    std::sort(y.data(), y.data() + 3);
  }
  const Eigen::Vector3d d = x - y;
  return options.norm == DimensionNorm::kL1 ? d.lpNorm<1>() : d.norm();
}

Similarity objectSimilarity(const Landmark& demo, const Landmark& seen, const SimilarityOptions& options) {
  Similarity s;
  const double d = dimensionDistance(demo.dimensions, seen.dimensions, options);
  // Sec. II-D: object similarity is the distance of the bounding boxes, with a rejection
  // threshold beyond which two objects are never the same.
  if (!(d <= options.object_threshold)) return s;
  s.compatible = true;
  s.distance = d;
  s.score = 1.0 - d / options.object_threshold;
  return s;
}

Similarity markerSimilarity(const Landmark& demo, const Landmark& seen, const SimilarityOptions&) {
  // Sec. II-D: a marker matches the marker with the same id (an exact, "infinite"
  // similarity) and nothing else.
  Similarity s;
  if (demo.marker_id != seen.marker_id) return s;
  s.compatible = true;
  s.distance = 0.0;
  s.score = std::numeric_limits<double>::infinity();
  return s;
}

Similarity baseSimilarity(const Landmark&, const Landmark&, const SimilarityOptions&) {
  // l0 is always present and is always itself.
  Similarity s;
  s.compatible = true;
  s.distance = 0.0;
  s.score = std::numeric_limits<double>::infinity();
  return s;
}

SimilarityFunction similarityFunctionFor(LandmarkType type) {
  // The one place a new landmark type is added.
  switch (type) {
    case LandmarkType::kObject: return &objectSimilarity;
    case LandmarkType::kMarker: return &markerSimilarity;
    case LandmarkType::kBase: return &baseSimilarity;
  }
  return nullptr;
}

Similarity similarity(const Landmark& demo, const Landmark& seen, const SimilarityOptions& options) {
  // Types never mix (Sec. II-D: "landmarks of the same type").
  if (demo.type != seen.type) return Similarity{};
  const SimilarityFunction f = similarityFunctionFor(demo.type);
  return f ? f(demo, seen, options) : Similarity{};
}

}  // namespace pbd::registration
