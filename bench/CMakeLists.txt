# Benchmarks and side-by-side comparisons; each is a library the `pbd bench <name>`
# subcommand (apps/) and the tests call.
find_package(nlohmann_json 3.10 REQUIRED)

add_library(pbd_bench_registration
  registration_bench.cpp
)
add_library(pbd::bench_registration ALIAS pbd_bench_registration)
target_include_directories(pbd_bench_registration PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pbd_bench_registration PUBLIC pbd::registration PRIVATE nlohmann_json::nlohmann_json pbd_warnings)
