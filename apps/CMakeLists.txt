# The `pbd` command line (build/bin/pbd).
find_package(CLI11 REQUIRED)

add_executable(pbd
  main.cpp
  cmd_markers.cpp
)
target_link_libraries(pbd PRIVATE pbd::core CLI11::CLI11 pbd_warnings)
target_compile_definitions(pbd PRIVATE PBD_VERSION="${PROJECT_VERSION}")

# Marker landmarks (cmd_markers.cpp).
find_package(nlohmann_json 3.10 REQUIRED)
target_link_libraries(pbd PRIVATE pbd::perception pbd::sim nlohmann_json::nlohmann_json)
if(TARGET pbd_bench_markers)
  target_link_libraries(pbd PRIVATE pbd_bench_markers)
  target_compile_definitions(pbd PRIVATE PBD_WITH_BENCH_MARKERS)
endif()
