<?xml version="1.0" encoding="utf-8"?>
<!-- Dual-arm test robot: a fixed torso carrying two 7-DOF LWR-like arms, a small
     pan head and, on the right arm, a two-finger parallel gripper.

     This file exists to exercise the URDF loader on the kind of description a user
     brings from a ROS/ros2_control/Gazebo setup:
       - root link "world" without inertial, a fixed joint to the torso with a
         non-trivial xyz/rpy origin;
       - several kinematic branches (two arms, a head, two fingers);
       - a continuous (unbounded) joint inside an arm chain (left_joint_7);
       - non-zero rpy on arm joint origins and one non-axis-aligned joint axis
         (right_joint_4, axis 0 0.6 0.8);
       - a <mimic> finger joint, <transmission>, <ros2_control> and <gazebo> blocks,
         <material>, primitive <visual>/<collision> shapes, <safety_controller>,
         <calibration> and <dynamics> tags, all of which play no part in the
         rigid-body dynamics;
       - links without <inertial> (massless frames) and fixed links with mass that
         have to be merged into their moving parent.

     numbers: arm links reuse the LWR-like set of robots/lwr/lwr.urdf (rtt_lwr CAD
     values, corrected); torso, head, tool, hand and fingers are made-up but
     physically valid values for testing. -->
