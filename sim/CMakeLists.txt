# pbd::sim -- the simulated depth camera (ray-cast primitive scenes, Kinect v1 noise
# model) and the PR2 head camera pose. Depends on core only (no PCL: clouds are
# written by perception's writer in apps/).
add_library(pbd_sim
  src/pr2_camera.cpp
  src/depth_camera.cpp
  src/object_scenes.cpp
)
add_library(pbd::sim ALIAS pbd_sim)
target_include_directories(pbd_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pbd_sim PUBLIC pbd::core PRIVATE pbd_warnings)
