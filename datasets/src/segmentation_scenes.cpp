#include "pbd/datasets/segmentation_scenes.h"

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

namespace pbd::datasets {
namespace fs = std::filesystem;

perception::PointCloud renderLabelledScene(const sim::SegmentationScene& scene, std::vector<int>* visible_pixels) {
  const sim::DepthFrame f = sim::renderDepth(scene.scene, scene.T_base_camera, sim::SimCamera{}, sim::KinectNoise{},
                                             scene.render_seed);
  perception::PointCloud cloud;
  cloud.width = f.width, cloud.height = f.height, cloud.points = f.points;
  cloud.frame = "head_mount_kinect_rgb_optical_frame";
  cloud.labels.resize(f.points.size());
  for (std::size_t i = 0; i < f.points.size(); ++i) {
    const int hit = f.measured_hit[i];
    cloud.labels[i] = hit >= 0 ? segmentationLabel(hit) : hit == -1 ? 1u : 0u;
  }
  if (visible_pixels) *visible_pixels = f.visible_pixels;
  return cloud;
}

Status writeSegmentationScenes(std::uint64_t seed, int per_class, const std::string& dir, const Progress& progress) {
  if (per_class < 1) return Status::Error("dataset segmentation: --per-class must be >= 1");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return Status::Error("dataset segmentation: cannot create '" + dir + "': " + ec.message());
  const std::vector<sim::SegmentationScene> plan = sim::planSegmentationScenes(seed, per_class);
  nlohmann::json scenes = nlohmann::json::array();
  for (std::size_t i = 0; i < plan.size(); ++i) {
    const sim::SegmentationScene& s = plan[i];
    if (progress) progress(static_cast<int>(i), static_cast<int>(plan.size()), s.name);
    std::vector<int> visible;
    const perception::PointCloud cloud = renderLabelledScene(s, &visible);
    const std::string pcd = (fs::path(dir) / (s.name + ".pcd")).string();
    if (Status st = perception::writePcd(pcd, cloud, perception::PcdEncoding::kBinaryCompressed); !st.ok()) return st;
    nlohmann::json objs = nlohmann::json::array();
    for (std::size_t k = 0; k < s.scene.objects.size(); ++k) {
      const auto& o = s.scene.objects[k];
      objs.push_back({{"label", segmentationLabel(static_cast<int>(k))},
                      {"kind", o.kind},
                      {"size", {o.size.x(), o.size.y(), o.size.z()}},
                      {"visible_pixels", visible[k]}});
    }
    scenes.push_back({{"name", s.name}, {"class", sim::toString(s.kind)}, {"objects", objs}});
  }
  const nlohmann::json j = {{"format", "pbd-segmentation-scenes"}, {"version", 1}, {"seed", seed},
                            {"per_class", per_class}, {"scenes", scenes}};
  std::ofstream out(fs::path(dir) / "scenes.json");
  out << j.dump(2) << "\n";
  if (!out) return Status::Error("dataset segmentation: cannot write scenes.json in '" + dir + "'");
  if (progress) progress(static_cast<int>(plan.size()), static_cast<int>(plan.size()), "done");
  return Status::Ok();
}

}  // namespace pbd::datasets