<robot name="dual_arm_test" xmlns:xacro="http://www.ros.org/wiki/xacro">

  <material name="grey">
    <color rgba="0.6 0.6 0.6 1.0"/>
  </material>
  <material name="orange">
    <color rgba="1.0 0.5 0.0 1.0"/>
  </material>

  <!-- ================================================================ -->
  <!-- torso and head: made-up test values                              -->
  <!-- ================================================================ -->
  <link name="world"/>

  <joint name="world_to_torso" type="fixed">
    <parent link="world"/>
    <child link="torso"/>
    <origin xyz="0.1 -0.05 0.75" rpy="0.02 -0.03 0.5"/>
  </joint>

  <link name="torso">
    <inertial>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <mass value="18.0"/>
      <inertia ixx="0.55" ixy="0" ixz="0" iyy="0.48" iyz="0" izz="0.21"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <geometry>
        <box size="0.2 0.35 0.5"/>
      </geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <geometry>
        <box size="0.2 0.35 0.5"/>
      </geometry>
    </collision>
  </link>

  <!-- a sensor frame on the torso: no inertial -->
  <joint name="torso_camera_joint" type="fixed">
    <parent link="torso"/>
    <child link="torso_camera"/>
    <origin xyz="0.11 0 0.42" rpy="-1.5707963267948966 0 -1.5707963267948966"/>
  </joint>
  <link name="torso_camera"/>

  <joint name="head_pan_joint" type="revolute">
    <parent link="torso"/>
    <child link="head"/>
    <origin xyz="0 0 0.55" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="2.0"/>
  </joint>
  <link name="head">
    <inertial>
      <origin xyz="0.02 0 0.06" rpy="0 0 0"/>
      <mass value="1.1"/>
      <inertia ixx="0.004" ixy="0" ixz="0.0002" iyy="0.005" iyz="0" izz="0.003"/>
    </inertial>
    <visual>
      <geometry>
        <sphere radius="0.08"/>
      </geometry>
    </visual>
  </link>

  <!-- ================================================================ -->
  <!-- left arm: LWR-like, mounted on the left shoulder, tilted outwards -->
  <!-- numbers: robots/lwr/lwr.urdf (rtt_lwr CAD values, corrected)      -->
  <!-- ================================================================ -->
  <joint name="left_mount_joint" type="fixed">
    <parent link="torso"/>
    <child link="left_link_0"/>
    <origin xyz="0 0.2 0.4" rpy="-0.9 0 0.15"/>
  </joint>
  <link name="left_link_0">
    <inertial>
      <origin xyz="-0.00064 0.00001 0.04823" rpy="0 0 0"/>
      <mass value="1.21032"/>
      <inertia ixx="0.0026256" ixy="0" ixz="0" iyy="0.0028072" iyz="0" izz="0.0030700"/>
    </inertial>
  </link>

  <joint name="left_joint_1" type="revolute">
    <parent link="left_link_0"/>
    <child link="left_link_1"/>
    <origin xyz="0 0 0.102" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="176" velocity="1.9198621771937625"/>
    <dynamics damping="0.1" friction="0.2"/>
    <safety_controller soft_lower_limit="-2.93" soft_upper_limit="2.93" k_position="100" k_velocity="2"/>
  </joint>
  <link name="left_link_1">
    <inertial>
      <origin xyz="0 0.023327 0.118146" rpy="0 0 0"/>
      <mass value="2.30340"/>
      <inertia ixx="0.0156081" ixy="0" ixz="0" iyy="0.0153468" iyz="0.0031917" izz="0.0044074"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.06" length="0.2"/>
      </geometry>
      <material name="orange"/>
    </visual>
  </link>

  <!-- the pitch axis is written as +z of a joint frame rolled by +90 deg (so it
       points along -y of link 1), instead of as -y; joint 3 rolls back -->
  <joint name="left_joint_2" type="revolute">
    <parent link="left_link_1"/>
    <child link="left_link_2"/>
    <origin xyz="0 0 0.2085" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="176" velocity="1.9198621771937625"/>
    <dynamics damping="0.1"/>
  </joint>
  <!-- link 2 inertial expressed in the rotated frame: (x, y, z)_lwr -> (x, z, -y) -->
  <link name="left_link_2">
    <inertial>
      <origin xyz="0 0.073656 0.032746" rpy="0 0 0"/>
      <mass value="2.30344"/>
      <inertia ixx="0.0142349" ixy="0" ixz="0" iyy="0.0042479" iyz="-0.0022809" izz="0.0141320"/>
    </inertial>
  </link>

  <joint name="left_joint_3" type="revolute">
    <parent link="left_link_2"/>
    <child link="left_link_3"/>
    <origin xyz="0 0.1915 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="100" velocity="2.234021442552742"/>
    <calibration rising="0.0"/>
  </joint>
  <link name="left_link_3">
    <inertial>
      <origin xyz="0 -0.023330 0.118151" rpy="0 0 0"/>
      <mass value="2.30342"/>
      <inertia ixx="0.0156098" ixy="0" ixz="0" iyy="0.0153477" iyz="-0.0031922" izz="0.0044071"/>
    </inertial>
  </link>

  <joint name="left_joint_4" type="revolute">
    <parent link="left_link_3"/>
    <child link="left_link_4"/>
    <origin xyz="0 0 0.2085" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="100" velocity="2.234021442552742"/>
  </joint>
  <link name="left_link_4">
    <inertial>
      <origin xyz="0 0.032744 0.073659" rpy="0 0 0"/>
      <mass value="2.30344"/>
      <inertia ixx="0.0142337" ixy="0" ixz="0" iyy="0.0141316" iyz="-0.0022806" izz="0.0042482"/>
    </inertial>
  </link>

  <!-- a 90 deg yaw of the joint frame; the inertial below is given with an rpy
       that undoes it, so the body is the same as in the LWR-like arm -->
  <joint name="left_joint_5" type="revolute">
    <parent link="left_link_4"/>
    <child link="left_link_5"/>
    <origin xyz="0 0 0.1915" rpy="0 0 1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="100" velocity="3.5604716740684323"/>
  </joint>
  <link name="left_link_5">
    <inertial>
      <origin xyz="0.020775 0 0.086205" rpy="0 0 -1.5707963267948966"/>
      <mass value="1.60060"/>
      <inertia ixx="0.0088081" ixy="0" ixz="0" iyy="0.0081352" iyz="0.0026144" izz="0.0035971"/>
    </inertial>
  </link>

  <joint name="left_joint_6" type="revolute">
    <parent link="left_link_5"/>
    <child link="left_link_6"/>
    <origin xyz="0 0 0.1985" rpy="0 0 -1.5707963267948966"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="38" velocity="3.2114058236695664"/>
  </joint>
  <link name="left_link_6">
    <inertial>
      <origin xyz="0 -0.004518 -0.002953" rpy="0 0 0"/>
      <mass value="1.49302"/>
      <inertia ixx="0.0029854" ixy="0" ixz="0" iyy="0.0029983" iyz="-0.0000025" izz="0.0032363"/>
    </inertial>
  </link>

  <!-- unbounded wrist roll: no lower/upper -->
  <joint name="left_joint_7" type="continuous">
    <parent link="left_link_6"/>
    <child link="left_link_7"/>
    <origin xyz="0 0 0.078" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="38" velocity="3.2114058236695664"/>
  </joint>
  <link name="left_link_7">
    <inertial>
      <origin xyz="0 0 -0.015815" rpy="0 0 0"/>
      <mass value="0.108688"/>
      <inertia ixx="4.179e-5" ixy="0" ixz="0" iyy="4.179e-5" iyz="0" izz="7.008e-5"/>
    </inertial>
  </link>

  <!-- left tool: massless flange, a rigid tool with mass (made-up), massless tcp -->
  <joint name="left_flange_joint" type="fixed">
    <parent link="left_link_7"/>
    <child link="left_flange"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="left_flange"/>

  <joint name="left_tool_joint" type="fixed">
    <parent link="left_flange"/>
    <child link="left_tool"/>
    <origin xyz="0 0 0.01" rpy="0 0 0.7853981633974483"/>
  </joint>
  <link name="left_tool">
    <inertial>
      <origin xyz="0.005 0 0.045" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.00042" ixy="0" ixz="0" iyy="0.00042" iyz="0" izz="0.00018"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.03" length="0.1"/>
      </geometry>
    </collision>
  </link>

  <joint name="left_tcp_joint" type="fixed">
    <parent link="left_tool"/>
    <child link="left_tcp"/>
    <origin xyz="0.02 0 0.13" rpy="0 0.3 0"/>
  </joint>
  <link name="left_tcp"/>

  <!-- ================================================================ -->
  <!-- right arm: LWR-like, mirrored mount, with a different choice of   -->
  <!-- joint frames and one skewed axis                                  -->
  <!-- numbers: robots/lwr/lwr.urdf (rtt_lwr CAD values, corrected)      -->
  <!-- ================================================================ -->
  <joint name="right_mount_joint" type="fixed">
    <parent link="torso"/>
    <child link="right_link_0"/>
    <origin xyz="0 -0.2 0.4" rpy="0.9 0 -0.15"/>
  </joint>
  <link name="right_link_0">
    <inertial>
      <origin xyz="-0.00064 0.00001 0.04823" rpy="0 0 0"/>
      <mass value="1.21032"/>
      <inertia ixx="0.0026256" ixy="0" ixz="0" iyy="0.0028072" iyz="0" izz="0.0030700"/>
    </inertial>
  </link>

  <joint name="right_joint_1" type="revolute">
    <parent link="right_link_0"/>
    <child link="right_link_1"/>
    <origin xyz="0 0 0.102" rpy="0 0 3.141592653589793"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="176" velocity="1.9198621771937625"/>
  </joint>
  <link name="right_link_1">
    <inertial>
      <origin xyz="0 0.023327 0.118146" rpy="0 0 0"/>
      <mass value="2.30340"/>
      <inertia ixx="0.0156081" ixy="0" ixz="0" iyy="0.0153468" iyz="0.0031917" izz="0.0044074"/>
    </inertial>
  </link>

  <joint name="right_joint_2" type="revolute">
    <parent link="right_link_1"/>
    <child link="right_link_2"/>
    <origin xyz="0 0 0.2085" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="176" velocity="1.9198621771937625"/>
  </joint>
  <link name="right_link_2">
    <inertial>
      <origin xyz="0 -0.032746 0.073656" rpy="0 0 0"/>
      <mass value="2.30344"/>
      <inertia ixx="0.0142349" ixy="0" ixz="0" iyy="0.0141320" iyz="0.0022809" izz="0.0042479"/>
    </inertial>
  </link>

  <joint name="right_joint_3" type="revolute">
    <parent link="right_link_2"/>
    <child link="right_link_3"/>
    <origin xyz="0 0 0.1915" rpy="0.03 -0.02 0.4"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="100" velocity="2.234021442552742"/>
  </joint>
  <link name="right_link_3">
    <inertial>
      <origin xyz="0 -0.023330 0.118151" rpy="0 0 0"/>
      <mass value="2.30342"/>
      <inertia ixx="0.0156098" ixy="0" ixz="0" iyy="0.0153477" iyz="-0.0031922" izz="0.0044071"/>
    </inertial>
  </link>

  <!-- skewed elbow axis (unit vector 0 0.6 0.8) -->
  <joint name="right_joint_4" type="revolute">
    <parent link="right_link_3"/>
    <child link="right_link_4"/>
    <origin xyz="0 0 0.2085" rpy="0 0 0"/>
    <axis xyz="0 0.6 0.8"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="100" velocity="2.234021442552742"/>
  </joint>
  <link name="right_link_4">
    <inertial>
      <origin xyz="0 0.032744 0.073659" rpy="0 0 0"/>
      <mass value="2.30344"/>
      <inertia ixx="0.0142337" ixy="0" ixz="0" iyy="0.0141316" iyz="-0.0022806" izz="0.0042482"/>
    </inertial>
  </link>

  <joint name="right_joint_5" type="revolute">
    <parent link="right_link_4"/>
    <child link="right_link_5"/>
    <origin xyz="0 0 0.1915" rpy="0.05 -0.04 0.3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="100" velocity="3.5604716740684323"/>
  </joint>
  <link name="right_link_5">
    <inertial>
      <origin xyz="0 0.020775 0.086205" rpy="0 0 0"/>
      <mass value="1.60060"/>
      <inertia ixx="0.0088081" ixy="0" ixz="0" iyy="0.0081352" iyz="0.0026144" izz="0.0035971"/>
    </inertial>
  </link>

  <joint name="right_joint_6" type="revolute">
    <parent link="right_link_5"/>
    <child link="right_link_6"/>
    <origin xyz="0 0 0.1985" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="38" velocity="3.2114058236695664"/>
  </joint>
  <link name="right_link_6">
    <inertial>
      <origin xyz="0 -0.004518 -0.002953" rpy="0 0 0"/>
      <mass value="1.49302"/>
      <inertia ixx="0.0029854" ixy="0" ixz="0" iyy="0.0029983" iyz="-0.0000025" izz="0.0032363"/>
    </inertial>
  </link>

  <joint name="right_joint_7" type="revolute">
    <parent link="right_link_6"/>
    <child link="right_link_7"/>
    <origin xyz="0 0 0.078" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="38" velocity="3.2114058236695664"/>
  </joint>
  <link name="right_link_7">
    <inertial>
      <origin xyz="0 0 -0.015815" rpy="0 0 0"/>
      <mass value="0.108688"/>
      <inertia ixx="4.179e-5" ixy="0" ixz="0" iyy="4.179e-5" iyz="0" izz="7.008e-5"/>
    </inertial>
  </link>

  <!-- right gripper: made-up test values -->
  <joint name="right_hand_joint" type="fixed">
    <parent link="right_link_7"/>
    <child link="right_hand"/>
    <origin xyz="0 0 0.005" rpy="0 0 -0.7853981633974483"/>
  </joint>
  <link name="right_hand">
    <inertial>
      <origin xyz="0 0 0.035" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.0009" ixy="0" ixz="0" iyy="0.0006" iyz="0" izz="0.0008"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.035" rpy="0 0 0"/>
      <geometry>
        <box size="0.05 0.18 0.07"/>
      </geometry>
    </visual>
  </link>

  <joint name="right_finger_left_joint" type="prismatic">
    <parent link="right_hand"/>
    <child link="right_finger_left"/>
    <origin xyz="0 0 0.07" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.04" effort="70" velocity="0.1"/>
    <dynamics damping="0.5"/>
  </joint>
  <link name="right_finger_left">
    <inertial>
      <origin xyz="0 0.008 0.025" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1.2e-5" ixy="0" ixz="0" iyy="1.1e-5" iyz="0" izz="3.0e-6"/>
    </inertial>
  </link>

  <joint name="right_finger_right_joint" type="prismatic">
    <parent link="right_hand"/>
    <child link="right_finger_right"/>
    <origin xyz="0 0 0.07" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="0.04" effort="70" velocity="0.1"/>
    <mimic joint="right_finger_left_joint" multiplier="1.0" offset="0.0"/>
  </joint>
  <link name="right_finger_right">
    <inertial>
      <origin xyz="0 -0.008 0.025" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1.2e-5" ixy="0" ixz="0" iyy="1.1e-5" iyz="0" izz="3.0e-6"/>
    </inertial>
  </link>

  <joint name="right_tcp_joint" type="fixed">
    <parent link="right_hand"/>
    <child link="right_tcp"/>
    <origin xyz="0 0 0.11" rpy="0 0 0"/>
  </joint>
  <link name="right_tcp"/>

  <!-- ================================================================ -->
  <!-- ROS 1 style transmissions (ignored by the dynamics)               -->
  <!-- ================================================================ -->
  <transmission name="left_joint_1_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="left_joint_1">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="left_motor_1">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
      <mechanicalReduction>160</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="right_joint_1_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="right_joint_1">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="right_motor_1">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
      <mechanicalReduction>160</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="right_gripper_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="right_finger_left_joint">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
    </joint>
    <actuator name="right_gripper_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>

  <!-- ================================================================ -->
  <!-- ros2_control hardware description (ignored by the dynamics)       -->
  <!-- ================================================================ -->
  <ros2_control name="dual_arm_system" type="system">
    <hardware>
      <plugin>gazebo_ros2_control/GazeboSystem</plugin>
      <param name="update_rate">1000</param>
    </hardware>
    <joint name="left_joint_1">
      <command_interface name="effort">
        <param name="min">-176</param>
        <param name="max">176</param>
      </command_interface>
      <state_interface name="position">
        <param name="initial_value">0.0</param>
      </state_interface>
      <state_interface name="velocity"/>
      <state_interface name="effort"/>
    </joint>
    <joint name="left_joint_7">
      <command_interface name="effort"/>
      <state_interface name="position"/>
      <state_interface name="velocity"/>
    </joint>
    <joint name="right_joint_4">
      <command_interface name="effort"/>
      <state_interface name="position"/>
      <state_interface name="velocity"/>
    </joint>
    <joint name="right_finger_left_joint">
      <command_interface name="position"/>
      <state_interface name="position"/>
    </joint>
  </ros2_control>

  <!-- ================================================================ -->
  <!-- Gazebo extensions (ignored by the dynamics)                       -->
  <!-- ================================================================ -->
  <gazebo>
    <plugin filename="libgazebo_ros2_control.so" name="gazebo_ros2_control">
      <parameters>dual_arm_controllers.yaml</parameters>
    </plugin>
  </gazebo>
  <gazebo reference="torso">
    <material>Gazebo/Grey</material>
    <static>true</static>
  </gazebo>
  <gazebo reference="left_link_1">
    <material>Gazebo/Orange</material>
    <selfCollide>false</selfCollide>
  </gazebo>
  <gazebo reference="right_finger_left">
    <mu1>1.2</mu1>
    <mu2>1.2</mu2>
    <kp>1000000.0</kp>
  </gazebo>

</robot>
