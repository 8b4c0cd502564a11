# pbd::sim -- the simulated PR2 and world.
find_package(Threads REQUIRED)

add_library(pbd_sim
  src/sim_robot.cpp
)
add_library(pbd::sim ALIAS pbd_sim)
target_include_directories(pbd_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pbd_sim PUBLIC pbd::core pbd::planning PRIVATE Threads::Threads pbd_warnings)
target_compile_definitions(pbd_sim PRIVATE PBD_ROBOTS_DIR="${CMAKE_SOURCE_DIR}/robots")
