# pbd::execution -- the keyframe executor: registration, refinement, IK per step,
# synchronized two-arm trajectory timing, gripper changes, preemption.
add_library(pbd_execution
  src/trajectory.cpp
)
add_library(pbd::execution ALIAS pbd_execution)
target_include_directories(pbd_execution PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pbd_execution PUBLIC pbd::core PRIVATE pbd_warnings)
