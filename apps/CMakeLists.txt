# The `pbd` command line (build/bin/pbd).
find_package(CLI11 REQUIRED)

add_executable(pbd
  main.cpp
  cmd_speech.cpp
)
target_link_libraries(pbd PRIVATE pbd::core CLI11::CLI11 pbd_warnings)
# Benchmarks only when bench/ is built (PBD_BUILD_BENCH).
if(TARGET pbd::bench_registration)
  target_sources(pbd PRIVATE cmd_bench_registration.cpp)
  target_link_libraries(pbd PRIVATE pbd::bench_registration)
  target_compile_definitions(pbd PRIVATE PBD_HAVE_BENCH_REGISTRATION=1)
endif()
target_compile_definitions(pbd PRIVATE PBD_VERSION="${PROJECT_VERSION}")

# `pbd bench ik` (bench/ik_bench): only when the benchmarks are built.
if(TARGET pbd_bench_ik)
  target_sources(pbd PRIVATE cmd_bench_ik.cpp)
  target_link_libraries(pbd PRIVATE pbd_bench_ik)
  target_compile_definitions(pbd PRIVATE PBD_HAVE_BENCH_IK PBD_ROBOTS_DIR="${CMAKE_SOURCE_DIR}/robots")
endif()

# Speech: `pbd listen`, `pbd say`, and `pbd bench speech` when the benchmarks are built.
target_link_libraries(pbd PRIVATE pbd::speech)
if(TARGET pbd_bench_speech)
  target_link_libraries(pbd PRIVATE pbd_bench_speech)
  target_compile_definitions(pbd PRIVATE PBD_HAVE_SPEECH_BENCH=1)
endif()
