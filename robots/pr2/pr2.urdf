<?xml version="1.0"?>
<!--
  pbd's PR2 description: the kinematic chain, limits and collision primitives of the PR2.

  Written for pbd. The numbers (joint origins, axes, position/velocity/effort limits) are the
  facts of the official PR2 description (PR2/pr2_common, pr2_description at commit c36a5c9c,
  robots/pr2.urdf.xacro with KINECT1:=true; the joint names are the official ones, so every
  offset below can be checked against the joint of the same name there). tests/planning checks
  that forward kinematics of this file matches the official description to 1e-6 m.

  Left out on purpose: casters and wheels, the torso motor screw, the stereo/Prosilica/forearm
  cameras, the gripper motor slider and screw, inertials and visuals. What is kept: base, torso,
  both 7-DoF arms with grippers, the head with the head-mounted Kinect frames.

  Collision geometry is primitives sized to the bounding boxes of the official collision meshes
  (meshes/**/*_L.stl and friends, expressed in the same link frames); the comment at each link
  gives the mesh extent it covers. A <collision name="capsule"> holding a <cylinder> is read by
  pbd as a capsule (the cylinder's length is the capsule's segment; its ends are hemispheres of
  the same radius): URDF has no capsule element, and other URDF tools see the cylinder.

  Units: metres, radians, kilograms; joint effort N or Nm, velocity m/s or rad/s.
