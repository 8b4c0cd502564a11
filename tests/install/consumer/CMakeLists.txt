# A program outside pbd's tree that uses an installed pbd the way a lab's own code would:
# find_package(pbd), link pbd::perception and pbd::registration, nothing else of pbd's.
# Built and run by tests/install/install_test.sh against an install in a temporary prefix.
cmake_minimum_required(VERSION 3.25)
project(pbd_consumer LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(pbd 0.2 REQUIRED COMPONENTS perception registration)
message(STATUS "pbd ${pbd_VERSION} from ${pbd_DIR}, run-time files in ${pbd_DATA_DIR}")

add_executable(segment_and_register segment_and_register.cpp)
target_link_libraries(segment_and_register PRIVATE pbd::perception pbd::registration)

# Every installed header compiles with nothing but pbd's and Eigen's include folders: the public
# headers do not pull in PCL, OpenCV, Ceres, FCL, SQLite or any other dependency of the libraries.
get_target_property(pbd_include pbd::core INTERFACE_INCLUDE_DIRECTORIES)
file(GLOB_RECURSE pbd_headers RELATIVE ${pbd_include} ${pbd_include}/pbd/*.h)
set(all_headers ${CMAKE_CURRENT_BINARY_DIR}/all_headers.cpp)
set(text "// Generated: every header of the pbd install.\n")
foreach(header ${pbd_headers})
  # These two refuse to be included when their part was not built (config.h says so).
  if(header STREQUAL "pbd/planning/collision.h" AND NOT pbd_WITH_COLLISION)
    continue()
  endif()
  if(header STREQUAL "pbd/sim/mujoco_world.h" AND NOT pbd_WITH_MUJOCO)
    continue()
  endif()
  string(APPEND text "#include \"${header}\"\n")
endforeach()
string(APPEND text "int main() { return 0; }\n")
file(WRITE ${all_headers} "${text}")
list(LENGTH pbd_headers header_count)
message(STATUS "all_headers.cpp includes ${header_count} installed headers")
add_executable(all_headers ${all_headers})
target_include_directories(all_headers PRIVATE ${pbd_include})
target_link_libraries(all_headers PRIVATE Eigen3::Eigen)
