# Benchmarks: one small library per benchmark, registered on `pbd bench` by apps/.
find_package(nlohmann_json 3.10 REQUIRED)

# `pbd bench markers`: AprilTag detection time and pose error on simulated RGB-D frames.
add_library(pbd_bench_markers STATIC markers_bench.cpp)
target_include_directories(pbd_bench_markers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pbd_bench_markers PUBLIC pbd::core PRIVATE pbd::perception pbd::sim nlohmann_json::nlohmann_json pbd_warnings)