-->
<robot name="pr2">
  <!-- ===================== base (urdf/base_v0) ===================== -->
  <link name="base_footprint"/>
  <joint name="base_footprint_joint" type="fixed">
    <parent link="base_footprint"/>
    <child link="base_link"/>
    <origin xyz="0 0 0.051" rpy="0 0 0"/>
  </joint>
  <link name="base_link">
    <!-- base_L.stl: x, y +-0.334, z 0 .. ~0.30 (the deck), and a rear column x -0.334 .. -0.255,
         y +-0.222 up to z 0.656. -->
    <collision>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <geometry><box size="0.668 0.668 0.30"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.2945 0 0.478" rpy="0 0 0"/>
      <geometry><box size="0.079 0.444 0.356"/></geometry>
    </collision>
  </link>

  <!-- ===================== torso (urdf/torso_v0) ===================== -->
  <!-- Travel 0 .. 0.33 m; velocity 0.013 m/s (torso_lift_joint). -->
  <joint name="torso_lift_joint" type="prismatic">
    <parent link="base_link"/>
    <child link="torso_lift_link"/>
    <origin xyz="-0.05 0 0.739675" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="0.33" effort="10000" velocity="0.013"/>
  </joint>
  <link name="torso_lift_link">
    <!-- torso_lift_L.stl: the column x -0.288 .. -0.017, y +-0.21, z -0.506 .. 0.314 and the
         plate that carries the shoulders (x to 0.112 at z ~0.15); the shoulders' own drums are
         on the arm links. -->
    <collision>
      <origin xyz="-0.1525 0 -0.096" rpy="0 0 0"/>
      <geometry><box size="0.271 0.42 0.82"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.0475 0 0.21" rpy="0 0 0"/>
      <geometry><box size="0.129 0.12 0.2"/></geometry>
    </collision>
  </link>

  <!-- Tilting laser (urdf/tilting_laser_v0) at the front of the torso. -->
  <joint name="laser_tilt_mount_joint" type="revolute">
    <parent link="torso_lift_link"/>
    <child link="laser_tilt_mount_link"/>
    <origin xyz="0.09893 0 0.227" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.7854" upper="1.48353" effort="0.65" velocity="10.0"/>
  </joint>
  <link name="laser_tilt_mount_link">
    <!-- tilting_hokuyo_L.stl: x -0.064 .. 0.058, y +-0.081, z -0.058 .. 0.066. -->
    <collision>
      <origin xyz="-0.003 0 0.0037" rpy="0 0 0"/>
      <geometry><box size="0.121 0.163 0.124"/></geometry>
    </collision>
  </link>

  <!-- ===================== head (urdf/head_v0) ===================== -->
  <joint name="head_pan_joint" type="revolute">
    <parent link="torso_lift_link"/>
    <child link="head_pan_link"/>
    <origin xyz="-0.01707 0 0.38145" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.007" upper="3.007" effort="2.645" velocity="6"/>
  </joint>
  <link name="head_pan_link">
    <!-- head_pan_L.stl: x -0.113 .. 0.145, y -0.160 .. 0.161, z -0.066 .. 0.079. -->
    <collision>
      <origin xyz="0.0159 0 0.0068" rpy="0 0 0"/>
      <geometry><box size="0.258 0.321 0.145"/></geometry>
    </collision>
  </link>

  <joint name="head_tilt_joint" type="revolute">
    <parent link="head_pan_link"/>
    <child link="head_tilt_link"/>
    <origin xyz="0.068 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.471238" upper="1.39626" effort="18" velocity="5"/>
  </joint>
  <link name="head_tilt_link">
    <!-- head_tilt_L.stl: x -0.183 .. 0.081, y +-0.147, z 0.046 .. 0.155. -->
    <collision>
      <origin xyz="-0.051 0 0.1006" rpy="0 0 0"/>
      <geometry><box size="0.264 0.294 0.109"/></geometry>
    </collision>
  </link>

  <joint name="head_plate_frame_joint" type="fixed">
    <parent link="head_tilt_link"/>
    <child link="head_plate_frame"/>
    <origin xyz="0.0232 0 0.0645" rpy="0 0 0"/>
  </joint>
  <link name="head_plate_frame"/>

  <!-- Head-mounted Kinect (urdf/sensors/kinect_camera.urdf.xacro via pr2.urdf.xacro KINECT1). -->
  <joint name="head_mount_joint" type="fixed">
    <parent link="head_plate_frame"/>
    <child link="head_mount_link"/>
    <origin xyz="-0.138 0 0.091" rpy="0 0 0"/>
  </joint>
  <link name="head_mount_link"/>
  <joint name="head_mount_kinect_ir_joint" type="fixed">
    <parent link="head_mount_link"/>
    <child link="head_mount_kinect_ir_link"/>
    <origin xyz="-0.032267 0.0125 0.136453" rpy="0 0 0"/>
  </joint>
  <link name="head_mount_kinect_ir_link"/>
  <joint name="head_mount_kinect_ir_optical_frame_joint" type="fixed">
    <parent link="head_mount_kinect_ir_link"/>
    <child link="head_mount_kinect_ir_optical_frame"/>
    <origin xyz="0 0.01 0" rpy="-1.5707963267948966 0 -1.5707963267948966"/>
  </joint>
  <link name="head_mount_kinect_ir_optical_frame"/>
  <joint name="head_mount_kinect_rgb_joint" type="fixed">
    <parent link="head_mount_kinect_ir_link"/>
    <child link="head_mount_kinect_rgb_link"/>
    <origin xyz="0 -0.03 0" rpy="0 0 0"/>
  </joint>
  <link name="head_mount_kinect_rgb_link"/>
  <!-- Optical frame: z forward, x right, y down (REP 103). -->
  <joint name="head_mount_kinect_rgb_optical_frame_joint" type="fixed">
    <parent link="head_mount_kinect_rgb_link"/>
    <child link="head_mount_kinect_rgb_optical_frame"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 -1.5707963267948966"/>
  </joint>
  <link name="head_mount_kinect_rgb_optical_frame"/>

  <!-- ===================== right arm (r_): urdf/shoulder_v0, upper_arm_v0, forearm_v0, gripper_v0 ===================== -->
  <!-- Shoulder pan axis 0.188 m to the right of the torso (r_shoulder_pan_joint origin). Limits
       (the official r_shoulder_pan_joint's; the left arm's are these mirrored). -->
  <joint name="r_shoulder_pan_joint" type="revolute">
    <parent link="torso_lift_link"/>
    <child link="r_shoulder_pan_link"/>
    <origin xyz="0 -0.188 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.2853981633974483" upper="0.7146018366025517" effort="30" velocity="2.088"/>
  </joint>
  <link name="r_shoulder_pan_link">
    <!-- shoulder_pan.stl: r 0.127 about the pan axis, z -0.491 .. 0.142 (column), plus the lift-motor housing in front (x to 0.229). -->
    <collision>
      <origin xyz="0 0 -0.1745" rpy="0 0 0"/>
      <geometry><cylinder radius="0.127" length="0.633"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.14 0 0" rpy="0 0 0"/>
      <geometry><box size="0.178 0.254 0.26"/></geometry>
    </collision>
  </link>

  <joint name="r_shoulder_lift_joint" type="revolute">
    <parent link="r_shoulder_pan_link"/>
    <child link="r_shoulder_lift_link"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5236" upper="1.3963" effort="30" velocity="2.082"/>
  </joint>
  <link name="r_shoulder_lift_link">
    <!-- shoulder_lift.stl: x -0.127 .. 0.122, y +-0.077, z +-0.127: a drum about the lift axis (y). -->
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.127" length="0.153"/></geometry>
    </collision>
  </link>

  <joint name="r_upper_arm_roll_joint" type="revolute">
    <parent link="r_shoulder_lift_link"/>
    <child link="r_upper_arm_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.9" upper="0.8" effort="30" velocity="3.27"/>
  </joint>
  <link name="r_upper_arm_roll_link">
    <!-- upper_arm_roll_L.stl: a disc r 0.072 at x 0.119 .. 0.140. -->
    <collision>
      <origin xyz="0.1295 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.0722" length="0.0215"/></geometry>
    </collision>
  </link>

  <joint name="r_upper_arm_joint" type="fixed">
    <parent link="r_upper_arm_roll_link"/>
    <child link="r_upper_arm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="r_upper_arm_link">
    <!-- upper_arm.stl: x -0.052 .. 0.484, y +-0.077, z -0.086 .. 0.083; the body from x 0.126 on.
         A capsule along x: segment 0.211 .. 0.399, r 0.085 (extent 0.126 .. 0.484). -->
    <collision name="capsule">
      <origin xyz="0.305 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.085" length="0.188"/></geometry>
    </collision>
  </link>

  <!-- The elbow sits 0.4 m along the upper arm (r_elbow_flex_joint origin). -->
  <joint name="r_elbow_flex_joint" type="revolute">
    <parent link="r_upper_arm_link"/>
    <child link="r_elbow_flex_link"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.3213" upper="0.0" effort="30" velocity="3.3"/>
  </joint>
  <link name="r_elbow_flex_link">
    <!-- elbow_flex.stl: x -0.080 .. 0.093, y -0.047 .. 0.046, z +-0.080. -->
    <collision>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <geometry><box size="0.173 0.093 0.16"/></geometry>
    </collision>
  </link>

  <!-- Continuous: no position limits (forearm roll turns endlessly). -->
  <joint name="r_forearm_roll_joint" type="continuous">
    <parent link="r_elbow_flex_link"/>
    <child link="r_forearm_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="30" velocity="3.6"/>
  </joint>
  <link name="r_forearm_roll_link">
    <!-- forearm_roll_L.stl: x -0.0245 .. 0.1065, r 0.041. -->
    <collision name="capsule">
      <origin xyz="0.041 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.041" length="0.049"/></geometry>
    </collision>
  </link>

  <joint name="r_forearm_joint" type="fixed">
    <parent link="r_forearm_roll_link"/>
    <child link="r_forearm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="r_forearm_link">
    <!-- forearm.stl: x 0.095 .. 0.357, y +-0.060, z -0.054 .. 0.066: capsule segment 0.157 .. 0.295, r 0.062. -->
    <collision name="capsule">
      <origin xyz="0.226 0 0.006" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.062" length="0.138"/></geometry>
    </collision>
  </link>

  <!-- The wrist sits 0.321 m along the forearm (r_wrist_flex_joint origin). -->
  <joint name="r_wrist_flex_joint" type="revolute">
    <parent link="r_forearm_link"/>
    <child link="r_wrist_flex_link"/>
    <origin xyz="0.321 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.18" upper="0.0" effort="10" velocity="3.078"/>
  </joint>
  <link name="r_wrist_flex_link">
    <!-- wrist_flex.stl: x -0.037 .. 0.028, y +-0.021, z -0.041 .. 0.037. -->
    <collision>
      <origin xyz="-0.005 0 -0.0015" rpy="0 0 0"/>
      <geometry><box size="0.065 0.043 0.078"/></geometry>
    </collision>
  </link>

  <joint name="r_wrist_roll_joint" type="continuous">
    <parent link="r_wrist_flex_link"/>
    <child link="r_wrist_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="10" velocity="3.6"/>
  </joint>
  <link name="r_wrist_roll_link">
    <!-- wrist_roll_L.stl: a disc r 0.019 at x 0.025 .. 0.042. -->
    <collision>
      <origin xyz="0.0333 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.019" length="0.017"/></geometry>
    </collision>
  </link>

  <joint name="r_gripper_palm_joint" type="fixed">
    <parent link="r_wrist_roll_link"/>
    <child link="r_gripper_palm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="r_gripper_palm_link">
    <!-- gripper_palm.stl: x 0.029 .. 0.125, y +-0.0505, z +-0.0242. -->
    <collision>
      <origin xyz="0.0774 0 0" rpy="0 0 0"/>
      <geometry><box size="0.096 0.101 0.0484"/></geometry>
    </collision>
  </link>

  <!-- The tool frame, 0.18 m in front of the wrist (r_gripper_tool_joint): between the fingertips. -->
  <joint name="r_gripper_tool_joint" type="fixed">
    <parent link="r_gripper_palm_link"/>
    <child link="r_gripper_tool_frame"/>
    <origin xyz="0.18 0 0" rpy="0 0 0"/>
  </joint>
  <link name="r_gripper_tool_frame"/>

  <!-- Fingers (gripper_v0/gripper.urdf.xacro): the l finger is the driven joint, the others mimic it.
       0 = closed, 0.548 rad = fully open. -->
  <joint name="r_gripper_l_finger_joint" type="revolute">
    <parent link="r_gripper_palm_link"/>
    <child link="r_gripper_l_finger_link"/>
    <origin xyz="0.07691 0.01 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="0.548" effort="1000.0" velocity="0.5"/>
  </joint>
  <link name="r_gripper_l_finger_link">
    <!-- l_finger.stl: x -0.009 .. 0.095, y -0.009 .. 0.046, z +-0.028. -->
    <collision>
      <origin xyz="0.0431 0.0184 0" rpy="0 0 0"/>
      <geometry><box size="0.104 0.0544 0.0551"/></geometry>
    </collision>
  </link>

  <joint name="r_gripper_r_finger_joint" type="revolute">
    <parent link="r_gripper_palm_link"/>
    <child link="r_gripper_r_finger_link"/>
    <origin xyz="0.07691 -0.01 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0.0" upper="0.548" effort="1000.0" velocity="0.5"/>
    <mimic joint="r_gripper_l_finger_joint" multiplier="1" offset="0"/>
  </joint>
  <link name="r_gripper_r_finger_link">
    <!-- The l finger mirrored in y (the official model rolls l_finger.stl by pi). -->
    <collision>
      <origin xyz="0.0431 -0.0184 0" rpy="0 0 0"/>
      <geometry><box size="0.104 0.0544 0.0551"/></geometry>
    </collision>
  </link>

  <joint name="r_gripper_l_finger_tip_joint" type="revolute">
    <parent link="r_gripper_l_finger_link"/>
    <child link="r_gripper_l_finger_tip_link"/>
    <origin xyz="0.09137 0.00495 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0.0" upper="0.548" effort="1000.0" velocity="0.5"/>
    <mimic joint="r_gripper_l_finger_joint" multiplier="1" offset="0"/>
  </joint>
  <link name="r_gripper_l_finger_tip_link">
    <!-- l_finger_tip.stl: x -0.026 .. 0.031, y -0.016 .. 0.029, z +-0.011. -->
    <collision>
      <origin xyz="0.0025 0.00655 0" rpy="0 0 0"/>
      <geometry><box size="0.057 0.0447 0.0224"/></geometry>
    </collision>
  </link>

  <joint name="r_gripper_r_finger_tip_joint" type="revolute">
    <parent link="r_gripper_r_finger_link"/>
    <child link="r_gripper_r_finger_tip_link"/>
    <origin xyz="0.09137 -0.00495 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="0.548" effort="1000.0" velocity="0.5"/>
    <mimic joint="r_gripper_l_finger_joint" multiplier="1" offset="0"/>
  </joint>
  <link name="r_gripper_r_finger_tip_link">
    <collision>
      <origin xyz="0.0025 -0.00655 0" rpy="0 0 0"/>
      <geometry><box size="0.057 0.0447 0.0224"/></geometry>
    </collision>
  </link>

  <!-- ===================== left arm (l_): urdf/shoulder_v0, upper_arm_v0, forearm_v0, gripper_v0 ===================== -->
  <!-- Shoulder pan axis 0.188 m to the left of the torso (l_shoulder_pan_joint origin). Limits
       (the official l_shoulder_pan_joint's; the right arm's are these mirrored). -->
  <joint name="l_shoulder_pan_joint" type="revolute">
    <parent link="torso_lift_link"/>
    <child link="l_shoulder_pan_link"/>
    <origin xyz="0 0.188 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7146018366025517" upper="2.2853981633974483" effort="30" velocity="2.088"/>
  </joint>
  <link name="l_shoulder_pan_link">
    <!-- shoulder_pan.stl: r 0.127 about the pan axis, z -0.491 .. 0.142 (column), plus the lift-motor housing in front (x to 0.229). -->
    <collision>
      <origin xyz="0 0 -0.1745" rpy="0 0 0"/>
      <geometry><cylinder radius="0.127" length="0.633"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.14 0 0" rpy="0 0 0"/>
      <geometry><box size="0.178 0.254 0.26"/></geometry>
    </collision>
  </link>

  <joint name="l_shoulder_lift_joint" type="revolute">
    <parent link="l_shoulder_pan_link"/>
    <child link="l_shoulder_lift_link"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5236" upper="1.3963" effort="30" velocity="2.082"/>
  </joint>
  <link name="l_shoulder_lift_link">
    <!-- shoulder_lift.stl: x -0.127 .. 0.122, y +-0.077, z +-0.127: a drum about the lift axis (y). -->
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.127" length="0.153"/></geometry>
    </collision>
  </link>

  <joint name="l_upper_arm_roll_joint" type="revolute">
    <parent link="l_shoulder_lift_link"/>
    <child link="l_upper_arm_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.8" upper="3.9" effort="30" velocity="3.27"/>
  </joint>
  <link name="l_upper_arm_roll_link">
    <!-- upper_arm_roll_L.stl: a disc r 0.072 at x 0.119 .. 0.140. -->
    <collision>
      <origin xyz="0.1295 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.0722" length="0.0215"/></geometry>
    </collision>
  </link>

  <joint name="l_upper_arm_joint" type="fixed">
    <parent link="l_upper_arm_roll_link"/>
    <child link="l_upper_arm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="l_upper_arm_link">
    <!-- upper_arm.stl: x -0.052 .. 0.484, y +-0.077, z -0.086 .. 0.083; the body from x 0.126 on.
         A capsule along x: segment 0.211 .. 0.399, r 0.085 (extent 0.126 .. 0.484). -->
    <collision name="capsule">
      <origin xyz="0.305 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.085" length="0.188"/></geometry>
    </collision>
  </link>

  <!-- The elbow sits 0.4 m along the upper arm (l_elbow_flex_joint origin). -->
  <joint name="l_elbow_flex_joint" type="revolute">
    <parent link="l_upper_arm_link"/>
    <child link="l_elbow_flex_link"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.3213" upper="0.0" effort="30" velocity="3.3"/>
  </joint>
  <link name="l_elbow_flex_link">
    <!-- elbow_flex.stl: x -0.080 .. 0.093, y -0.047 .. 0.046, z +-0.080. -->
    <collision>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <geometry><box size="0.173 0.093 0.16"/></geometry>
    </collision>
  </link>

  <!-- Continuous: no position limits (forearm roll turns endlessly). -->
  <joint name="l_forearm_roll_joint" type="continuous">
    <parent link="l_elbow_flex_link"/>
    <child link="l_forearm_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="30" velocity="3.6"/>
  </joint>
  <link name="l_forearm_roll_link">
    <!-- forearm_roll_L.stl: x -0.0245 .. 0.1065, r 0.041. -->
    <collision name="capsule">
      <origin xyz="0.041 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.041" length="0.049"/></geometry>
    </collision>
  </link>

  <joint name="l_forearm_joint" type="fixed">
    <parent link="l_forearm_roll_link"/>
    <child link="l_forearm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="l_forearm_link">
    <!-- forearm.stl: x 0.095 .. 0.357, y +-0.060, z -0.054 .. 0.066: capsule segment 0.157 .. 0.295, r 0.062. -->
    <collision name="capsule">
      <origin xyz="0.226 0 0.006" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.062" length="0.138"/></geometry>
    </collision>
  </link>

  <!-- The wrist sits 0.321 m along the forearm (l_wrist_flex_joint origin). -->
  <joint name="l_wrist_flex_joint" type="revolute">
    <parent link="l_forearm_link"/>
    <child link="l_wrist_flex_link"/>
    <origin xyz="0.321 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.18" upper="0.0" effort="10" velocity="3.078"/>
  </joint>
  <link name="l_wrist_flex_link">
    <!-- wrist_flex.stl: x -0.037 .. 0.028, y +-0.021, z -0.041 .. 0.037. -->
    <collision>
      <origin xyz="-0.005 0 -0.0015" rpy="0 0 0"/>
      <geometry><box size="0.065 0.043 0.078"/></geometry>
    </collision>
  </link>

  <joint name="l_wrist_roll_joint" type="continuous">
    <parent link="l_wrist_flex_link"/>
    <child link="l_wrist_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="10" velocity="3.6"/>
  </joint>
  <link name="l_wrist_roll_link">
    <!-- wrist_roll_L.stl: a disc r 0.019 at x 0.025 .. 0.042. -->
    <collision>
      <origin xyz="0.0333 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.019" length="0.017"/></geometry>
    </collision>
  </link>

  <joint name="l_gripper_palm_joint" type="fixed">
    <parent link="l_wrist_roll_link"/>
    <child link="l_gripper_palm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="l_gripper_palm_link">
    <!-- gripper_palm.stl: x 0.029 .. 0.125, y +-0.0505, z +-0.0242. -->
    <collision>
      <origin xyz="0.0774 0 0" rpy="0 0 0"/>
      <geometry><box size="0.096 0.101 0.0484"/></geometry>
    </collision>
  </link>

  <!-- The tool frame, 0.18 m in front of the wrist (l_gripper_tool_joint): between the fingertips. -->
  <joint name="l_gripper_tool_joint" type="fixed">
    <parent link="l_gripper_palm_link"/>
    <child link="l_gripper_tool_frame"/>
    <origin xyz="0.18 0 0" rpy="0 0 0"/>
  </joint>
  <link name="l_gripper_tool_frame"/>

  <!-- Fingers (gripper_v0/gripper.urdf.xacro): the l finger is the driven joint, the others mimic it.
       0 = closed, 0.548 rad = fully open. -->
  <joint name="l_gripper_l_finger_joint" type="revolute">
    <parent link="l_gripper_palm_link"/>
    <child link="l_gripper_l_finger_link"/>
    <origin xyz="0.07691 0.01 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="0.548" effort="1000.0" velocity="0.5"/>
  </joint>
  <link name="l_gripper_l_finger_link">
    <!-- l_finger.stl: x -0.009 .. 0.095, y -0.009 .. 0.046, z +-0.028. -->
    <collision>
      <origin xyz="0.0431 0.0184 0" rpy="0 0 0"/>
      <geometry><box size="0.104 0.0544 0.0551"/></geometry>
    </collision>
  </link>

  <joint name="l_gripper_r_finger_joint" type="revolute">
    <parent link="l_gripper_palm_link"/>
    <child link="l_gripper_r_finger_link"/>
    <origin xyz="0.07691 -0.01 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0.0" upper="0.548" effort="1000.0" velocity="0.5"/>
    <mimic joint="l_gripper_l_finger_joint" multiplier="1" offset="0"/>
  </joint>
  <link name="l_gripper_r_finger_link">
    <!-- The l finger mirrored in y (the official model rolls l_finger.stl by pi). -->
    <collision>
      <origin xyz="0.0431 -0.0184 0" rpy="0 0 0"/>
      <geometry><box size="0.104 0.0544 0.0551"/></geometry>
    </collision>
  </link>

  <joint name="l_gripper_l_finger_tip_joint" type="revolute">
    <parent link="l_gripper_l_finger_link"/>
    <child link="l_gripper_l_finger_tip_link"/>
    <origin xyz="0.09137 0.00495 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0.0" upper="0.548" effort="1000.0" velocity="0.5"/>
    <mimic joint="l_gripper_l_finger_joint" multiplier="1" offset="0"/>
  </joint>
  <link name="l_gripper_l_finger_tip_link">
    <!-- l_finger_tip.stl: x -0.026 .. 0.031, y -0.016 .. 0.029, z +-0.011. -->
    <collision>
      <origin xyz="0.0025 0.00655 0" rpy="0 0 0"/>
      <geometry><box size="0.057 0.0447 0.0224"/></geometry>
    </collision>
  </link>

  <joint name="l_gripper_r_finger_tip_joint" type="revolute">
    <parent link="l_gripper_r_finger_link"/>
    <child link="l_gripper_r_finger_tip_link"/>
    <origin xyz="0.09137 -0.00495 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="0.548" effort="1000.0" velocity="0.5"/>
    <mimic joint="l_gripper_l_finger_joint" multiplier="1" offset="0"/>
  </joint>
  <link name="l_gripper_r_finger_tip_link">
    <collision>
      <origin xyz="0.0025 -0.00655 0" rpy="0 0 0"/>
      <geometry><box size="0.057 0.0447 0.0224"/></geometry>
    </collision>
  </link>
</robot>
