# Installing pbd: `cmake --install build --prefix P` and the .deb (cmake/PbdPackage.cmake).
#
# Included once, before the modules. A module exports its library by calling
# pbd_install_library(<target>) at the end of its CMakeLists.txt; everything else (the CLI, the
# run-time files, the CMake package) is installed from here, after the last module is read.
#
# Layout under the prefix (GNUInstallDirs):
#   bin/pbd                                the CLI
#   include/pbd/<module>/*.h               public headers (Eigen + the standard library only)
#   lib/libpbd_<module>.a                  the libraries
#   lib/cmake/pbd/pbdConfig.cmake          find_package(pbd 0.2 COMPONENTS ...): pbd::<module>
#   share/pbd/{robots,datasets,gui}        run-time files; core/data_dir.h finds them from bin/
#   share/pbd/{package.xml,launch/}        the ROS 1 package (ros/package/)
# Components of the install: "runtime" (the CLI and its files: the pbd .deb) and "development"
# (headers, libraries, CMake package: the pbd-dev .deb).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(PBD_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/pbd)
set(PBD_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/pbd)

# pbd_install_library(<target>): installs the library pbd_<name> as pbd::<name>, with the
# headers of its include/ folder (and of its generated/ folder, for config.h files).
function(pbd_install_library target)
  string(REGEX REPLACE "^pbd_" "" name ${target})
  set_property(TARGET ${target} PROPERTY EXPORT_NAME ${name})
  set_property(GLOBAL APPEND PROPERTY PBD_INSTALLED_LIBRARIES ${target})
  install(TARGETS ${target} EXPORT pbdTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT development
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT development)
  foreach(dir ${CMAKE_CURRENT_SOURCE_DIR}/include ${CMAKE_CURRENT_BINARY_DIR}/generated)
    if(IS_DIRECTORY ${dir})
      install(DIRECTORY ${dir}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT development
              FILES_MATCHING PATTERN "*.h")
    endif()
  endforeach()
endfunction()

# The module CMakeLists give their include folders as plain paths and link pbd_warnings (our
# compiler warnings) privately; an installed target must not name either. Rewritten here, once,
# so the modules stay as they are: include folders become build-tree-only with include/ in
# their place, and pbd_warnings is dropped from what a static library passes on to its users.
function(_pbd_make_exportable target)
  get_target_property(dirs ${target} INTERFACE_INCLUDE_DIRECTORIES)
  set(exported "")
  foreach(dir IN LISTS dirs)
    if(dir MATCHES "^\\$<")
      list(APPEND exported "${dir}")
    else()
      list(APPEND exported "$<BUILD_INTERFACE:${dir}>")
    endif()
  endforeach()
  list(APPEND exported "$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>")
  set_property(TARGET ${target} PROPERTY INTERFACE_INCLUDE_DIRECTORIES "${exported}")
  get_target_property(links ${target} INTERFACE_LINK_LIBRARIES)
  if(links)
    list(REMOVE_ITEM links "$<LINK_ONLY:pbd_warnings>")
    set_property(TARGET ${target} PROPERTY INTERFACE_LINK_LIBRARIES "${links}")
  endif()
endfunction()

# The ROS 1 package (ros/package/): share/pbd is the package folder (ROS_PACKAGE_PATH=<prefix>/share
# finds it; /usr/share is on Debian's default path). roslaunch looks for a node's executable inside
# the package folder, so node/pbd there is a relative link to bin/pbd.
function(_pbd_install_ros_package)
  set(out ${CMAKE_BINARY_DIR}/generated/ros_package)
  configure_file(${CMAKE_SOURCE_DIR}/ros/package/package.xml.in ${out}/package.xml @ONLY)
  file(RELATIVE_PATH to_bin /${PBD_INSTALL_DATADIR}/node /${CMAKE_INSTALL_BINDIR})
  file(MAKE_DIRECTORY ${out}/node)
  file(CREATE_LINK ${to_bin}/pbd ${out}/node/pbd SYMBOLIC)
  install(FILES ${out}/package.xml DESTINATION ${PBD_INSTALL_DATADIR} COMPONENT runtime)
  install(FILES ${out}/node/pbd DESTINATION ${PBD_INSTALL_DATADIR}/node COMPONENT runtime)
  install(DIRECTORY ${CMAKE_SOURCE_DIR}/ros/package/launch DESTINATION ${PBD_INSTALL_DATADIR} COMPONENT runtime)
endfunction()

function(_pbd_install_finish)
  get_property(libraries GLOBAL PROPERTY PBD_INSTALLED_LIBRARIES)
  foreach(target ${libraries})
    _pbd_make_exportable(${target})
  endforeach()

  install(TARGETS pbd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
  # What pbd reads at run time (core/data_dir.h). The GUI without its npm tooling: the page, its
  # script and style, and three.js as scripts/build-gui.sh copied it into gui/vendor/.
  install(DIRECTORY ${CMAKE_SOURCE_DIR}/robots ${CMAKE_SOURCE_DIR}/datasets DESTINATION ${PBD_INSTALL_DATADIR}
          COMPONENT runtime
          PATTERN "CMakeLists.txt" EXCLUDE PATTERN "include" EXCLUDE PATTERN "src" EXCLUDE)
  install(DIRECTORY ${CMAKE_SOURCE_DIR}/gui DESTINATION ${PBD_INSTALL_DATADIR} COMPONENT runtime
          PATTERN "node_modules" EXCLUDE PATTERN "package.json" EXCLUDE PATTERN "package-lock.json" EXCLUDE)
  install(DIRECTORY ${CMAKE_SOURCE_DIR}/examples/actions DESTINATION ${PBD_INSTALL_DATADIR}/examples
          COMPONENT runtime)

  _pbd_install_ros_package()

  install(EXPORT pbdTargets NAMESPACE pbd:: DESTINATION ${PBD_INSTALL_CMAKEDIR} COMPONENT development)
  set(PBD_EXPORTED_COMPONENTS "")
  foreach(target ${libraries})
    get_target_property(name ${target} EXPORT_NAME)
    list(APPEND PBD_EXPORTED_COMPONENTS ${name})
  endforeach()
  set(PBD_WITH_COLLISION_FLAG ${PBD_WITH_COLLISION})
  set(PBD_WITH_MUJOCO_FLAG ${PBD_WITH_MUJOCO})
  configure_package_config_file(${CMAKE_SOURCE_DIR}/cmake/pbdConfig.cmake.in
                                ${CMAKE_BINARY_DIR}/generated/cmake/pbdConfig.cmake
                                INSTALL_DESTINATION ${PBD_INSTALL_CMAKEDIR}
                                PATH_VARS PBD_INSTALL_DATADIR)
  # 0.x: a minor version may break the API (semantic versioning), so 0.2 accepts 0.2.* only.
  write_basic_package_version_file(${CMAKE_BINARY_DIR}/generated/cmake/pbdConfigVersion.cmake
                                   VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
  install(FILES ${CMAKE_BINARY_DIR}/generated/cmake/pbdConfig.cmake
                ${CMAKE_BINARY_DIR}/generated/cmake/pbdConfigVersion.cmake
          DESTINATION ${PBD_INSTALL_CMAKEDIR} COMPONENT development)
endfunction()

# After the last line of the top-level CMakeLists.txt: every module has been read by then.
cmake_language(DEFER DIRECTORY ${CMAKE_SOURCE_DIR} CALL _pbd_install_finish)
