# libFuzzer harnesses of every input parser (scripts/fuzz.sh builds and runs them).
# Configured only with -DPBD_FUZZ=ON and clang (Debian 12: clang-14 with libclang-rt-14-dev),
# which instruments the whole build for coverage (-fsanitize=fuzzer-no-link, set in the
# top-level CMakeLists.txt); the sanitizers come from PBD_SANITIZE (address,undefined).
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "PBD_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++-14 "
                      "-DCMAKE_C_COMPILER=clang-14, or run scripts/fuzz.sh")
endif()

# pbd_add_fuzzer(<name> LIBS ...): the executable fuzz_<name> from fuzz_<name>.cpp.
function(pbd_add_fuzzer name)
  cmake_parse_arguments(F "" "" "LIBS" ${ARGN})
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_include_directories(fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${name} PRIVATE ${F_LIBS})
endfunction()

# The perception library's readers alone, from its own sources: the rest of it
# (segmentation, refinement, markers) parses nothing and is most of its build time.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(nlohmann_json 3.10 REQUIRED)
add_library(pbd_fuzz_perception_io STATIC
  ${CMAKE_SOURCE_DIR}/perception/src/cloud.cpp
  ${CMAKE_SOURCE_DIR}/perception/src/depth_image.cpp
  ${CMAKE_SOURCE_DIR}/perception/src/camera_model.cpp
  ${CMAKE_SOURCE_DIR}/perception/src/image_io.cpp)
target_include_directories(pbd_fuzz_perception_io PUBLIC ${CMAKE_SOURCE_DIR}/perception/include)
target_include_directories(pbd_fuzz_perception_io SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(pbd_fuzz_perception_io PUBLIC pbd::core ${OpenCV_LIBS} PRIVATE nlohmann_json::nlohmann_json)

pbd_add_fuzzer(pcd LIBS pbd_fuzz_perception_io)
pbd_add_fuzzer(ply LIBS pbd_fuzz_perception_io)
pbd_add_fuzzer(depth_png LIBS pbd_fuzz_perception_io)
pbd_add_fuzzer(intrinsics LIBS pbd_fuzz_perception_io)
pbd_add_fuzzer(scene LIBS pbd::sim)
pbd_add_fuzzer(action_json LIBS pbd::core)
pbd_add_fuzzer(wav LIBS pbd::speech)
pbd_add_fuzzer(urdf LIBS pbd::planning)

# BOP dataset folders: the reader and the JSON field helpers from datasets' own sources
# (the rest of the library evaluates, it parses nothing), over the readers above.
add_library(pbd_fuzz_bop_io STATIC
  ${CMAKE_SOURCE_DIR}/datasets/src/bop.cpp
  ${CMAKE_SOURCE_DIR}/datasets/src/json_fields.cpp)
target_include_directories(pbd_fuzz_bop_io PUBLIC ${CMAKE_SOURCE_DIR}/datasets/include)
target_link_libraries(pbd_fuzz_bop_io PUBLIC pbd_fuzz_perception_io PRIVATE nlohmann_json::nlohmann_json)
pbd_add_fuzzer(bop LIBS pbd_fuzz_bop_io)

# Demonstration scripts and the HTTP API's bodies: the whole simulated stack (perception,
# registration, execution), as `pbd demo-script` and `pbd serve` run it.
pbd_add_fuzzer(demo_script LIBS pbd_app_sim pbd::planning)
pbd_add_fuzzer(serve_api LIBS pbd_serve pbd_app_sim)

# rosbag files: the bag reader from the ROS bridge's sources over Debian's rosbag_storage
# (only when the bridge is configured: PBD_WITH_ROS and its packages found).
if(TARGET pbd_rosbag)
  add_library(pbd_fuzz_rosbag_io STATIC ${CMAKE_SOURCE_DIR}/ros/src/bag.cpp ${CMAKE_SOURCE_DIR}/ros/src/bag_structure.cpp)
  target_include_directories(pbd_fuzz_rosbag_io PUBLIC ${CMAKE_SOURCE_DIR}/ros/include)
  target_link_libraries(pbd_fuzz_rosbag_io PUBLIC pbd_fuzz_perception_io PRIVATE pbd_rosbag)
  pbd_add_fuzzer(rosbag LIBS pbd_fuzz_rosbag_io)
endif()
