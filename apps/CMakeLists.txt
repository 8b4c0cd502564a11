# The `pbd` command line (build/bin/pbd).
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)

add_executable(pbd
  main.cpp
  cmd_action.cpp
)
target_link_libraries(pbd PRIVATE pbd::core CLI11::CLI11 nlohmann_json::nlohmann_json pbd_warnings)
target_compile_definitions(pbd PRIVATE PBD_VERSION="${PROJECT_VERSION}")
