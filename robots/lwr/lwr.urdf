<?xml version="1.0"?>
<!-- LWR-like 7-DOF arm (KUKA LWR4+ / DLR LWR-III geometry), kinematics and
     dynamics only (no visual or collision geometry).

     Zero pose: every link frame is parallel to the base frame and the arm points
     straight up along +z. Axes: z, -y, z, +y, z, -y, z.

     Joint origins: kuka-isir rtt_lwr lwr_description (lwr.urdf.xacro), heights
       0.102 / 0.2085 / 0.1915 / 0.2085 / 0.1915 / 0.1985 / 0.078 m; J2 at 0.3105 m,
       J4 at 0.7105 m, wrist centre (J6) at 1.1005 m, flange at 1.1785 m.
     Inertial data: CAD-derived values of the same rtt_lwr model, about the COM with
       axes parallel to the link frame. Unit slips corrected: links 0, 1 and 6
       inertia divided by 10, link 7 inertia divided by 1000; cross terms below
       1e-6 kg m^2 dropped. Masses/COMs are CAD (uniform density): likely low.
     Limits: KUKA LWR4+ ratings as carried by the CentroEPiaggio kuka-lwr URDF
       (position +-170/120 deg, velocity 110/110/128/128/204/184/184 deg/s,
       torque 176/176/100/100/100/38/38 N m), converted to rad and rad/s.

     q0 = (0, -30, 0, 90, 0, -60, 0) deg puts the flange at about (0.54, 0, 0.38) m
     with its z axis pointing down. -->
<robot name="lwr">

  <!-- numbers: rtt_lwr CAD link 0 (fixed base), inertia corrected (/10) -->
  <link name="lwr_link_0">
    <inertial>
      <origin xyz="-0.00064 0.00001 0.04823" rpy="0 0 0"/>
      <mass value="1.21032"/>
      <inertia ixx="0.0026256" ixy="0" ixz="0" iyy="0.0028072" iyz="0" izz="0.0030700"/>
    </inertial>
  </link>

  <!-- numbers: rtt_lwr origin/axis; LWR4+ limits; rtt_lwr CAD link 1, inertia corrected (/10) -->
  <joint name="lwr_joint_1" type="revolute">
    <parent link="lwr_link_0"/>
    <child link="lwr_link_1"/>
    <origin xyz="0 0 0.102" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="176" velocity="1.9198621771937625"/>
  </joint>
  <link name="lwr_link_1">
    <inertial>
      <origin xyz="0 0.023327 0.118146" rpy="0 0 0"/>
      <mass value="2.30340"/>
      <inertia ixx="0.0156081" ixy="0" ixz="0" iyy="0.0153468" iyz="0.0031917" izz="0.0044074"/>
    </inertial>
  </link>

  <!-- numbers: rtt_lwr origin/axis; LWR4+ limits; rtt_lwr CAD link 2 -->
  <joint name="lwr_joint_2" type="revolute">
    <parent link="lwr_link_1"/>
    <child link="lwr_link_2"/>
    <origin xyz="0 0 0.2085" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="176" velocity="1.9198621771937625"/>
  </joint>
  <link name="lwr_link_2">
    <inertial>
      <origin xyz="0 -0.032746 0.073656" rpy="0 0 0"/>
      <mass value="2.30344"/>
      <inertia ixx="0.0142349" ixy="0" ixz="0" iyy="0.0141320" iyz="0.0022809" izz="0.0042479"/>
    </inertial>
  </link>

  <!-- numbers: rtt_lwr origin/axis; LWR4+ limits; rtt_lwr CAD link 3 -->
  <joint name="lwr_joint_3" type="revolute">
    <parent link="lwr_link_2"/>
    <child link="lwr_link_3"/>
    <origin xyz="0 0 0.1915" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="100" velocity="2.234021442552742"/>
  </joint>
  <link name="lwr_link_3">
    <inertial>
      <origin xyz="0 -0.023330 0.118151" rpy="0 0 0"/>
      <mass value="2.30342"/>
      <inertia ixx="0.0156098" ixy="0" ixz="0" iyy="0.0153477" iyz="-0.0031922" izz="0.0044071"/>
    </inertial>
  </link>

  <!-- numbers: rtt_lwr origin/axis; LWR4+ limits; rtt_lwr CAD link 4 -->
  <joint name="lwr_joint_4" type="revolute">
    <parent link="lwr_link_3"/>
    <child link="lwr_link_4"/>
    <origin xyz="0 0 0.2085" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="100" velocity="2.234021442552742"/>
  </joint>
  <link name="lwr_link_4">
    <inertial>
      <origin xyz="0 0.032744 0.073659" rpy="0 0 0"/>
      <mass value="2.30344"/>
      <inertia ixx="0.0142337" ixy="0" ixz="0" iyy="0.0141316" iyz="-0.0022806" izz="0.0042482"/>
    </inertial>
  </link>

  <!-- numbers: rtt_lwr origin/axis; LWR4+ limits; rtt_lwr CAD link 5 -->
  <joint name="lwr_joint_5" type="revolute">
    <parent link="lwr_link_4"/>
    <child link="lwr_link_5"/>
    <origin xyz="0 0 0.1915" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="100" velocity="3.5604716740684323"/>
  </joint>
  <link name="lwr_link_5">
    <inertial>
      <origin xyz="0 0.020775 0.086205" rpy="0 0 0"/>
      <mass value="1.60060"/>
      <inertia ixx="0.0088081" ixy="0" ixz="0" iyy="0.0081352" iyz="0.0026144" izz="0.0035971"/>
    </inertial>
  </link>

  <!-- numbers: rtt_lwr origin/axis; LWR4+ limits; rtt_lwr CAD link 6, inertia corrected (/10) -->
  <joint name="lwr_joint_6" type="revolute">
    <parent link="lwr_link_5"/>
    <child link="lwr_link_6"/>
    <origin xyz="0 0 0.1985" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="38" velocity="3.2114058236695664"/>
  </joint>
  <link name="lwr_link_6">
    <inertial>
      <origin xyz="0 -0.004518 -0.002953" rpy="0 0 0"/>
      <mass value="1.49302"/>
      <inertia ixx="0.0029854" ixy="0" ixz="0" iyy="0.0029983" iyz="-0.0000025" izz="0.0032363"/>
    </inertial>
  </link>

  <!-- numbers: rtt_lwr origin/axis; LWR4+ limits; rtt_lwr CAD link 7 (flange), inertia corrected (/1000) -->
  <joint name="lwr_joint_7" type="revolute">
    <parent link="lwr_link_6"/>
    <child link="lwr_link_7"/>
    <origin xyz="0 0 0.078" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="38" velocity="3.2114058236695664"/>
  </joint>
  <link name="lwr_link_7">
    <inertial>
      <origin xyz="0 0 -0.015815" rpy="0 0 0"/>
      <mass value="0.108688"/>
      <inertia ixx="4.179e-5" ixy="0" ixz="0" iyy="4.179e-5" iyz="0" izz="7.008e-5"/>
    </inertial>
  </link>

  <!-- flange frame: the link-7 origin (no tool mounted) -->
  <joint name="lwr_flange_joint" type="fixed">
    <parent link="lwr_link_7"/>
    <child link="lwr_flange"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="lwr_flange"/>

  <!-- tool centre point: 0.0 m beyond the flange until a tool is defined -->
  <joint name="lwr_tcp_joint" type="fixed">
    <parent link="lwr_flange"/>
    <child link="lwr_tcp"/>
    <origin xyz="0 0 0.0" rpy="0 0 0"/>
  </joint>
  <link name="lwr_tcp"/>

</robot>
