# GoogleTest suite, one executable per module, registered with ctest.
find_package(GTest REQUIRED)
include(GoogleTest)

# Small shared helpers: SE(3) near-equality, error-message matchers, temp dirs.
add_library(pbd_test_util STATIC
  util/test_util.cpp
)
target_include_directories(pbd_test_util PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pbd_test_util PUBLIC pbd::core GTest::gtest GTest::gmock PRIVATE pbd_warnings)
target_compile_definitions(pbd_test_util PUBLIC
  PBD_SHARED_DATA_DIR="${PBD_SHARED_DATA_DIR}"
  PBD_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  PBD_BINARY_DIR="${CMAKE_BINARY_DIR}")

# pbd_add_test(<name> SOURCES ... LIBS ...): one gtest executable, tests discovered by ctest.
function(pbd_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE pbd_test_util GTest::gtest_main ${T_LIBS} pbd_warnings)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

pbd_add_test(core_tests SOURCES
  core/se3_test.cpp
  core/frame_assignment_test.cpp
  core/edits_test.cpp
  core/history_test.cpp
)

# Perception (issue 3): cloud IO, segmentation, ICP refinement, real recorded clouds.
pbd_add_test(perception_tests SOURCES
  perception/cloud_io_test.cpp
  perception/segmentation_test.cpp
  perception/refinement_test.cpp
  perception/real_clouds_test.cpp
  perception/localization_eval_test.cpp
  LIBS pbd::perception pbd::datasets
)

# The simulated depth camera and scene plans.
pbd_add_test(sim_tests SOURCES
  sim/depth_camera_test.cpp
  LIBS pbd::sim
)
