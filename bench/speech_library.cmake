# `pbd bench speech`'s library: spoken command accuracy, false accepts, confirmation, latency,
# over eSpeak NG, voices built from real speakers (flite, festival: run as programs) and real
# recordings. Included from bench/ and from tests/, because the speech tests use its voices
# and trials even in a build without the benchmarks (the sanitizer builds: PBD_BUILD_BENCH=OFF).
if(NOT TARGET pbd_bench_speech)
  add_library(pbd_bench_speech ${PROJECT_SOURCE_DIR}/bench/speech_bench.cpp ${PROJECT_SOURCE_DIR}/bench/speech_voices.cpp)
  target_include_directories(pbd_bench_speech PUBLIC ${PROJECT_SOURCE_DIR}/bench)
  target_link_libraries(pbd_bench_speech PUBLIC pbd::speech PRIVATE pbd_warnings)
endif()
