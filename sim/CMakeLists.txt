# pbd::sim -- the simulated PR2, world and cameras.
# May use: core, planning; AprilTag's code tables (private) for the tag patterns.
find_package(Threads REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
# apriltag's config makes apriltag::apriltag global but not apriltag::apriltag-utils, so a
# second find_package in another directory fails ("Some (but not all) targets in this
# export set were already defined"): find it once.
if(NOT TARGET apriltag::apriltag)
  find_package(apriltag REQUIRED)
endif()

add_library(pbd_sim
  src/sim_robot.cpp
  src/tag_pattern.cpp
  src/tag_renderer.cpp
  src/marker_views.cpp
  src/pr2_camera.cpp
  src/depth_camera.cpp
  src/object_scenes.cpp
  src/world.cpp
  src/sim_world.cpp
)
add_library(pbd::sim ALIAS pbd_sim)
target_include_directories(pbd_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pbd_sim PUBLIC pbd::core pbd::planning PRIVATE apriltag::apriltag Threads::Threads nlohmann_json::nlohmann_json pbd_warnings)
target_compile_definitions(pbd_sim PRIVATE PBD_DATASETS_DIR="${CMAKE_SOURCE_DIR}/datasets")
