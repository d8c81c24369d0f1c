<?xml version="1.0"?>
<!--
  Franka Emika Panda, one arm with the Franka Hand, as modelled by cfk.

  Written by the cfk project from published facts; not derived from, and not a copy of, Franka's
  franka_description. Sources (see the README, "Robot models"):
  - kinematics: Franka's modified Denavit-Hartenberg table (Craig's convention: a and alpha of
    row i are a_{i-1}, alpha_{i-1}): d1 0.333, d3 0.316, a4 0.0825, a5 -0.0825, d5 0.384,
    a7 0.088 m, alpha -pi/2, pi/2, pi/2, -pi/2, pi/2, pi/2; flange d 0.107 m. Joint i's frame is
    the DH frame i and its axis that frame's z, so q means what libfranka reports.
  - limits: Franka's datasheet (position per joint; velocity 2.175 rad/s for joints 1-4, 2.61 for
    5-7; torque 87 / 12 Nm). Acceleration (15 7.5 10 12.5 15 20 20 rad/s^2) and jerk
    (7500 3750 5000 6250 7500 10000 10000 rad/s^3) have no place in a URDF: cfk's planner keeps
    one acceleration limit for every joint (the config's acceleration_limit_radps2).
  - link masses: the published identification of Gaz et al., RA-L 2019. Inertias are
    cfk's own: a solid cylinder of the link's mass, sized as its first collision cylinder.
  - collision: cfk's own cylinders, radius 0.06 m (0.055 at the wrist), sized from the DH link
    lengths; the hand is a 0.22 m bar across the flange and a finger block (Franka Hand: TCP
    0.1034 m past the flange, turned -45 deg about it). An approximation, not Franka's meshes.
-->
<robot name="panda">
  <link name="panda_link0">
    <collision name="panda_link0_0"><origin xyz="0 0 0.07" rpy="0 0 0"/><geometry><cylinder radius="0.09" length="0.14"/></geometry></collision>
  </link>
  <link name="panda_link1">
    <inertial><origin xyz="0 0 -0.1" rpy="0 0 0"/><mass value="4.970684"/>
      <inertia ixx="0.021042562266666672" ixy="0" ixz="0" iyy="0.021042562266666672" iyz="0" izz="0.0089472312"/></inertial>
    <collision name="panda_link1_0"><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.2"/></geometry></collision>
    <collision name="panda_link1_1"><origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.06" length="0.13"/></geometry></collision>
  </link>
  <joint name="panda_joint1" type="revolute"><parent link="panda_link0"/><child link="panda_link1"/><origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87.0"/></joint>
  <link name="panda_link2">
    <inertial><origin xyz="0 -0.12 0" rpy="1.5707963267948966 0 0"/><mass value="0.646926"/>
      <inertia ixx="0.0036874782" ixy="0" ixz="0" iyy="0.0036874782" iyz="0" izz="0.0011644668"/></inertial>
    <collision name="panda_link2_0"><origin xyz="0 -0.12 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.06" length="0.24"/></geometry></collision>
  </link>
  <joint name="panda_joint2" type="revolute"><parent link="panda_link1"/><child link="panda_link2"/><origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-1.7628" upper="1.7628" velocity="2.175" effort="87.0"/></joint>
  <link name="panda_link3">
    <inertial><origin xyz="0 0 -0.04" rpy="0 0 0"/><mass value="3.228604"/>
      <inertia ixx="0.009793432133333333" ixy="0" ixz="0" iyy="0.009793432133333333" iyz="0" izz="0.0058114872"/></inertial>
    <collision name="panda_link3_0"><origin xyz="0 0 -0.04" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.16"/></geometry></collision>
    <collision name="panda_link3_1"><origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.06" length="0.13"/></geometry></collision>
  </link>
  <joint name="panda_joint3" type="revolute"><parent link="panda_link2"/><child link="panda_link3"/><origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87.0"/></joint>
  <link name="panda_link4">
    <inertial><origin xyz="-0.0412 0.06 0" rpy="-1.5707963267948966 0 0"/><mass value="3.587895"/>
      <inertia ixx="0.0075345795" ixy="0" ixz="0" iyy="0.0075345795" iyz="0" izz="0.006458211"/></inertial>
    <collision name="panda_link4_0"><origin xyz="-0.0412 0.06 0" rpy="-1.5707963267948966 0 0"/><geometry><cylinder radius="0.06" length="0.12"/></geometry></collision>
  </link>
  <joint name="panda_joint4" type="revolute"><parent link="panda_link3"/><child link="panda_link4"/><origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-3.0718" upper="-0.0698" velocity="2.175" effort="87.0"/></joint>
  <link name="panda_link5">
    <inertial><origin xyz="0 0 -0.13" rpy="0 0 0"/><mass value="1.225946"/>
      <inertia ixx="0.008009513866666667" ixy="0" ixz="0" iyy="0.008009513866666667" iyz="0" izz="0.0022067028"/></inertial>
    <collision name="panda_link5_0"><origin xyz="0 0 -0.13" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.26"/></geometry></collision>
    <collision name="panda_link5_1"><origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.055" length="0.12"/></geometry></collision>
  </link>
  <joint name="panda_joint5" type="revolute"><parent link="panda_link4"/><child link="panda_link5"/><origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12.0"/></joint>
  <link name="panda_link6">
    <inertial><origin xyz="0.03 0 0" rpy="0 1.5707963267948966 0"/><mass value="1.666555"/>
      <inertia ixx="0.00326019821875" ixy="0" ixz="0" iyy="0.00326019821875" iyz="0" izz="0.0025206644375000004"/></inertial>
    <collision name="panda_link6_0"><origin xyz="0.03 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.055" length="0.12"/></geometry></collision>
  </link>
  <joint name="panda_joint6" type="revolute"><parent link="panda_link5"/><child link="panda_link6"/><origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-0.0175" upper="3.7525" velocity="2.61" effort="12.0"/></joint>
  <link name="panda_link7">
    <inertial><origin xyz="0 0 0.0285" rpy="0 0 0"/><mass value="0.735522"/>
      <inertia ixx="0.002067061994" ixy="0" ixz="0" iyy="0.002067061994" iyz="0" izz="0.001112477025"/></inertial>
    <collision name="panda_link7_0"><origin xyz="0 0 0.0285" rpy="0 0 0"/><geometry><cylinder radius="0.055" length="0.157"/></geometry></collision>
  </link>
  <joint name="panda_joint7" type="revolute"><parent link="panda_link6"/><child link="panda_link7"/><origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12.0"/></joint>
  <link name="panda_link8"/>
  <joint name="panda_joint8" type="fixed"><parent link="panda_link7"/><child link="panda_link8"/><origin xyz="0 0 0.107" rpy="0 0 0"/></joint>
  <link name="panda_hand">
    <inertial><origin xyz="0 0 0.04" rpy="0 0 0"/><mass value="0.73"/>
      <inertia ixx="0.0030" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0030"/></inertial>
    <collision name="panda_hand_bar"><origin xyz="0 0 0.045" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.04" length="0.22"/></geometry></collision>
    <collision name="panda_hand_fingers"><origin xyz="0 0 0.085" rpy="0 0 0"/><geometry><cylinder radius="0.03" length="0.05"/></geometry></collision>
  </link>
  <joint name="panda_hand_joint" type="fixed"><parent link="panda_link8"/><child link="panda_hand"/><origin xyz="0 0 0" rpy="0 0 -0.7853981633974483"/></joint>
  <link name="panda_hand_tcp"/>
  <joint name="panda_hand_tcp_joint" type="fixed"><parent link="panda_hand"/><child link="panda_hand_tcp"/><origin xyz="0 0 0.1034" rpy="0 0 0"/></joint>
</robot>
