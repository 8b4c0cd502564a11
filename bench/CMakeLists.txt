# Benchmarks: libraries the `pbd bench <name>` subcommands call.

# `pbd bench speech`: spoken command accuracy, false accepts, latency.
add_library(pbd_bench_speech speech_bench.cpp)
target_include_directories(pbd_bench_speech PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pbd_bench_speech PUBLIC pbd::speech PRIVATE pbd_warnings)
