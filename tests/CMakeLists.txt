# GoogleTest suite, one executable per module, registered with ctest.
find_package(GTest REQUIRED)
include(GoogleTest)

# Small shared helpers: SE(3) near-equality, error-message matchers, temp dirs.
add_library(pbd_test_util STATIC
  util/test_util.cpp
)
target_include_directories(pbd_test_util PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pbd_test_util PUBLIC pbd::core GTest::gtest GTest::gmock PRIVATE pbd_warnings)
target_compile_definitions(pbd_test_util PUBLIC
  PBD_SHARED_DATA_DIR="${PBD_SHARED_DATA_DIR}"
  PBD_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  PBD_BINARY_DIR="${CMAKE_BINARY_DIR}")

# pbd_add_test(<name> SOURCES ... LIBS ...): one gtest executable, tests discovered by ctest.
function(pbd_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE pbd_test_util GTest::gtest_main ${T_LIBS} pbd_warnings)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

pbd_add_test(core_tests SOURCES
  core/se3_test.cpp
  core/frame_assignment_test.cpp
  core/edits_test.cpp
  core/history_test.cpp
  core/session_test.cpp
)

pbd_add_test(execution_tests SOURCES
  execution/trajectory_test.cpp
  LIBS pbd::execution
)

pbd_add_test(planning_tests SOURCES
  planning/robot_model_test.cpp
  planning/kinematics_test.cpp
  planning/ik_test.cpp
  LIBS pbd::planning
)

# The action library, JSON exchange and their crash test.
find_package(SQLite3 REQUIRED)
add_library(pbd_library_test_support STATIC core/library_test_support.cpp)
target_include_directories(pbd_library_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pbd_library_test_support PUBLIC pbd::core PRIVATE pbd_warnings)

# The writer child process the crash test kills (a plain program: no GoogleTest).
add_executable(pbd_library_writer core/library_writer_main.cpp)
target_link_libraries(pbd_library_writer PRIVATE pbd_library_test_support pbd_warnings)

pbd_add_test(library_tests
  SOURCES core/action_library_test.cpp core/json_exchange_test.cpp core/library_crash_test.cpp
  LIBS pbd_library_test_support SQLite::SQLite3)
target_compile_definitions(library_tests PRIVATE PBD_LIBRARY_WRITER_PATH="$<TARGET_FILE:pbd_library_writer>")
add_dependencies(library_tests pbd_library_writer)

# The real `pbd` binary, run as a user would.
pbd_add_test(cli_tests SOURCES apps/cli_test.cpp LIBS pbd_library_test_support)
target_compile_definitions(cli_tests PRIVATE PBD_CLI_PATH="$<TARGET_FILE:pbd>")
add_dependencies(cli_tests pbd)

pbd_add_test(sim_tests SOURCES
  sim/sim_robot_test.cpp
  LIBS pbd::sim pbd::planning
)

# Speech: recognition (Pocketsphinx), synthesis (eSpeak NG), WAV input, the listener,
# and `pbd listen` / `pbd say` through the binary.
pbd_add_test(speech_tests SOURCES
  speech/audio_test.cpp
  speech/grammar_test.cpp
  speech/recognizer_test.cpp
  speech/listener_test.cpp
  speech/synthesizer_test.cpp
  speech/cli_speech_test.cpp
  speech/session_voice_test.cpp
  LIBS pbd::speech
)
add_dependencies(speech_tests pbd)
