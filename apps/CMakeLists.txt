# The `pbd` command line (build/bin/pbd).
find_package(CLI11 REQUIRED)

add_executable(pbd
  main.cpp
  cmd_speech.cpp
)
target_link_libraries(pbd PRIVATE pbd::core CLI11::CLI11 pbd_warnings)
target_compile_definitions(pbd PRIVATE PBD_VERSION="${PROJECT_VERSION}")

# Speech: `pbd listen`, `pbd say`, and `pbd bench speech` when the benchmarks are built.
target_link_libraries(pbd PRIVATE pbd::speech)
if(TARGET pbd_bench_speech)
  target_link_libraries(pbd PRIVATE pbd_bench_speech)
  target_compile_definitions(pbd PRIVATE PBD_HAVE_SPEECH_BENCH=1)
endif()
