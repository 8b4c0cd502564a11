// pbd/execution/refinement_reuse.h -- an ObjectRefiner that answers a refinement it has
// already made from the answer it kept.
//
// ICP (execution/icp_refiner.h) is most of the time of the preview after an edit on the
// default scene (docs/latency.md, `pbd bench pipeline`: 40-80 ms per landmark). `pbd serve`
// previews against the landmarks it perceived last until the world or the recorded
// landmarks change (apps/serve_preview.h), so a person dragging a pose asks for the same
// refinements, of the same views, again and again. ReusingRefiner keeps, per demonstrated
// landmark (by name and the fingerprint of its points), the landmark seen at its last
// refinement and what the inner refiner answered (pose or error). A later call with the
// same view (the same points, box pose and size: the refiner's input unchanged) gets the
// kept answer without running the refiner; ICP is deterministic, so the answer is the one
// it would give again. Anything else is refined by the inner refiner and kept.
//
// RefinementReuseOptions::reuse_new_views also answers a new view of an object that did
// not move (box centre within position_tolerance, yaw within yaw_tolerance, each box side
// within size_tolerance of the kept view: a new noisy frame of the same table, as at an
// EXECUTE ACTION after the previews). That skips ICP on the frame seen now, so an object
// moved by less than the tolerances keeps its earlier refined pose: an error of up to
// position_tolerance beyond ICP's own (~0.2-0.3 mm median, docs/latency.md). Off by
// default: an execution refines what it sees.
#pragma once

#include <cstdint>
#include <map>
#include <mutex>
#include <string>

#include "pbd/execution/keyframe_executor.h"

namespace pbd {

struct RefinementReuseOptions {
  // Answer a new view of an unmoved object (within the tolerances below) from the kept
  // refinement. Default false: only the same view is answered from it.
  bool reuse_new_views = false;
  // With reuse_new_views: the largest move of the seen box centre (m), turn of the seen
  // box about the table normal (rad) and change of any side of the seen box (m) that count
  // as the object not moved. Defaults 3 mm (far below a grasp's clearance), 2 degrees,
  // 6 mm (two 3 mm voxels of the segmentation's grid: the box of a partial view grows or
  // shrinks by voxels).
  double position_tolerance = 0.003;
  double yaw_tolerance = 2.0 * 3.14159265358979323846 / 180.0;
  double size_tolerance = 0.006;
  bool IsValid(std::string* error) const;
};

class ReusingRefiner : public ObjectRefiner {
 public:
  // `inner` must outlive this refiner.
  explicit ReusingRefiner(ObjectRefiner& inner, RefinementReuseOptions options = {});

  // See the file comment. Thread-safe when the inner refiner is.
  Status refine(const Landmark& demonstrated, const Landmark& seen, Pose* refined) override;

  struct Stats {
    int refined = 0;  // calls the inner refiner answered
    int reused = 0;   // calls answered by a kept refinement
  };
  Stats stats() const;
  // Forgets every kept refinement (the next call of each landmark is refined).
  void clear();

 private:
  struct Kept {
    std::uint64_t demonstrated_fingerprint = 0;
    std::uint64_t seen_fingerprint = 0;
    Landmark seen;  // without its points (their fingerprint stands for them)
    Status answer = Status::Ok();
    Pose refined = Pose::Identity();
  };
  // Whether `seen` (points fingerprint `seen_fingerprint`) may be answered by `kept`.
  bool answers(const Kept& kept, const Landmark& seen, std::uint64_t seen_fingerprint) const;

  ObjectRefiner& inner_;
  RefinementReuseOptions options_;
  mutable std::mutex mutex_;
  std::map<std::string, Kept> kept_;  // by demonstrated landmark name
  Stats stats_;
};

}  // namespace pbd
