# The `pbd` command line (build/bin/pbd).
find_package(CLI11 REQUIRED)

add_executable(pbd
  main.cpp
)

# Perception subcommands (issue 3).
target_sources(pbd PRIVATE perception_cli.cpp cmd_perceive.cpp cmd_dataset_objects.cpp cmd_eval_localization.cpp
  cmd_eval_segmentation.cpp)
find_package(nlohmann_json 3.10 REQUIRED)
target_link_libraries(pbd PRIVATE pbd::perception pbd::sim pbd::datasets nlohmann_json::nlohmann_json)
target_link_libraries(pbd PRIVATE pbd::core CLI11::CLI11 pbd_warnings)
target_compile_definitions(pbd PRIVATE PBD_VERSION="${PROJECT_VERSION}")
