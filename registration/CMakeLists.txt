# pbd::registration -- pairing an action's landmarks with the landmarks seen now
# (DESIGN.md, Execution step 2): similarity per type, greedy / Hungarian / geometric
# matchers, and a seeded scene generator for tests and the benchmark.
# May use: core (and Eigen through it).
add_library(pbd_registration
  src/similarity.cpp
  src/assignment.cpp
  src/registration.cpp
  src/geometric_matcher.cpp
  src/scene_generator.cpp
)
add_library(pbd::registration ALIAS pbd_registration)
target_include_directories(pbd_registration PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pbd_registration PUBLIC pbd::core PRIVATE pbd_warnings)

# Installed as pbd::registration (cmake/PbdInstall.cmake).
pbd_install_library(pbd_registration)
