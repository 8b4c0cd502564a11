# pbd::execution -- the keyframe executor: registration, refinement, IK per step,
# synchronized two-arm trajectory timing, gripper changes, preemption.
find_package(Threads REQUIRED)

add_library(pbd_execution
  src/trajectory.cpp
  src/keyframe_executor.cpp
  src/plan_execution.cpp
  src/arm_switching.cpp
  src/motion_ik.cpp
  src/icp_refiner.cpp
  src/refinement_reuse.cpp
  src/ik_cache.cpp
  src/landmark_symmetry.cpp
  src/consumed_objects.cpp
  src/look_alikes.cpp
)
add_library(pbd::execution ALIAS pbd_execution)
target_include_directories(pbd_execution PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pbd_execution PUBLIC pbd::core pbd::planning pbd::registration pbd::perception PRIVATE Threads::Threads pbd_warnings)

# Installed as pbd::execution (cmake/PbdInstall.cmake).
pbd_install_library(pbd_execution)
