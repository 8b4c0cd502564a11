# pbd::sim -- the simulated PR2, world and cameras.
# May use: core, planning; AprilTag's code tables (private) for the tag patterns; MuJoCo
# (private, optional) for the contact-physics world.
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
  src/segmentation_scenes.cpp
  src/world.cpp
  src/clutter.cpp
  src/sim_world.cpp
  src/wiping.cpp
  src/finger_span.cpp
)
add_library(pbd::sim ALIAS pbd_sim)
target_include_directories(pbd_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pbd_sim PUBLIC pbd::core pbd::planning PRIVATE apriltag::apriltag Threads::Threads nlohmann_json::nlohmann_json pbd_warnings)

# The contact-physics world (MuJoCo, Debian's libmujoco-dev): on by default when MuJoCo is
# found. The generated config header tells users (and mujoco_world.h) what was built, so
# nothing is ever half-compiled: with the option OFF, mujoco_world.h refuses to be included.
find_package(mujoco 2.2 QUIET)
option(PBD_WITH_MUJOCO "Build the contact-physics world (MuJoCo)" ${mujoco_FOUND})
if(PBD_WITH_MUJOCO)
  find_package(mujoco 2.2 REQUIRED)
  # The world's pieces (src/mujoco_world/): the model builder and the arm links in it, the compiled physics and its
  # contacts, the stepper, the grasp bookkeeping, the threads.
  target_sources(pbd_sim PRIVATE
    src/mujoco_world.cpp
    src/mujoco_world/model.cpp
    src/mujoco_world/arm_links.cpp
    src/mujoco_world/physics.cpp
    src/mujoco_world/contacts.cpp
    src/mujoco_world/stepper.cpp
    src/mujoco_world/grasps.cpp
    src/mujoco_world/threads.cpp
  )
  target_include_directories(pbd_sim PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(pbd_sim PRIVATE mujoco::mujoco)
  set(PBD_WITH_MUJOCO_VALUE 1)
  message(STATUS "MuJoCo world: on (MuJoCo ${mujoco_VERSION})")
else()
  set(PBD_WITH_MUJOCO_VALUE 0)
  message(STATUS "MuJoCo world: off")
endif()
set(PBD_SIM_GENERATED_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
configure_file(config.h.in ${PBD_SIM_GENERATED_DIR}/pbd/sim/config.h @ONLY)
target_include_directories(pbd_sim PUBLIC ${PBD_SIM_GENERATED_DIR})

# Installed as pbd::sim (cmake/PbdInstall.cmake).
pbd_install_library(pbd_sim)
