# Benchmarks (reports, not tests).
# Perception (issue 3): pbd_perception_bench compares pbd's ICP with PCL's ICP/GICP.
# PCL's VTK dependency needs MPI::MPI_C first (../shared/NOTES.md).
find_package(MPI COMPONENTS C)
find_package(PCL 1.13 QUIET COMPONENTS common kdtree search registration)
if(PCL_FOUND)
  add_executable(pbd_perception_bench perception_bench.cpp)
  target_include_directories(pbd_perception_bench SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_compile_definitions(pbd_perception_bench PRIVATE ${PCL_DEFINITIONS})
  # GCC 12 reports a false -Warray-bounds inside Eigen::umeyama as PCL instantiates it.
  target_compile_options(pbd_perception_bench PRIVATE -Wno-array-bounds)
  target_link_libraries(pbd_perception_bench PRIVATE pbd::datasets pbd::perception ${PCL_LIBRARIES} pbd_warnings)
else()
  message(STATUS "PCL not found: pbd_perception_bench is not built")
endif()
