#include "pbd/perception/frame_landmark_source.h"

#include <stdexcept>

namespace pbd::perception {

bool FrameLandmarkSourceOptions::IsValid(std::string* error) const {
  std::string why;
  if (!segmentation.IsValid(&why)) {
    if (error) *error = "segmentation: " + why;
    return false;
  }
  if (camera_name.empty()) {
    if (error) *error = "camera_name is empty";
    return false;
  }
  return true;
}

FrameLandmarkSource::FrameLandmarkSource(FrameProvider provider, FrameLandmarkSourceOptions options)
    : provider_(std::move(provider)), options_(std::move(options)) {
  std::string error;
  if (!provider_) throw std::invalid_argument("FrameLandmarkSource: no frame provider");
  if (!options_.IsValid(&error)) throw std::invalid_argument("FrameLandmarkSource options: " + error);
}

Status FrameLandmarkSource::perceive(std::vector<Landmark>* landmarks) {
  PointCloud cloud;
  Pose T_base_camera = Pose::Identity();
  if (Status s = provider_(&cloud, &T_base_camera); !s.ok())
    return Status::Error(options_.camera_name + ": no frame: " + s.message());
  SegmentationResult r = segmentTabletop(cloud, T_base_camera, options_.segmentation, options_.camera_name);
  std::lock_guard<std::mutex> lock(mutex_);
  ++frames_;
  last_ = r;
  if (!r.status.ok()) return r.status;
  landmarks->clear();
  for (const ObjectCluster& o : r.objects) landmarks->push_back(o.landmark);
  return Status::Ok();
}

SegmentationResult FrameLandmarkSource::lastSegmentation() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return last_;
}

int FrameLandmarkSource::framesPerceived() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return frames_;
}

}  // namespace pbd::perception
