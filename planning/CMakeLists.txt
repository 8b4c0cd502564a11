# pbd::planning -- robot model from URDF, FK and Jacobians, IK (NLopt), collision world (FCL + OctoMap).
find_package(urdfdom REQUIRED)
find_package(NLopt REQUIRED)
# TinyXML (libtinyxml-dev, which liburdfdom-dev depends on): the joint-tree check made before a
# document reaches urdfdom (src/robot_model.cpp).
find_path(PBD_TINYXML_INCLUDE_DIR tinyxml.h REQUIRED)
find_library(PBD_TINYXML_LIBRARY NAMES tinyxml REQUIRED)

option(PBD_WITH_COLLISION "Build the collision world and collision-aware IK (FCL + OctoMap)" ON)

add_library(pbd_planning
  src/robot_model.cpp
  src/kinematics.cpp
  src/ik.cpp
  src/relaxed_ik.cpp
)
add_library(pbd::planning ALIAS pbd_planning)

# The generated config header tells users (and collision.h) what was built, so nothing
# is ever half-compiled: with the option OFF, collision.h refuses to be included.
if(PBD_WITH_COLLISION)
  find_package(fcl 0.7 REQUIRED)
  find_package(octomap REQUIRED)
  target_sources(pbd_planning PRIVATE src/collision.cpp src/path_check.cpp)
  target_link_libraries(pbd_planning PRIVATE fcl octomap)
  set(PBD_WITH_COLLISION_VALUE 1)
else()
  set(PBD_WITH_COLLISION_VALUE 0)
endif()
set(PBD_PLANNING_GENERATED_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
configure_file(config.h.in ${PBD_PLANNING_GENERATED_DIR}/pbd/planning/config.h @ONLY)

target_include_directories(pbd_planning PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${PBD_PLANNING_GENERATED_DIR})
target_link_libraries(pbd_planning
  PUBLIC pbd::core Eigen3::Eigen
  PRIVATE urdfdom::urdfdom_model ${PBD_TINYXML_LIBRARY} NLopt::nlopt pbd_warnings)
target_include_directories(pbd_planning PRIVATE ${PBD_TINYXML_INCLUDE_DIR})

# Installed as pbd::planning (cmake/PbdInstall.cmake).
pbd_install_library(pbd_planning)
