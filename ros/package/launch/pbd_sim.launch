<?xml version="1.0"?>
<!-- pbd with the simulated PR2 (no robot needed): `pbd serve` with its kinematic PR2 at a table,
     the real perception on the simulated head Kinect and the browser GUI at http://<bind>:<port>.
     It uses no ROS topic; the launch file is there so a lab starts pbd the way it starts everything.

       roslaunch pbd pbd_sim.launch [scene:=tabletop] [port:=8080] [bind:=...] [token:=...] [db:=...]

     Arguments (docs/install.md, "ROS"; each is the `pbd serve` flag of the same name): -->
<launch>
  <arg name="scene" default="tabletop"
       doc="World to simulate: a scene file (datasets/scenes/*.json schema) or 'tabletop' (the shipped default)"/>
  <arg name="port" default="8080" doc="TCP port of the GUI and the JSON API (0 picks a free one)"/>
  <arg name="bind" default="127.0.0.1" doc="Address to listen on; anything but loopback needs token"/>
  <arg name="token" default="" doc="Secret every API request must carry (empty: none; required off loopback)"/>
  <arg name="db" default="" doc="Action library file (empty: $PBD_LIBRARY, else ~/.local/share/pbd/actions.db)"/>
  <arg name="extra_args" default="" doc="More `pbd serve` flags, e.g. --speech (see pbd serve --help)"/>

  <node name="pbd" pkg="pbd" type="pbd" output="screen" required="true"
        args="serve --robot sim --scene $(arg scene) --port $(arg port) --bind $(arg bind) --token '$(arg token)'
              --db '$(arg db)' $(arg extra_args)"/>
</launch>
