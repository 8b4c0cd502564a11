// segment_and_register FRAME_A FRAME_B: segments two recorded clouds of one scene, takes the
// large objects of the first as an action's landmarks and registers them to the landmarks seen
// in the second. Exit 0 when every one is paired with a landmark within 5 cm of where it was (the
// camera moves a little between the frames), 1 otherwise, 2 on bad input.
#include <cstdio>
#include <string>
#include <vector>

#include "pbd/perception/cloud.h"
#include "pbd/perception/segmentation.h"
#include "pbd/registration/registration.h"

namespace {

bool segment(const std::string& path, pbd::perception::SegmentationResult* out) {
  pbd::perception::PointCloud cloud;
  if (pbd::Status s = pbd::perception::loadCloud(path, &cloud); !s) {
    std::fprintf(stderr, "segment_and_register: %s\n", s.message().c_str());
    return false;
  }
  *out = pbd::perception::segmentTabletop(cloud, std::nullopt, {}, path);
  if (!out->status) {
    std::fprintf(stderr, "segment_and_register: %s\n", out->status.message().c_str());
    return false;
  }
  std::printf("%s: table of %zu points, %zu object landmark(s)\n", path.c_str(), out->table.inliers,
              out->objects.size());
  return true;
}

// Objects a person would name in the grabber sequence: many model points, near, >= 5 cm tall.
std::vector<pbd::Landmark> largeObjects(const pbd::perception::SegmentationResult& r) {
  std::vector<pbd::Landmark> out;
  for (const auto& o : r.objects)
    if (o.landmark.points.size() >= 2000 && o.landmark.pose.translation().norm() <= 1.1 &&
        o.landmark.dimensions.z() >= 0.05)
      out.push_back(o.landmark);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: segment_and_register FRAME_A.pcd FRAME_B.pcd\n");
    return 2;
  }
  pbd::perception::SegmentationResult a, b;
  if (!segment(argv[1], &a) || !segment(argv[2], &b)) return 2;
  const std::vector<pbd::Landmark> demonstrated = largeObjects(a);
  std::vector<pbd::Landmark> seen;
  for (const auto& o : b.objects) seen.push_back(o.landmark);
  if (demonstrated.empty()) {
    std::fprintf(stderr, "segment_and_register: no large object in %s\n", argv[1]);
    return 1;
  }
  const pbd::registration::RegistrationResult r = pbd::registration::registerLandmarks(demonstrated, seen);
  std::printf("%s\n", r.briefReport().c_str());
  int near = 0;
  for (const auto& pair : r.pairs) {
    const double moved =
        (demonstrated[pair.action_index].pose.translation() - seen[pair.seen_index].pose.translation()).norm();
    std::printf("%s -> %s: moved %.3f m\n", pair.action_name.c_str(), pair.seen_name.c_str(), moved);
    if (moved <= 0.05) ++near;
  }
  std::printf("registered %zu/%zu landmarks, %d within 5 cm\n", r.pairs.size(), demonstrated.size(), near);
  return r.complete() && near == static_cast<int>(demonstrated.size()) ? 0 : 1;
}
