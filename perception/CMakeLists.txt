# pbd::perception -- clouds in (PCD/PLY/depth PNG), tabletop segmentation, object
# landmarks, ICP refinement (Ceres); AprilTag marker landmarks. Public headers: Eigen + std only.
# May use: core (public); OpenCV, Ceres, AprilTag privately. PCL is used only by the
# benchmark that compares against PCL's ICP (bench/), which keeps this library's
# translation units fast to build.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
find_package(Ceres REQUIRED)
find_package(Threads REQUIRED)
# apriltag's config makes apriltag::apriltag global but not apriltag::apriltag-utils, so a
# second find_package in another directory fails ("Some (but not all) targets in this
# export set were already defined"): find it once.
if(NOT TARGET apriltag::apriltag)
  find_package(apriltag REQUIRED)
endif()
find_package(nlohmann_json 3.10 REQUIRED)

add_library(pbd_perception
  src/cloud.cpp
  src/depth_image.cpp
  src/segmentation.cpp
  src/segmentation/crop_plane.cpp
  src/segmentation/object_points.cpp
  src/segmentation/clusters.cpp
  src/segmentation/faces.cpp
  src/segmentation/merge_rules.cpp
  src/segmentation/landmarks.cpp
  src/object_kind.cpp
  src/svg.cpp
  src/refinement.cpp
  src/turn_cue.cpp
  src/segmentation_eval.cpp
  src/image_io.cpp
  src/camera_model.cpp
  src/apriltag_detector.cpp
  src/marker_dataset.cpp
  src/frame_landmark_source.cpp
)
add_library(pbd::perception ALIAS pbd_perception)
target_include_directories(pbd_perception PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(pbd_perception SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(pbd_perception
  PUBLIC pbd::core
  PRIVATE ${OpenCV_LIBS} Ceres::ceres apriltag::apriltag nlohmann_json::nlohmann_json pbd_warnings)

# Installed as pbd::perception (cmake/PbdInstall.cmake).
pbd_install_library(pbd_perception)
