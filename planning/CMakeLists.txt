# pbd::planning -- robot model from URDF, FK and Jacobians, IK (NLopt), collision world (FCL + OctoMap).
find_package(urdfdom REQUIRED)
find_package(NLopt REQUIRED)

add_library(pbd_planning
  src/robot_model.cpp
  src/kinematics.cpp
  src/ik.cpp
)
add_library(pbd::planning ALIAS pbd_planning)
target_include_directories(pbd_planning PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pbd_planning
  PUBLIC pbd::core Eigen3::Eigen
  PRIVATE urdfdom::urdfdom_model NLopt::nlopt pbd_warnings)
