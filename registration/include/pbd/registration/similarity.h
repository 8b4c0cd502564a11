// pbd/registration/similarity.h -- the type-specific similarity s(v1, v2) of two landmarks.
//
// The paper (Alexandrova et al., RSS 2014, Sec. II-D) registers the landmarks of an action
// to the landmarks seen at execution "of the same type" by a type-specific similarity of
// their descriptors: for a tabletop object the distance between the bounding-box
// dimensions with a rejection threshold, for a fiducial marker "same id or nothing". The
// robot base l0 always matches the base.
//
// One small interface: a SimilarityFunction per LandmarkType, found by
// similarityFunctionFor(). A new landmark type adds one function there and nothing else;
// every matcher only ever calls similarity().
#pragma once

#include <limits>
#include <string>

#include "pbd/core/landmark.h"

namespace pbd::registration {

// The norm of the dimension difference. The paper's text says L1; its ROS code
// (pr2_pbd) used the Euclidean norm with a 0.075 m threshold. Both are offered.
enum class DimensionNorm { kL1, kL2 };
// "l1", "l2".
const char* toString(DimensionNorm norm);

struct SimilarityOptions {
  // Norm of (dims_demo - dims_seen). Default L2, as the pr2_pbd code (the threshold
  // below was tuned for it).
  DimensionNorm norm = DimensionNorm::kL2;
  // Objects whose dimension distance exceeds this (metres) never match. Default 0.075,
  // pr2_pbd's value. Must be positive and finite.
  double object_threshold = 0.075;
  // Compare the three dimensions sorted (ascending) instead of as (width, length,
  // height): a box turned by 90 degrees about its vertical axis swaps width and length
  // and must still match itself. Default true.
  bool sort_dimensions = true;

  bool IsValid(std::string* error) const;
};

// The similarity of one (demonstrated, seen) landmark pair.
struct Similarity {
  // False when the pair can never be matched: different types, different marker ids,
  // or object dimensions further apart than the threshold.
  bool compatible = false;
  // Descriptor distance d >= 0: metres for objects (in the chosen norm), 0 for an
  // equal marker id or base-base. Lower is more alike. +inf when incompatible.
  double distance = std::numeric_limits<double>::infinity();
  // s, higher is more alike: objects 1 - d / threshold in [0, 1]; markers with the
  // same id and base-base +inf (the paper: an exact match); 0 when incompatible.
  double score = 0.0;
};

// The similarity of two landmarks of the same type (the caller guarantees the type).
using SimilarityFunction = Similarity (*)(const Landmark& demo, const Landmark& seen,
                                          const SimilarityOptions& options);

// The function for one type. Every LandmarkType has one.
SimilarityFunction similarityFunctionFor(LandmarkType type);

// s(demo, seen): incompatible when the types differ, else the type's function.
Similarity similarity(const Landmark& demo, const Landmark& seen, const SimilarityOptions& options);

// The per-type functions, public so tests and new code can call them directly.
Similarity objectSimilarity(const Landmark& demo, const Landmark& seen, const SimilarityOptions& options);
Similarity markerSimilarity(const Landmark& demo, const Landmark& seen, const SimilarityOptions& options);
Similarity baseSimilarity(const Landmark& demo, const Landmark& seen, const SimilarityOptions& options);

// The object descriptor distance alone (no threshold): used to explain rejections.
double dimensionDistance(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const SimilarityOptions& options);

// A bounded version of a score for sums (total scores): +inf counts as 1, the
// largest score an object pair can reach.
inline double boundedScore(double score) { return score > 1.0 ? 1.0 : score; }

}  // namespace pbd::registration
