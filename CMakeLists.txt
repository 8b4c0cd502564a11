cmake_minimum_required(VERSION 3.25)
# C is enabled on purpose: PCL's VTK dependency needs MPI::MPI_C (see ../shared/NOTES.md).
project(pbd VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

option(PBD_BUILD_TESTS "Build the GoogleTest suite" ON)
option(PBD_BUILD_BENCH "Build the benchmarks in bench/" ON)

# Real recorded data from other projects, beside the checkout (never copied in).
set(PBD_SHARED_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH
    "Directory with the shared recorded data (tests skip where it is absent)")

# Warnings on, for our own targets only.
add_library(pbd_warnings INTERFACE)
target_compile_options(pbd_warnings INTERFACE -Wall -Wextra -Wpedantic)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)

add_subdirectory(core)
add_subdirectory(planning)
add_subdirectory(registration)
add_subdirectory(sim)
add_subdirectory(execution)
add_subdirectory(perception)
add_subdirectory(datasets)
add_subdirectory(speech)
if(PBD_BUILD_BENCH)
  add_subdirectory(bench)
endif()
add_subdirectory(apps)

if(PBD_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
