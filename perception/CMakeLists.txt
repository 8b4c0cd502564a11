# pbd::perception -- clouds in (PCD/PLY/depth PNG), tabletop segmentation, object
# landmarks, ICP refinement. Public headers: Eigen + std only.
# May use: core (public), OpenCV (PNG codec) and Ceres (ICP) privately. PCL is used only
# by the benchmark that compares against PCL's ICP (bench/), which keeps this library's
# translation units fast to build.
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
find_package(Ceres REQUIRED)

add_library(pbd_perception
  src/cloud.cpp
  src/depth_image.cpp
  src/segmentation.cpp
  src/svg.cpp
  src/refinement.cpp
  src/segmentation_eval.cpp
)
add_library(pbd::perception ALIAS pbd_perception)
target_include_directories(pbd_perception PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(pbd_perception SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(pbd_perception
  PUBLIC pbd::core
  PRIVATE opencv_core opencv_imgcodecs Ceres::ceres pbd_warnings)
