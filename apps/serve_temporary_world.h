// apps/serve_temporary_world.h -- TEMPORARY stand-in world for `pbd serve`.
//
// TEMPORARY: a fixed table with two boxes, perceived exactly (no sensor), until
// sim/world.h (branch `world`: objects from datasets/scenes/tabletop.json, grasping)
// and its perception-backed LandmarkSource land. Switching is one place:
// makeServeWorld() in cmd_serve.cpp.
#pragma once

#include <Eigen/Core>
#include <mutex>
#include <string>
#include <vector>

#include "serve_world.h"

namespace pbd::serve {

class TemporaryTabletopWorld : public WorldProvider, private LandmarkSource {
 public:
  struct Box {
    std::string name;
    Pose pose = Pose::Identity();  // centre, base_link
    Eigen::Vector3d size = Eigen::Vector3d::Zero();
  };
  // Table top centre at (0.75, 0, 0.72) in base_link, 0.7 m deep and 1.2 m wide (a
  // table a seated PR2 reaches over, as in the paper's Fig. 1); "box 1" (6 x 6 x 12 cm)
  // front right, "box 2" (10 x 15 x 5 cm) front left.
  TemporaryTabletopWorld();

  std::string snapshotJson() const override;
  Status moveObject(const std::string& name, const Pose& pose) override;
  LandmarkSource& landmarkSource() override { return *this; }

  std::vector<Box> boxes() const;
  Pose tableTop() const { return table_top_; }
  Eigen::Vector3d tableSize() const { return table_size_; }

 private:
  // Every box as an object landmark at its true pose (name = box name).
  Status perceive(std::vector<Landmark>* landmarks) override;

  mutable std::mutex mutex_;
  Pose table_top_;
  Eigen::Vector3d table_size_;
  std::vector<Box> boxes_;
};

}  // namespace pbd::serve
