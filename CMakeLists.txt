cmake_minimum_required(VERSION 3.25)
# C is enabled on purpose: PCL's VTK dependency needs MPI::MPI_C (see ../shared/NOTES.md).
# The version: here only (pbd --version, pbdConfigVersion.cmake and the .deb take it from here).
project(pbd VERSION 0.2.0 LANGUAGES C CXX)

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
option(PBD_WITH_ROS "Build the ROS 1 bridge (ros/) when Debian's ROS 1 packages are installed" ON)
# Debug information makes up most of a build's size (the whole build with it takes 4.8 GB);
# scripts/test.sh turns it off so a CI run fits a small disk. gcc's
# -g does not change the generated code, so the two builds compute the same numbers.
option(PBD_DEBUG_INFO "Compile with debug information (-g) in RelWithDebInfo/Debug builds" ON)
if(NOT PBD_DEBUG_INFO)
  add_compile_options(-g0)
endif()

# Real recorded data from other projects, beside the checkout (never copied in).
set(PBD_SHARED_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH
    "Directory with the shared recorded data (tests skip where it is absent)")

# Sanitizers for the whole build (scripts/test.sh --sanitize): "address,undefined" (ASan +
# UBSan) or "thread" (TSan; not together with address). Every finding aborts the test that
# hit it (-fno-sanitize-recover), so a clean suite means no report.
set(PBD_SANITIZE "" CACHE STRING "Sanitizers to build with: address,undefined | thread | empty (none)")
if(PBD_SANITIZE)
  if(PBD_SANITIZE MATCHES "thread" AND PBD_SANITIZE MATCHES "address")
    message(FATAL_ERROR "PBD_SANITIZE=${PBD_SANITIZE}: thread and address sanitizers cannot be combined")
  endif()
  add_compile_options(-fsanitize=${PBD_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${PBD_SANITIZE})
  message(STATUS "Sanitizers: ${PBD_SANITIZE}")
endif()

# libFuzzer harnesses (tests/fuzz, scripts/fuzz.sh): clang only; every target is built with
# coverage instrumentation so the fuzzers see into the parsers.
option(PBD_FUZZ "Build the libFuzzer harnesses of tests/fuzz (clang)" OFF)
if(PBD_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# Warnings on, for our own targets only.
add_library(pbd_warnings INTERFACE)
target_compile_options(pbd_warnings INTERFACE -Wall -Wextra -Wpedantic)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)

# `cmake --install`, the CMake package (pbdConfig.cmake) and the .deb (docs/install.md).
include(cmake/PbdInstall.cmake)
include(cmake/PbdPackage.cmake)

add_subdirectory(core)
add_subdirectory(planning)
add_subdirectory(registration)
add_subdirectory(sim)
add_subdirectory(execution)
add_subdirectory(perception)
add_subdirectory(datasets)
add_subdirectory(speech)

# ROS 1 as Debian ships it (no catkin): the libraries through pkg-config, the message
# generators (genmsg, gencpp, actionlib_msgs' genaction) as Python scripts. Optional: when
# any part is missing the bridge is left out whole (PBD_HAVE_ROS 0 in pbd/ros/config.h).
set(PBD_HAVE_ROS 0)
if(PBD_WITH_ROS)
  find_package(PkgConfig)
  if(PKG_CONFIG_FOUND)
    pkg_check_modules(PBD_ROS QUIET IMPORTED_TARGET roscpp actionlib tf2_ros rosconsole)
  endif()
  # Debian's genmsg lives in the system Python (a pyenv or venv python3 does not see it).
  find_program(PBD_ROS_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
  set(PBD_ROS_GENERATORS_OK FALSE)
  if(PBD_ROS_PYTHON AND EXISTS /usr/lib/gencpp/gen_cpp.py AND EXISTS /usr/lib/actionlib_msgs/genaction.py)
    execute_process(COMMAND ${PBD_ROS_PYTHON} -c "import genmsg, gencpp" RESULT_VARIABLE _pbd_genmsg_rc
                    OUTPUT_QUIET ERROR_QUIET)
    if(_pbd_genmsg_rc EQUAL 0)
      set(PBD_ROS_GENERATORS_OK TRUE)
    endif()
  endif()
  if(PBD_ROS_FOUND AND PBD_ROS_GENERATORS_OK)
    set(PBD_HAVE_ROS 1)
    message(STATUS "ROS 1 bridge: on (roscpp ${PBD_ROS_roscpp_VERSION})")
  else()
    message(STATUS "ROS 1 bridge: off (roscpp/actionlib/tf2_ros via pkg-config or genmsg/gencpp missing; "
                   "scripts/install-deps.sh installs them)")
  endif()
endif()
configure_file(ros/config.h.in ${CMAKE_BINARY_DIR}/generated/ros/pbd/ros/config.h @ONLY)
add_library(pbd_ros_config INTERFACE)
target_include_directories(pbd_ros_config INTERFACE ${CMAKE_BINARY_DIR}/generated/ros)
if(PBD_HAVE_ROS)
  add_subdirectory(ros)
endif()
if(PBD_BUILD_BENCH)
  add_subdirectory(bench)
endif()
add_subdirectory(apps)

if(PBD_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PBD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
