# The install tree, the .deb and the ROS package, each tested from outside the checkout
# (tests/install/*.sh say how). Label install: they install into temporary folders under /tmp.
add_test(NAME install.tree COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh
         ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR} ${PBD_SHARED_DATA_DIR} ${PROJECT_VERSION})
add_test(NAME install.deb COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deb_test.sh
         ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR} ${PBD_SHARED_DATA_DIR} ${PROJECT_VERSION})
# One at a time: each runs `cmake --install` or cpack from the same build folder.
set_tests_properties(install.tree install.deb PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900 LABELS install
                     RESOURCE_LOCK pbd_build_install)
if(PBD_HAVE_ROS)
  add_test(NAME install.roslaunch COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/roslaunch_test.sh
           ${CMAKE_BINARY_DIR} $<TARGET_FILE:pbd_fake_pr2> ${PROJECT_VERSION})
  set_tests_properties(install.roslaunch PROPERTIES TIMEOUT 600 LABELS "install;ros" RESOURCE_LOCK pbd_build_install)
endif()

# `pbd --version` and `pbd version`: the project's version and a commit.
string(REPLACE "." "\\." version_regex ${PROJECT_VERSION})
add_test(NAME cli.version_flag COMMAND pbd --version)
add_test(NAME cli.version_command COMMAND pbd version)
set_tests_properties(cli.version_flag cli.version_command PROPERTIES
  PASS_REGULAR_EXPRESSION "^pbd ${version_regex} \\(git ([0-9a-f]+(-dirty)?|unknown)\\)\n$")
# roslaunch's __name:= and __log:= arguments are taken out; any other remapping is refused by name.
add_test(NAME cli.roslaunch_arguments COMMAND pbd --version __name:=pbd __log:=/tmp/pbd-1.log)
set_tests_properties(cli.roslaunch_arguments PROPERTIES PASS_REGULAR_EXPRESSION "^pbd [0-9.]+ \\(git")
add_test(NAME cli.remapping_refused COMMAND pbd version joint_states:=/other)
set_tests_properties(cli.remapping_refused PROPERTIES PASS_REGULAR_EXPRESSION "pbd: error: .*joint_states:=/other")
