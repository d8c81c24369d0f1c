<?xml version="1.0"?>
<!--
  KUKA LBR iiwa 14 R820, one arm with a generic gripper, as modelled by cfk.

  Written by the cfk project from published facts; not derived from, and not a copy of, KUKA's or
  any community description. Sources (see the README, "Robot models"):
  - kinematics: KUKA's LBR iiwa 14 R820 data sheet: joint offsets along the arm 0.1575, 0.2025,
    0.2045, 0.2155, 0.1845, 0.2155, 0.081 m, the media flange 0.045 m past A7. Joint directions
    and zero as KUKA's controller reports them: the arm upright at q = 0, A1 A3 A5 A7 turning
    about the arm's axis, A2 A4 A6 across it (A2 positive tilts the arm towards the base's +x).
  - limits: +-170 120 170 120 170 120 175 deg; 85 85 100 75 130 135 135 deg/s (data sheet);
    torques 320 320 176 176 110 40 40 Nm.
  - link masses: cfk's estimates (22.1 kg for the moving links; the fixed base, about 7.8 kg,
    makes up the data sheet's 29.9 kg and is not modelled); inertias are cfk's own (solid
    cylinders of the link's first collision shape).
  - collision: cfk's own cylinders (radius 0.07 m, 0.065 at the wrist) along each link and a
    sphere round the housings of A2 to A6, sized from the offsets above; the gripper is a generic
    0.1 m long, 0.04 m radius cylinder with its tool point 0.12 m past the flange. An
    approximation, not KUKA's meshes.
-->
<robot name="iiwa14">
  <link name="iiwa14_link0">
    <collision name="iiwa14_link0_0"><origin xyz="0 0 0.07875" rpy="0 0 0"/><geometry><cylinder radius="0.11" length="0.1575"/></geometry></collision>
  </link>
  <link name="iiwa14_link1">
    <inertial><origin xyz="0 0 0.09" rpy="0 0 0"/><mass value="3.4525"/>
      <inertia ixx="0.0135510625" ixy="0" ixz="0" iyy="0.0135510625" iyz="0" izz="0.008458625"/></inertial>
    <collision name="iiwa14_link1_0"><origin xyz="0 0 0.09" rpy="0 0 0"/><geometry><cylinder radius="0.07" length="0.18"/></geometry></collision>
    <collision name="iiwa14_link1_1"><origin xyz="0 0 0.2025" rpy="0 0 0"/><geometry><sphere radius="0.08"/></geometry></collision>
  </link>
  <joint name="iiwa14_a1" type="revolute"><parent link="iiwa14_link0"/><child link="iiwa14_link1"/><origin xyz="0 0 0.1575" rpy="0 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-2.9670597283903604" upper="2.9670597283903604" velocity="1.4835298641951802" effort="320.0"/></joint>
  <link name="iiwa14_link2">
    <inertial><origin xyz="0 0.1 0" rpy="1.5707963267948966 0 0"/><mass value="3.4821"/>
      <inertia ixx="0.0158725725" ixy="0" ixz="0" iyy="0.0158725725" iyz="0" izz="0.008531145"/></inertial>
    <collision name="iiwa14_link2_0"><origin xyz="0 0.1 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.07" length="0.2"/></geometry></collision>
    <collision name="iiwa14_link2_1"><origin xyz="0 0.2045 0" rpy="0 0 0"/><geometry><sphere radius="0.075"/></geometry></collision>
  </link>
  <joint name="iiwa14_a2" type="revolute"><parent link="iiwa14_link1"/><child link="iiwa14_link2"/><origin xyz="0 0 0.2025" rpy="1.5707963267948966 0 3.141592653589793"/>
    <axis xyz="0 0 1"/><limit lower="-2.0943951023931953" upper="2.0943951023931953" velocity="1.4835298641951802" effort="320.0"/></joint>
  <link name="iiwa14_link3">
    <inertial><origin xyz="0 0 0.1" rpy="0 0 0"/><mass value="4.05623"/>
      <inertia ixx="0.01848964841666667" ixy="0" ixz="0" iyy="0.01848964841666667" iyz="0" izz="0.0099377635"/></inertial>
    <collision name="iiwa14_link3_0"><origin xyz="0 0 0.1" rpy="0 0 0"/><geometry><cylinder radius="0.07" length="0.2"/></geometry></collision>
    <collision name="iiwa14_link3_1"><origin xyz="0 0 0.2155" rpy="0 0 0"/><geometry><sphere radius="0.075"/></geometry></collision>
  </link>
  <joint name="iiwa14_a3" type="revolute"><parent link="iiwa14_link2"/><child link="iiwa14_link3"/><origin xyz="0 0.2045 0" rpy="1.5707963267948966 0 3.141592653589793"/>
    <axis xyz="0 0 1"/><limit lower="-2.9670597283903604" upper="2.9670597283903604" velocity="1.7453292519943295" effort="176.0"/></joint>
  <link name="iiwa14_link4">
    <inertial><origin xyz="0 0.09 0" rpy="1.5707963267948966 0 0"/><mass value="3.4822"/>
      <inertia ixx="0.013667635" ixy="0" ixz="0" iyy="0.013667635" iyz="0" izz="0.00853139"/></inertial>
    <collision name="iiwa14_link4_0"><origin xyz="0 0.09 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.07" length="0.18"/></geometry></collision>
    <collision name="iiwa14_link4_1"><origin xyz="0 0.1845 0" rpy="0 0 0"/><geometry><sphere radius="0.07"/></geometry></collision>
  </link>
  <joint name="iiwa14_a4" type="revolute"><parent link="iiwa14_link3"/><child link="iiwa14_link4"/><origin xyz="0 0 0.2155" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-2.0943951023931953" upper="2.0943951023931953" velocity="1.3089969389957472" effort="176.0"/></joint>
  <link name="iiwa14_link5">
    <inertial><origin xyz="0 0 0.1" rpy="0 0 0"/><mass value="2.1633"/>
      <inertia ixx="0.009495985625" ixy="0" ixz="0" iyy="0.009495985625" iyz="0" izz="0.00456997125"/></inertial>
    <collision name="iiwa14_link5_0"><origin xyz="0 0 0.1" rpy="0 0 0"/><geometry><cylinder radius="0.065" length="0.2"/></geometry></collision>
    <collision name="iiwa14_link5_1"><origin xyz="0 0 0.2155" rpy="0 0 0"/><geometry><sphere radius="0.07"/></geometry></collision>
  </link>
  <joint name="iiwa14_a5" type="revolute"><parent link="iiwa14_link4"/><child link="iiwa14_link5"/><origin xyz="0 0.1845 0" rpy="-1.5707963267948966 3.141592653589793 0"/>
    <axis xyz="0 0 1"/><limit lower="-2.9670597283903604" upper="2.9670597283903604" velocity="2.2689280275926285" effort="110.0"/></joint>
  <link name="iiwa14_link6">
    <inertial><origin xyz="0 0.04 0" rpy="1.5707963267948966 0 0"/><mass value="2.3466"/>
      <inertia ixx="0.00443409625" ixy="0" ixz="0" iyy="0.00443409625" iyz="0" izz="0.0049571925"/></inertial>
    <collision name="iiwa14_link6_0"><origin xyz="0 0.04 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.065" length="0.1"/></geometry></collision>
  </link>
  <joint name="iiwa14_a6" type="revolute"><parent link="iiwa14_link5"/><child link="iiwa14_link6"/><origin xyz="0 0 0.2155" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-2.0943951023931953" upper="2.0943951023931953" velocity="2.356194490192345" effort="40.0"/></joint>
  <link name="iiwa14_link7">
    <inertial><origin xyz="0 0 0.0225" rpy="0 0 0"/><mass value="3.129"/>
      <inertia ixx="0.00248364375" ixy="0" ixz="0" iyy="0.00248364375" iyz="0" izz="0.00391125"/></inertial>
    <collision name="iiwa14_link7_0"><origin xyz="0 0 0.0225" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.045"/></geometry></collision>
  </link>
  <joint name="iiwa14_a7" type="revolute"><parent link="iiwa14_link6"/><child link="iiwa14_link7"/><origin xyz="0 0.081 0" rpy="-1.5707963267948966 3.141592653589793 0"/>
    <axis xyz="0 0 1"/><limit lower="-3.0543261909900767" upper="3.0543261909900767" velocity="2.356194490192345" effort="40.0"/></joint>
  <link name="iiwa14_flange"/>
  <joint name="iiwa14_flange_joint" type="fixed"><parent link="iiwa14_link7"/><child link="iiwa14_flange"/><origin xyz="0 0 0.045" rpy="0 0 0"/></joint>
  <link name="iiwa14_gripper">
    <inertial><origin xyz="0 0 0.05" rpy="0 0 0"/><mass value="0.5"/>
      <inertia ixx="0.0006" ixy="0" ixz="0" iyy="0.0006" iyz="0" izz="0.0004"/></inertial>
    <collision name="iiwa14_gripper_body"><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><cylinder radius="0.04" length="0.1"/></geometry></collision>
  </link>
  <joint name="iiwa14_gripper_joint" type="fixed"><parent link="iiwa14_flange"/><child link="iiwa14_gripper"/><origin xyz="0 0 0" rpy="0 0 0"/></joint>
  <link name="iiwa14_tcp"/>
  <joint name="iiwa14_tcp_joint" type="fixed"><parent link="iiwa14_gripper"/><child link="iiwa14_tcp"/><origin xyz="0 0 0.12" rpy="0 0 0"/></joint>
</robot>
