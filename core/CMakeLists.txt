# pbd::core -- the representation, edits, the session engine, the action library.
# May use: Eigen (public), SQLite and nlohmann-json (private).
find_package(SQLite3 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Threads REQUIRED)

add_library(pbd_core
  src/se3.cpp
  src/camera.cpp
  src/landmark.cpp
  src/action.cpp
  src/frame_assignment.cpp
  src/edits.cpp
  src/history.cpp
  src/commands.cpp
  src/confirmation.cpp
  src/robot.cpp
  src/session.cpp
  src/action_library.cpp
  src/json_exchange.cpp
)
add_library(pbd::core ALIAS pbd_core)
target_include_directories(pbd_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pbd_core
  PUBLIC Eigen3::Eigen
  PRIVATE SQLite::SQLite3 nlohmann_json::nlohmann_json Threads::Threads pbd_warnings)
