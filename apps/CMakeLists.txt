# The `pbd` command line (build/bin/pbd).
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)

add_executable(pbd
  main.cpp
  cmd_action.cpp
  cmd_program.cpp
  cmd_markers.cpp
  cmd_speech.cpp
)
target_link_libraries(pbd PRIVATE pbd::core CLI11::CLI11 nlohmann_json::nlohmann_json pbd_warnings)

# --shard I/N and `pbd merge-results` (shard.h, docs/cluster.md): a library of its own for its tests.
add_library(pbd_shard STATIC shard.cpp)
target_include_directories(pbd_shard PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pbd_shard PUBLIC pbd::core nlohmann_json::nlohmann_json PRIVATE CLI11::CLI11 pbd_warnings)
target_sources(pbd PRIVATE cmd_merge_results.cpp)
target_link_libraries(pbd PRIVATE pbd_shard pbd::datasets)
# Benchmarks only when bench/ is built (PBD_BUILD_BENCH).
if(TARGET pbd::bench_registration)
  target_sources(pbd PRIVATE cmd_bench_registration.cpp)
  target_link_libraries(pbd PRIVATE pbd::bench_registration)
  target_compile_definitions(pbd PRIVATE PBD_HAVE_BENCH_REGISTRATION=1)
endif()

# Perception subcommands.
target_sources(pbd PRIVATE perception_cli.cpp cmd_perceive.cpp cmd_dataset_objects.cpp cmd_eval_localization.cpp
  cmd_eval_localization_bop.cpp cmd_eval_segmentation.cpp)
target_link_libraries(pbd PRIVATE pbd::perception pbd::sim pbd::datasets nlohmann_json::nlohmann_json)
# `pbd --version`: the project's version and the git commit, regenerated at every build.
find_package(Git QUIET)
set(PBD_VERSION_CPP ${CMAKE_CURRENT_BINARY_DIR}/generated/version.cpp)
add_custom_target(pbd_version_source
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DPBD_VERSION=${PROJECT_VERSION} -DGIT=${GIT_EXECUTABLE}
          -DTEMPLATE=${CMAKE_CURRENT_SOURCE_DIR}/version.cpp.in -DOUTPUT=${PBD_VERSION_CPP}
          -P ${CMAKE_SOURCE_DIR}/cmake/PbdGitCommit.cmake
  BYPRODUCTS ${PBD_VERSION_CPP}
  COMMENT "pbd version and git commit"
  VERBATIM)
target_sources(pbd PRIVATE ${PBD_VERSION_CPP})
add_dependencies(pbd pbd_version_source)
# The ROS bridge when built: rosbag input of `pbd perceive --bag`.
target_link_libraries(pbd PRIVATE pbd_ros_config)
if(TARGET pbd::ros)
  target_link_libraries(pbd PRIVATE pbd::ros)
endif()

# `pbd bench ik` (bench/ik_bench): only when the benchmarks are built.
if(TARGET pbd_bench_ik)
  target_sources(pbd PRIVATE cmd_bench_ik.cpp)
  target_link_libraries(pbd PRIVATE pbd_bench_ik)
  target_compile_definitions(pbd PRIVATE PBD_HAVE_BENCH_IK)
endif()
# `pbd bench pipeline` (bench/pipeline_bench): only when the benchmarks are built.
if(TARGET pbd_bench_pipeline)
  target_sources(pbd PRIVATE cmd_bench_pipeline.cpp)
  target_link_libraries(pbd PRIVATE pbd_bench_pipeline)
  target_compile_definitions(pbd PRIVATE PBD_HAVE_BENCH_PIPELINE)
endif()
# Marker landmarks (cmd_markers.cpp).
find_package(nlohmann_json 3.10 REQUIRED)
target_link_libraries(pbd PRIVATE pbd::perception pbd::sim nlohmann_json::nlohmann_json)
if(TARGET pbd_bench_markers)
  target_link_libraries(pbd PRIVATE pbd_bench_markers)
  target_compile_definitions(pbd PRIVATE PBD_WITH_BENCH_MARKERS)
endif()

# Speech: `pbd listen`, `pbd say`, and `pbd bench speech` when the benchmarks are built.
target_link_libraries(pbd PRIVATE pbd::speech)
if(TARGET pbd_bench_speech)
  target_link_libraries(pbd PRIVATE pbd_bench_speech)
  target_compile_definitions(pbd PRIVATE PBD_HAVE_SPEECH_BENCH=1)
endif()

# `pbd serve`: the HTTP API, event stream and GUI files over one session.
# A library of its own so tests/apps can drive the API without the binary.
# libcpp-httplib-dev: Debian builds it as a shared library (libcpp-httplib.so), found by pkg-config.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(Threads REQUIRED)
add_library(pbd_serve STATIC
  serve_json.cpp
  serve_sim_world.cpp
  serve_api.cpp
  serve_preview.cpp
  serve_http.cpp
  serve_guard.cpp
  serve_stack.cpp
)
target_include_directories(pbd_serve PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pbd_serve PUBLIC pbd::core Eigen3::Eigen
  PRIVATE pbd_app_sim pbd::execution pbd::registration pbd::sim pbd::planning nlohmann_json::nlohmann_json PkgConfig::CPP_HTTPLIB Threads::Threads pbd_warnings)
# `pbd serve --robot ros`: the session over the ROS bridge when it is built.
target_link_libraries(pbd_serve PRIVATE pbd_ros_config)
if(TARGET pbd::ros)
  target_link_libraries(pbd_serve PRIVATE pbd::ros)
endif()
target_sources(pbd PRIVATE cmd_serve.cpp collision_check_flag.cpp)
target_link_libraries(pbd PRIVATE pbd_serve)

# The simulated PR2 + world + real perception, wired: `pbd demo-script`,
# `pbd execute`, `pbd trial`, and their tests.
# The 12-task benchmark (benchmark_tasks.cpp) lives here too: `pbd benchmark tasks`.
add_library(pbd_app_sim STATIC sim_pipeline.cpp benchmark_tasks.cpp benchmark_situations.cpp generalization.cpp
  situation_thumbnail.cpp)
target_include_directories(pbd_app_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pbd_app_sim PUBLIC pbd::core pbd::sim pbd::perception pbd::execution
  PRIVATE pbd::planning nlohmann_json::nlohmann_json pbd_warnings)
target_sources(pbd PRIVATE cmd_world.cpp cmd_benchmark.cpp)
target_link_libraries(pbd PRIVATE pbd_app_sim)
