<?xml version="1.0"?>
<!-- pbd on a PR2: `pbd serve robot:=ros` over the robot's ROS 1 topics, actions and services
     (the PR2 controllers, /joint_states, the head Kinect's cloud, sound_play), with the browser GUI
     at http://<bind>:<port>. The master is the one roslaunch uses ($ROS_MASTER_URI).

       roslaunch pbd pbd_pr2.launch [cloud_topic:=...] [port:=8080] [bind:=...] [token:=...] [db:=...]

     Arguments (docs/install.md, "ROS"; each is the `pbd serve` flag of the same name): -->
<launch>
  <arg name="cloud_topic" default="/head_mount_kinect/depth_registered/points"
       doc="The head Kinect's sensor_msgs/PointCloud2 topic (RECORD OBJECT POSES reads one cloud from it)"/>
  <arg name="ros_timeout" default="5"
       doc="Seconds to wait at start for the master, /joint_states and each controller action and service"/>
  <arg name="port" default="8080" doc="TCP port of the GUI and the JSON API (0 picks a free one)"/>
  <arg name="bind" default="127.0.0.1" doc="Address to listen on; anything but loopback needs token"/>
  <arg name="token" default="" doc="Secret every API request must carry (empty: none; required off loopback)"/>
  <arg name="db" default="" doc="Action library file (empty: $PBD_LIBRARY, else ~/.local/share/pbd/actions.db)"/>
  <arg name="extra_args" default="" doc="More `pbd serve` flags, e.g. --speech (see pbd serve --help)"/>

  <node name="pbd" pkg="pbd" type="pbd" output="screen" required="true"
        args="serve --robot ros --cloud-topic $(arg cloud_topic) --ros-timeout $(arg ros_timeout)
              --port $(arg port) --bind $(arg bind) --token '$(arg token)' --db '$(arg db)' $(arg extra_args)"/>
</launch>
