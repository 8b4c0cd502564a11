# pbd::ros -- the ROS 1 bridge: a Robot over the PR2's topics, actions and services.
# May use: core, planning (forward kinematics of the arms); ROS 1 as Debian 12 ships it (private).
#
# Only added when the top-level CMakeLists found ROS (PBD_WITH_ROS): the variables
# PBD_ROS_PYTHON (a Python 3 that imports genmsg) and the imported target PkgConfig::PBD_ROS
# come from there.

# --- Message generation -------------------------------------------------------------------
# The PR2's own message packages (pr2_controllers_msgs, pr2_mechanism_msgs, sound_play) are
# not in Debian: their definitions, written from the published fields, live in msg/ and are
# turned into C++ headers here by Debian's actionlib_msgs/genaction.py and gencpp, at build
# time. Same definitions -> same MD5 sums as on the robot, so the types interoperate.
set(PBD_ROS_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(PBD_ROS_MSG_SRC ${CMAKE_CURRENT_SOURCE_DIR}/msg)
set(PBD_ROS_SYSTEM_MSGS std_msgs geometry_msgs trajectory_msgs actionlib_msgs sensor_msgs)
set(PBD_ROS_INCLUDE_FLAGS)
foreach(pkg ${PBD_ROS_SYSTEM_MSGS})
  if(NOT EXISTS /usr/share/${pkg}/msg)
    message(FATAL_ERROR "PBD_WITH_ROS: /usr/share/${pkg}/msg is missing (install ros-${pkg} with scripts/install-deps.sh)")
  endif()
  list(APPEND PBD_ROS_INCLUDE_FLAGS -I${pkg}:/usr/share/${pkg}/msg)
endforeach()
# Generated packages find each other's messages in the build tree (actions expand into .msg there).
foreach(pkg pr2_controllers_msgs pr2_mechanism_msgs sound_play)
  list(APPEND PBD_ROS_INCLUDE_FLAGS -I${pkg}:${PBD_ROS_GEN_DIR}/msg/${pkg} -I${pkg}:${PBD_ROS_MSG_SRC}/${pkg})
endforeach()

set(PBD_ROS_GENERATED_HEADERS)
set(PBD_ROS_GENCPP_TEMPLATES /usr/share/gencpp)

# pbd_ros_gencpp(<package> <definition file>): a header <package>/<Name>.h in the build tree.
function(pbd_ros_gencpp pkg file)
  get_filename_component(name ${file} NAME_WE)
  set(out ${PBD_ROS_GEN_DIR}/include/${pkg}/${name}.h)
  set(extra)
  get_filename_component(ext ${file} EXT)
  if(ext STREQUAL ".srv")
    list(APPEND extra ${PBD_ROS_GEN_DIR}/include/${pkg}/${name}Request.h ${PBD_ROS_GEN_DIR}/include/${pkg}/${name}Response.h)
  endif()
  add_custom_command(
    OUTPUT ${out} ${extra}
    COMMAND ${PBD_ROS_PYTHON} /usr/lib/gencpp/gen_cpp.py ${file} -p ${pkg} -o ${PBD_ROS_GEN_DIR}/include/${pkg}
            -e ${PBD_ROS_GENCPP_TEMPLATES} ${PBD_ROS_INCLUDE_FLAGS}
    DEPENDS ${file} ${ARGN}
    COMMENT "gencpp ${pkg}/${name}"
    VERBATIM)
  set(PBD_ROS_GENERATED_HEADERS ${PBD_ROS_GENERATED_HEADERS} ${out} ${extra} PARENT_SCOPE)
endfunction()

# pbd_ros_genaction(<package> <Name>): expands msg/<package>/<Name>.action into its seven
# messages, then generates their headers.
function(pbd_ros_genaction pkg name)
  set(action ${PBD_ROS_MSG_SRC}/${pkg}/${name}.action)
  set(dir ${PBD_ROS_GEN_DIR}/msg/${pkg})
  set(parts Action ActionGoal ActionResult ActionFeedback Goal Result Feedback)
  set(msgs)
  foreach(part ${parts})
    list(APPEND msgs ${dir}/${name}${part}.msg)
  endforeach()
  add_custom_command(
    OUTPUT ${msgs}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${dir}
    COMMAND ${PBD_ROS_PYTHON} /usr/lib/actionlib_msgs/genaction.py -o ${dir} ${action}
    DEPENDS ${action}
    COMMENT "genaction ${pkg}/${name}"
    VERBATIM)
  # Every expanded message may refer to any other one (ActionGoal -> Goal): depend on all.
  foreach(m ${msgs})
    pbd_ros_gencpp(${pkg} ${m} ${msgs} ${ARGN})
  endforeach()
  set(PBD_ROS_GENERATED_HEADERS ${PBD_ROS_GENERATED_HEADERS} PARENT_SCOPE)
endfunction()

pbd_ros_gencpp(pr2_controllers_msgs ${PBD_ROS_MSG_SRC}/pr2_controllers_msgs/Pr2GripperCommand.msg)
pbd_ros_genaction(pr2_controllers_msgs JointTrajectory)
pbd_ros_genaction(pr2_controllers_msgs Pr2GripperCommand ${PBD_ROS_MSG_SRC}/pr2_controllers_msgs/Pr2GripperCommand.msg)
pbd_ros_genaction(pr2_controllers_msgs PointHead)
pbd_ros_gencpp(pr2_mechanism_msgs ${PBD_ROS_MSG_SRC}/pr2_mechanism_msgs/SwitchController.srv)
pbd_ros_gencpp(sound_play ${PBD_ROS_MSG_SRC}/sound_play/SoundRequest.msg)

add_custom_target(pbd_ros_messages DEPENDS ${PBD_ROS_GENERATED_HEADERS})

# The generated headers as a target of their own: the fake PR2 test node uses them too.
add_library(pbd_ros_msgs INTERFACE)
add_dependencies(pbd_ros_msgs pbd_ros_messages)
target_include_directories(pbd_ros_msgs SYSTEM INTERFACE ${PBD_ROS_GEN_DIR}/include)
target_link_libraries(pbd_ros_msgs INTERFACE PkgConfig::PBD_ROS)

# --- The bridge library ---------------------------------------------------------------------
# rosbag: Debian 12 builds librosbag_storage against the ROS 2 pluginlib/class_loader, whose
# headers bag.h includes; rosbag_storage.pc names a "pluginlib" .pc that does not exist, so
# the storage library and those header folders are given here by hand.
find_library(PBD_ROSBAG_STORAGE rosbag_storage REQUIRED)
find_library(PBD_ROS_CLASS_LOADER class_loader REQUIRED)
find_library(PBD_AMENT_INDEX ament_index_cpp REQUIRED)
find_library(PBD_ROSLZ4 roslz4 REQUIRED)
find_library(PBD_CONSOLE_BRIDGE console_bridge REQUIRED)
# bz2: src/bag_structure.cpp decompresses bz2 chunks itself to check them before rosbag reads them.
find_library(PBD_BZ2 bz2 REQUIRED)
add_library(pbd_rosbag INTERFACE)
target_include_directories(pbd_rosbag SYSTEM INTERFACE /usr/include/pluginlib /usr/include/class_loader
                           /usr/include/rcpputils /usr/include/rcutils /usr/include/ament_index_cpp)
target_link_libraries(pbd_rosbag INTERFACE ${PBD_ROSBAG_STORAGE} ${PBD_ROS_CLASS_LOADER} ${PBD_AMENT_INDEX}
                      ${PBD_ROSLZ4} ${PBD_BZ2} ${PBD_CONSOLE_BRIDGE} PkgConfig::PBD_ROS)

add_library(pbd_ros
  src/ros_robot.cpp
  src/bag.cpp
  src/bag_structure.cpp
  src/ros_cloud_source.cpp
  src/action_markers.cpp
)
add_library(pbd::ros ALIAS pbd_ros)
target_include_directories(pbd_ros PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pbd_ros PUBLIC pbd::core PRIVATE pbd::planning pbd::perception pbd_ros_msgs pbd_rosbag pbd_warnings)
