# pbd::core -- the representation, edits, the session engine, the action library.
# May use: Eigen (public), SQLite and nlohmann-json (private).
find_package(SQLite3 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Threads REQUIRED)

add_library(pbd_core
  src/se3.cpp
  src/camera.cpp
  src/landmark.cpp
  src/landmark_naming.cpp
  src/refusal.cpp
  src/action.cpp
  src/frame_assignment.cpp
  src/edits.cpp
  src/free_dimensions.cpp
  src/mirror.cpp
  src/motion.cpp
  src/frame_warnings.cpp
  src/contact_intent.cpp
  src/history.cpp
  src/commands.cpp
  src/confirmation.cpp
  src/robot.cpp
  src/repeat.cpp
  src/program.cpp
  src/session.cpp
  src/action_library.cpp
  src/json_exchange.cpp
  src/data_dir.cpp
  src/statistics.cpp
  src/stopwatch.cpp
  src/format.cpp
)
add_library(pbd::core ALIAS pbd_core)
# The checkout's run-time files (robots/, datasets/, gui/) for a build tree: data_dir.cpp only.
set_source_files_properties(src/data_dir.cpp PROPERTIES COMPILE_DEFINITIONS PBD_CHECKOUT_DIR="${CMAKE_SOURCE_DIR}")
target_include_directories(pbd_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pbd_core
  PUBLIC Eigen3::Eigen
  PRIVATE SQLite::SQLite3 nlohmann_json::nlohmann_json Threads::Threads pbd_warnings)

# Installed as pbd::core (cmake/PbdInstall.cmake).
pbd_install_library(pbd_core)
