# The Debian packages (cpack -G DEB in the build folder), from the install rules of
# cmake/PbdInstall.cmake:
#   pbd      the CLI, the PR2 description, scenes, GUI and the ROS package, under /usr;
#            its library dependencies come from dpkg-shlibdeps (exactly what bin/pbd links)
#   pbd-dev  headers, static libraries and the CMake package; depends on the -dev packages
#            pbd's libraries link (what scripts/install-deps.sh installs for them)
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME pbd)
set(CPACK_PACKAGE_VENDOR "pbd")
set(CPACK_PACKAGE_CONTACT "pbd developers <pbd@example.org>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "Robot programming by demonstration with interactive action visualizations (PR2)")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL runtime development)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)

set(CPACK_DEBIAN_RUNTIME_PACKAGE_NAME pbd)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_SHLIBDEPS ON)
# Read at run time, not linked: the speech model and voice (pbd listen/say, pbd serve --speech).
set(CPACK_DEBIAN_RUNTIME_PACKAGE_DEPENDS "pocketsphinx-en-us, espeak-ng-data")
# roslaunch for launch/pbd_*.launch; a browser for the GUI.
set(CPACK_DEBIAN_RUNTIME_PACKAGE_SUGGESTS "ros-core, chromium | firefox-esr")
set(CPACK_COMPONENT_RUNTIME_DESCRIPTION
    "The pbd command line, its browser GUI, the PR2 description, default scenes and the ROS 1 launch files.")

set(CPACK_DEBIAN_DEVELOPMENT_PACKAGE_NAME pbd-dev)
set(CPACK_DEBIAN_DEVELOPMENT_PACKAGE_DEPENDS
    "pbd (= ${PROJECT_VERSION}), cmake, pkg-config, libeigen3-dev, libsqlite3-dev, nlohmann-json3-dev,
     liburdfdom-dev, libnlopt-cxx-dev, libfcl-dev, liboctomap-dev, libopencv-dev, libceres-dev, libapriltag-dev,
     libmujoco-dev, libpocketsphinx-dev, libsphinxbase-dev, libespeak-ng-dev, libasound2-dev")
string(REGEX REPLACE "[ \n]+" " " CPACK_DEBIAN_DEVELOPMENT_PACKAGE_DEPENDS "${CPACK_DEBIAN_DEVELOPMENT_PACKAGE_DEPENDS}")
set(CPACK_COMPONENT_DEVELOPMENT_DESCRIPTION
    "Headers, static libraries and the CMake package of pbd: find_package(pbd 0.2 COMPONENTS ...).")
include(CPack)
