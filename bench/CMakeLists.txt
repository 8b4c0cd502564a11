# Benchmarks (not timed tests): run with `pbd bench <name>`.

# pbd_bench_ik: `pbd bench ik`, pbd's IK beside KDL (Debian's liborocos-kdl, the ROS default).
# KDL is used here only, never by the library.
find_package(orocos_kdl REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
add_library(pbd_bench_ik STATIC ik_bench.cpp)
target_include_directories(pbd_bench_ik PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} PRIVATE ${orocos_kdl_INCLUDE_DIRS})
target_link_libraries(pbd_bench_ik
  PUBLIC pbd::core
  PRIVATE pbd::planning ${orocos_kdl_LIBRARIES} nlohmann_json::nlohmann_json pbd_warnings)

# Benchmarks and side-by-side comparisons; each is a library the `pbd bench <name>`
# subcommand (apps/) and the tests call.

add_library(pbd_bench_registration
  registration_bench.cpp
)
add_library(pbd::bench_registration ALIAS pbd_bench_registration)
target_include_directories(pbd_bench_registration PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pbd_bench_registration PUBLIC pbd::registration nlohmann_json::nlohmann_json PRIVATE pbd_warnings)


# `pbd bench markers`: AprilTag detection time and pose error on simulated RGB-D frames.
add_library(pbd_bench_markers STATIC markers_bench.cpp)
target_include_directories(pbd_bench_markers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pbd_bench_markers PUBLIC pbd::core PRIVATE pbd::perception pbd::sim nlohmann_json::nlohmann_json pbd_warnings)

include(speech_library.cmake)

# Perception: CPU ms per segmentation stage on generated views or recorded .pcd.
find_package(CLI11 REQUIRED)
add_executable(pbd_segmentation_bench segmentation_bench.cpp)
target_link_libraries(pbd_segmentation_bench PRIVATE pbd::datasets pbd::perception CLI11::CLI11 pbd_warnings)

# Perception: pbd_perception_bench compares pbd's ICP with PCL's ICP/GICP.
# PCL's VTK dependency needs MPI::MPI_C first (../shared/NOTES.md).
find_package(MPI COMPONENTS C)
find_package(PCL 1.13 QUIET COMPONENTS common kdtree search registration)
if(PCL_FOUND)
  add_executable(pbd_perception_bench perception_bench.cpp)
  target_include_directories(pbd_perception_bench SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_compile_definitions(pbd_perception_bench PRIVATE ${PCL_DEFINITIONS})
  # GCC 12 reports a false -Warray-bounds inside Eigen::umeyama as PCL instantiates it.
  target_compile_options(pbd_perception_bench PRIVATE -Wno-array-bounds)
  target_link_libraries(pbd_perception_bench PRIVATE pbd::datasets pbd::perception ${PCL_LIBRARIES} nlohmann_json::nlohmann_json CLI11::CLI11
                        pbd_warnings)
else()
  message(STATUS "PCL not found: pbd_perception_bench is not built")
endif()

# Regression guards of `ctest -L bench` (bench/guarded.cmake, docs/bench-ci.md): baseline
# files, their check, the CI report; pbd_bench_check runs them.
add_library(pbd_bench_check_lib STATIC baseline_check.cpp bench_report.cpp)
target_include_directories(pbd_bench_check_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pbd_bench_check_lib PUBLIC pbd::core nlohmann_json::nlohmann_json PRIVATE pbd_warnings)
add_executable(pbd_bench_check bench_check_main.cpp)
target_link_libraries(pbd_bench_check PRIVATE pbd_bench_check_lib CLI11::CLI11 pbd_warnings)

# `pbd bench pipeline`: stage-by-stage latency of RECORD OBJECT POSES, the preview after an
# edit and EXECUTE ACTION on the simulated PR2 (pipeline_bench.h), with PCL's GICP as the
# ICP stage's peer when PCL is found.
add_library(pbd_bench_pipeline STATIC pipeline_bench.cpp)
target_include_directories(pbd_bench_pipeline PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# pbd::execution public: PipelineBenchOptions holds the refinement reuse options.
target_link_libraries(pbd_bench_pipeline PUBLIC pbd::core pbd::execution
  PRIVATE pbd_app_sim pbd_serve pbd::perception pbd::planning pbd::sim nlohmann_json::nlohmann_json pbd_warnings)
if(PCL_FOUND)
  target_include_directories(pbd_bench_pipeline SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_compile_definitions(pbd_bench_pipeline PRIVATE ${PCL_DEFINITIONS} PBD_PIPELINE_BENCH_WITH_PCL=1)
  target_compile_options(pbd_bench_pipeline PRIVATE -Wno-array-bounds)
  target_link_libraries(pbd_bench_pipeline PRIVATE ${PCL_LIBRARIES})
endif()

# pbd_serve_load: the load test of `pbd serve` on loopback (event streams, editors, an
# executing action; scripts/load-test.sh; ctest serve_load_test, label "load").
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(SQLite3 REQUIRED)
add_executable(pbd_serve_load serve_load.cpp)
target_link_libraries(pbd_serve_load PRIVATE pbd::core nlohmann_json::nlohmann_json CLI11::CLI11
  PkgConfig::CPP_HTTPLIB SQLite::SQLite3 pbd_warnings)

# Safety: what collision checking (collision-aware IK, checked moves) adds to planning
# EXECUTE ACTION of a 10-step two-arm action (docs/safety.md).
add_executable(pbd_safety_bench safety_bench.cpp)
target_link_libraries(pbd_safety_bench PRIVATE pbd_app_sim pbd::execution pbd::sim nlohmann_json::nlohmann_json CLI11::CLI11
                      pbd_warnings)
