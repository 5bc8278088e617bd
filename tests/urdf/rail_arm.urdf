<?xml version="1.0"?>
<!-- Rail-mounted arm test robot: a linear axis (prismatic, +-0.5 m) carrying a
     6-DOF revolute arm with a UR-style layout (shoulder pan, shoulder lift, elbow,
     three wrist joints), ending in a fixed, massless "tool" frame. 7 DOF in total:
     1 prismatic + 6 revolute.

     Exercises: a prismatic joint first in the chain (metres and newtons mixed with
     radians and newton-metres), joint frames rotated by rpy with axes along y, and
     a fixed end frame.

     numbers: made up for this test, roughly the size of a 5 kg-payload arm; every
     inertia is positive definite and satisfies the triangle inequality. -->
<robot name="rail_arm">

  <!-- rail (fixed to the world): made-up test values -->
  <link name="rail_base">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="25.0"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="2.1" iyz="0" izz="2.1"/>
    </inertial>
  </link>

  <joint name="rail_joint" type="prismatic">
    <parent link="rail_base"/>
    <child link="carriage"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" effort="800" velocity="1.0"/>
    <dynamics damping="20" friction="5"/>
  </joint>
  <!-- made-up test values -->
  <link name="carriage">
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <mass value="6.0"/>
      <inertia ixx="0.03" ixy="0" ixz="0" iyy="0.025" iyz="0" izz="0.05"/>
    </inertial>
  </link>

  <!-- arm: made-up test values -->
  <joint name="arm_joint_1" type="revolute">
    <parent link="carriage"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0.12" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1" upper="3.1" effort="150" velocity="3.14"/>
  </joint>
  <link name="shoulder_link">
    <inertial>
      <origin xyz="0 0.01 0.0" rpy="0 0 0"/>
      <mass value="3.7"/>
      <inertia ixx="0.0103" ixy="0" ixz="0" iyy="0.0103" iyz="0" izz="0.0067"/>
    </inertial>
  </link>

  <joint name="arm_joint_2" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0.136 0.09" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.1" upper="3.1" effort="150" velocity="3.14"/>
  </joint>
  <link name="upper_arm_link">
    <inertial>
      <origin xyz="0 0 0.2125" rpy="0 0 0"/>
      <mass value="8.39"/>
      <inertia ixx="0.134" ixy="0" ixz="0" iyy="0.134" iyz="0" izz="0.0152"/>
    </inertial>
  </link>

  <joint name="arm_joint_3" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="0 -0.12 0.425" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.9" upper="2.9" effort="150" velocity="3.14"/>
  </joint>
  <link name="forearm_link">
    <inertial>
      <origin xyz="0 0 0.196" rpy="0 0 0"/>
      <mass value="2.28"/>
      <inertia ixx="0.0312" ixy="0" ixz="0" iyy="0.0312" iyz="0" izz="0.0041"/>
    </inertial>
  </link>

  <joint name="arm_joint_4" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="0 0 0.392" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.1" upper="3.1" effort="28" velocity="3.14"/>
  </joint>
  <link name="wrist_1_link">
    <inertial>
      <origin xyz="0 0.093 0" rpy="0 0 0"/>
      <mass value="1.22"/>
      <inertia ixx="0.0022" ixy="0" ixz="0" iyy="0.0021" iyz="0" izz="0.0022"/>
    </inertial>
  </link>

  <joint name="arm_joint_5" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 0.093 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1" upper="3.1" effort="28" velocity="3.14"/>
  </joint>
  <link name="wrist_2_link">
    <inertial>
      <origin xyz="0 0 0.095" rpy="0 0 0"/>
      <mass value="1.22"/>
      <inertia ixx="0.0022" ixy="0" ixz="0" iyy="0.0022" iyz="0" izz="0.0021"/>
    </inertial>
  </link>

  <joint name="arm_joint_6" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0 0.095" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.1" upper="3.1" effort="28" velocity="3.14"/>
  </joint>
  <link name="wrist_3_link">
    <inertial>
      <origin xyz="0 0.065 0" rpy="0 0 0"/>
      <mass value="0.19"/>
      <inertia ixx="0.00013" ixy="0" ixz="0" iyy="0.00018" iyz="0" izz="0.00013"/>
    </inertial>
  </link>

  <!-- tool frame: massless, z out of the wrist flange -->
  <joint name="tool_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="tool"/>
    <origin xyz="0 0.0823 0" rpy="-1.5707963267948966 0 0"/>
  </joint>
  <link name="tool"/>

</robot>
