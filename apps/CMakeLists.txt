# The `pbd` command line (build/bin/pbd).
find_package(CLI11 REQUIRED)

add_executable(pbd
  main.cpp
)
target_link_libraries(pbd PRIVATE pbd::core CLI11::CLI11 pbd_warnings)
target_compile_definitions(pbd PRIVATE PBD_VERSION="${PROJECT_VERSION}")
