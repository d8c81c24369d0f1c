<?xml version="1.0"?>
<!--
  Baxter (Rethink Robotics), both arms, as modelled by cfk.

  Written by the cfk project from published kinematic and inertial facts (joint origins, axes,
  limits, link masses and inertias, collision cylinders of the arm links). Joint and link names
  follow the Baxter SDK so that targets and joint states carry over. Not derived from, and not a
  copy of, Rethink's baxter.urdf; tests may compare against that file when it is available.

  cfk modelling decisions:
  - No gripper is fitted: <side>_gripper is 0.025 m past <side>_hand (the SDK endpoint frame).
  - Frame-only links (cameras, range sensor, accelerometer, navigator buttons) are left out.
  - The upper-arm and forearm tubes are collision cylinders of upper_elbow and upper_forearm.
  - The torso and pedestal are two vertical cylinders (cfk's own approximation of the robot's
    body), and the pedestal and head inertias are cfk's estimates (their masses are Baxter's); the
    head is the two r = 0.22 m spheres Baxter's own collision model uses.
-->
<robot name="baxter">
  <link name="base"/>
  <link name="torso">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="35.336455"/>
      <inertia ixx="1.849155" ixy="-0.000354" ixz="-0.154188" iyy="1.662671" iyz="0.003292" izz="0.802239"/></inertial>
    <collision name="torso_cylinder"><origin xyz="-0.04 0 -0.02" rpy="0 0 0"/><geometry><cylinder length="0.64" radius="0.17"/></geometry></collision>
  </link>
  <joint name="torso_t0" type="fixed"><parent link="base"/><child link="torso"/><origin xyz="0 0 0" rpy="0 0 0"/></joint>
  <link name="pedestal">
    <inertial><origin xyz="0 0 -0.6" rpy="0 0 0"/><mass value="60.86397744"/>
      <inertia ixx="5.0" ixy="0" ixz="0" iyy="5.0" iyz="0" izz="3.0"/></inertial>
    <collision name="pedestal_cylinder"><origin xyz="0 0 -0.64" rpy="0 0 0"/><geometry><cylinder length="0.60" radius="0.30"/></geometry></collision>
  </link>
  <joint name="pedestal_fixed" type="fixed"><parent link="torso"/><child link="pedestal"/><origin xyz="0 0 0" rpy="0 0 0"/></joint>
  <link name="head">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.547767"/>
      <inertia ixx="0.004641" ixy="0" ixz="0" iyy="0.004641" iyz="0" izz="0.003289"/></inertial>
    <collision name="head_sphere_1"><origin xyz="-0.07 -0.04 0.0" rpy="0 0 0"/><geometry><sphere radius="0.22"/></geometry></collision>
    <collision name="head_sphere_2"><origin xyz="-0.07 0.04 0.0" rpy="0 0 0"/><geometry><sphere radius="0.22"/></geometry></collision>
  </link>
  <joint name="head_fixed" type="fixed"><parent link="base"/><child link="head"/><origin xyz="0.11 0 0.75" rpy="0 0 0"/></joint>

  <!-- left arm -->
  <link name="left_arm_mount"/>
  <joint name="left_torso_arm_mount" type="fixed"><parent link="torso"/><child link="left_arm_mount"/><origin xyz="0.024645 0.219645 0.118588" rpy="0 0 0.7854"/></joint>
  <link name="left_upper_shoulder">
    <inertial><origin xyz="0.01783 0.00086 0.19127" rpy="0 0 0"/><mass value="5.70044"/>
      <inertia ixx="0.04709102262" ixy="0.00012787556" ixz="0.00614870039" iyy="0.03766976455" iyz="0.00078086899" izz="0.03595988478"/></inertial>
    <collision name="left_upper_shoulder_0"><origin xyz="0 0 0.1361" rpy="0 0 0"/><geometry><cylinder length="0.2722" radius="0.06"/></geometry></collision>
  </link>
  <joint name="left_s0" type="revolute"><parent link="left_arm_mount"/><child link="left_upper_shoulder"/>
    <origin xyz="0.055695 0 0.011038" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1.70167993878" upper="1.70167993878" velocity="1.5" effort="50.0"/><dynamics damping="0.7" friction="0"/></joint>
  <link name="left_lower_shoulder">
    <inertial><origin xyz="0.06845 0.00269 -0.00529" rpy="0 0 0"/><mass value="3.22698"/>
      <inertia ixx="0.01175209419" ixy="-0.00030096398" ixz="0.00207675762" iyy="0.0278859752" iyz="-0.00018821993" izz="0.02078749298"/></inertial>
    <collision name="left_lower_shoulder_0"><origin xyz="0 0 0.0" rpy="0 0 0"/><geometry><cylinder length="0.12" radius="0.06"/></geometry></collision>
  </link>
  <joint name="left_s1" type="revolute"><parent link="left_upper_shoulder"/><child link="left_lower_shoulder"/>
    <origin xyz="0.069 0 0.27035" rpy="-1.57079632679 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.147" upper="1.047" velocity="1.5" effort="100.0"/><dynamics damping="0.7" friction="0"/></joint>
  <link name="left_upper_elbow">
    <inertial><origin xyz="-0.00276 0.00132 0.18086" rpy="0 0 0"/><mass value="4.31272"/>
      <inertia ixx="0.02661733557" ixy="0.00029270634" ixz="0.00392189887" iyy="0.02844355207" iyz="0.0010838933" izz="0.01248008322"/></inertial>
    <collision name="left_upper_elbow_0"><origin xyz="0 0 -0.0535" rpy="0 0 0"/><geometry><cylinder length="0.107" radius="0.06"/></geometry></collision>
    <collision name="left_upper_elbow_1"><origin xyz="0 0 0.1415" rpy="0 0 0"/><geometry><cylinder length="0.273" radius="0.06"/></geometry></collision>
  </link>
  <joint name="left_e0" type="revolute"><parent link="left_lower_shoulder"/><child link="left_upper_elbow"/>
    <origin xyz="0.102 0 0" rpy="1.57079632679 0 1.57079632679"/><axis xyz="0 0 1"/>
    <limit lower="-3.05417993878" upper="3.05417993878" velocity="1.5" effort="50.0"/><dynamics damping="0.7" friction="0"/></joint>
  <link name="left_lower_elbow">
    <inertial><origin xyz="0.02611 0.00159 -0.01117" rpy="0 0 0"/><mass value="2.07206"/>
      <inertia ixx="0.00711582686" ixy="0.00036036173" ixz="0.0007459496" iyy="0.01318227876" iyz="-0.00019663418" izz="0.00926852064"/></inertial>
    <collision name="left_lower_elbow_0"><origin xyz="0 0 0.0" rpy="0 0 0"/><geometry><cylinder length="0.1" radius="0.06"/></geometry></collision>
  </link>
  <joint name="left_e1" type="revolute"><parent link="left_upper_elbow"/><child link="left_lower_elbow"/>
    <origin xyz="0.069 0 0.26242" rpy="-1.57079632679 -1.57079632679 0"/><axis xyz="0 0 1"/>
    <limit lower="-0.05" upper="2.618" velocity="1.5" effort="50.0"/><dynamics damping="0.7" friction="0"/></joint>
  <link name="left_upper_forearm">
    <inertial><origin xyz="-0.00168 0.0046 0.13952" rpy="0 0 0"/><mass value="2.24665"/>
      <inertia ixx="0.01667742825" ixy="0.00018403705" ixz="0.00018657629" iyy="0.01675457264" iyz="-0.00064732352" izz="0.0037463115"/></inertial>
    <collision name="left_upper_forearm_0"><origin xyz="0 0 -0.044" rpy="0 0 0"/><geometry><cylinder length="0.088" radius="0.06"/></geometry></collision>
    <collision name="left_upper_forearm_1"><origin xyz="0 0 0.12041" rpy="0 0 0"/><geometry><cylinder length="0.272" radius="0.06"/></geometry></collision>
  </link>
  <joint name="left_w0" type="revolute"><parent link="left_lower_elbow"/><child link="left_upper_forearm"/>
    <origin xyz="0.10359 0 0" rpy="1.57079632679 0 1.57079632679"/><axis xyz="0 0 1"/>
    <limit lower="-3.059" upper="3.059" velocity="4.0" effort="15.0"/><dynamics damping="0.7" friction="0"/></joint>
  <link name="left_lower_forearm">
    <inertial><origin xyz="0.06041 0.00697 0.006" rpy="0 0 0"/><mass value="1.60979"/>
      <inertia ixx="0.00387607152" ixy="-0.00044384784" ixz="-0.00021115038" iyy="0.00700537914" iyz="0.00015348067" izz="0.0055275524"/></inertial>
    <collision name="left_lower_forearm_0"><origin xyz="0 0 0.0" rpy="0 0 0"/><geometry><cylinder length="0.1" radius="0.06"/></geometry></collision>
  </link>
  <joint name="left_w1" type="revolute"><parent link="left_upper_forearm"/><child link="left_lower_forearm"/>
    <origin xyz="0.01 0 0.2707" rpy="-1.57079632679 -1.57079632679 0"/><axis xyz="0 0 1"/>
    <limit lower="-1.57079632679" upper="2.094" velocity="4.0" effort="15.0"/><dynamics damping="0.7" friction="0"/></joint>
  <link name="left_wrist">
    <inertial><origin xyz="0.00198 0.00125 0.01855" rpy="0 0 0"/><mass value="0.35093"/>
      <inertia ixx="0.00025289155" ixy="5.75311e-06" ixz="-1.59345e-06" iyy="0.0002688601" iyz="-5.19818e-06" izz="0.0003074118"/></inertial>
    <collision name="left_wrist_0"><origin xyz="0 0 0.0" rpy="0 0 0"/><geometry><cylinder length="0.165" radius="0.06"/></geometry></collision>
  </link>
  <joint name="left_w2" type="revolute"><parent link="left_lower_forearm"/><child link="left_wrist"/>
    <origin xyz="0.115975 0 0" rpy="1.57079632679 0 1.57079632679"/><axis xyz="0 0 1"/>
    <limit lower="-3.059" upper="3.059" velocity="4.0" effort="15.0"/><dynamics damping="0.7" friction="0"/></joint>
  <link name="left_hand">
    <inertial><origin xyz="0.01093 0.00042 -0.01532" rpy="0 0 0"/><mass value="0.19125"/>
      <inertia ixx="0.00017588" ixy="1.47073e-06" ixz="2.43633e-05" iyy="0.00021166377" iyz="1.72689e-06" izz="0.00023745397"/></inertial>
    <collision name="left_hand_0"><origin xyz="0 0 -0.0232" rpy="0 0 0"/><geometry><cylinder length="0.0464" radius="0.04"/></geometry></collision>
  </link>
  <joint name="left_hand" type="fixed"><parent link="left_wrist"/><child link="left_hand"/><origin xyz="0 0 0.11355" rpy="0 0 0"/></joint>
  <link name="left_gripper_base"/>
  <joint name="left_gripper_base" type="fixed"><parent link="left_hand"/><child link="left_gripper_base"/><origin xyz="0 0 0" rpy="0 0 0"/></joint>
  <link name="left_gripper"/>
  <joint name="left_endpoint" type="fixed"><parent link="left_gripper_base"/><child link="left_gripper"/><origin xyz="0 0 0.025" rpy="0 0 0"/></joint>

  <!-- right arm -->
  <link name="right_arm_mount"/>
  <joint name="right_torso_arm_mount" type="fixed"><parent link="torso"/><child link="right_arm_mount"/><origin xyz="0.024645 -0.219645 0.118588" rpy="0 0 -0.7854"/></joint>
  <link name="right_upper_shoulder">
    <inertial><origin xyz="0.01783 0.00086 0.19127" rpy="0 0 0"/><mass value="5.70044"/>
      <inertia ixx="0.04709102262" ixy="0.00012787556" ixz="0.00614870039" iyy="0.03766976455" iyz="0.00078086899" izz="0.03595988478"/></inertial>
    <collision name="right_upper_shoulder_0"><origin xyz="0 0 0.1361" rpy="0 0 0"/><geometry><cylinder length="0.2722" radius="0.06"/></geometry></collision>
  </link>
  <joint name="right_s0" type="revolute"><parent link="right_arm_mount"/><child link="right_upper_shoulder"/>
    <origin xyz="0.055695 0 0.011038" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1.70167993878" upper="1.70167993878" velocity="1.5" effort="50.0"/><dynamics damping="0.7" friction="0"/></joint>
  <link name="right_lower_shoulder">
    <inertial><origin xyz="0.06845 0.00269 -0.00529" rpy="0 0 0"/><mass value="3.22698"/>
      <inertia ixx="0.01175209419" ixy="-0.00030096398" ixz="0.00207675762" iyy="0.0278859752" iyz="-0.00018821993" izz="0.02078749298"/></inertial>
    <collision name="right_lower_shoulder_0"><origin xyz="0 0 0.0" rpy="0 0 0"/><geometry><cylinder length="0.12" radius="0.06"/></geometry></collision>
  </link>
  <joint name="right_s1" type="revolute"><parent link="right_upper_shoulder"/><child link="right_lower_shoulder"/>
    <origin xyz="0.069 0 0.27035" rpy="-1.57079632679 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.147" upper="1.047" velocity="1.5" effort="100.0"/><dynamics damping="0.7" friction="0"/></joint>
  <link name="right_upper_elbow">
    <inertial><origin xyz="-0.00276 0.00132 0.18086" rpy="0 0 0"/><mass value="4.31272"/>
      <inertia ixx="0.02661733557" ixy="0.00029270634" ixz="0.00392189887" iyy="0.02844355207" iyz="0.0010838933" izz="0.01248008322"/></inertial>
    <collision name="right_upper_elbow_0"><origin xyz="0 0 -0.0535" rpy="0 0 0"/><geometry><cylinder length="0.107" radius="0.06"/></geometry></collision>
    <collision name="right_upper_elbow_1"><origin xyz="0 0 0.1415" rpy="0 0 0"/><geometry><cylinder length="0.273" radius="0.06"/></geometry></collision>
  </link>
  <joint name="right_e0" type="revolute"><parent link="right_lower_shoulder"/><child link="right_upper_elbow"/>
    <origin xyz="0.102 0 0" rpy="1.57079632679 0 1.57079632679"/><axis xyz="0 0 1"/>
    <limit lower="-3.05417993878" upper="3.05417993878" velocity="1.5" effort="50.0"/><dynamics damping="0.7" friction="0"/></joint>
  <link name="right_lower_elbow">
    <inertial><origin xyz="0.02611 0.00159 -0.01117" rpy="0 0 0"/><mass value="2.07206"/>
      <inertia ixx="0.00711582686" ixy="0.00036036173" ixz="0.0007459496" iyy="0.01318227876" iyz="-0.00019663418" izz="0.00926852064"/></inertial>
    <collision name="right_lower_elbow_0"><origin xyz="0 0 0.0" rpy="0 0 0"/><geometry><cylinder length="0.1" radius="0.06"/></geometry></collision>
  </link>
  <joint name="right_e1" type="revolute"><parent link="right_upper_elbow"/><child link="right_lower_elbow"/>
    <origin xyz="0.069 0 0.26242" rpy="-1.57079632679 -1.57079632679 0"/><axis xyz="0 0 1"/>
    <limit lower="-0.05" upper="2.618" velocity="1.5" effort="50.0"/><dynamics damping="0.7" friction="0"/></joint>
  <link name="right_upper_forearm">
    <inertial><origin xyz="-0.00168 0.0046 0.13952" rpy="0 0 0"/><mass value="2.24665"/>
      <inertia ixx="0.01667742825" ixy="0.00018403705" ixz="0.00018657629" iyy="0.01675457264" iyz="-0.00064732352" izz="0.0037463115"/></inertial>
    <collision name="right_upper_forearm_0"><origin xyz="0 0 -0.044" rpy="0 0 0"/><geometry><cylinder length="0.088" radius="0.06"/></geometry></collision>
    <collision name="right_upper_forearm_1"><origin xyz="0 0 0.12041" rpy="0 0 0"/><geometry><cylinder length="0.272" radius="0.06"/></geometry></collision>
  </link>
  <joint name="right_w0" type="revolute"><parent link="right_lower_elbow"/><child link="right_upper_forearm"/>
    <origin xyz="0.10359 0 0" rpy="1.57079632679 0 1.57079632679"/><axis xyz="0 0 1"/>
    <limit lower="-3.059" upper="3.059" velocity="4.0" effort="15.0"/><dynamics damping="0.7" friction="0"/></joint>
  <link name="right_lower_forearm">
    <inertial><origin xyz="0.06041 0.00697 0.006" rpy="0 0 0"/><mass value="1.60979"/>
      <inertia ixx="0.00387607152" ixy="-0.00044384784" ixz="-0.00021115038" iyy="0.00700537914" iyz="0.00015348067" izz="0.0055275524"/></inertial>
    <collision name="right_lower_forearm_0"><origin xyz="0 0 0.0" rpy="0 0 0"/><geometry><cylinder length="0.1" radius="0.06"/></geometry></collision>
  </link>
  <joint name="right_w1" type="revolute"><parent link="right_upper_forearm"/><child link="right_lower_forearm"/>
    <origin xyz="0.01 0 0.2707" rpy="-1.57079632679 -1.57079632679 0"/><axis xyz="0 0 1"/>
    <limit lower="-1.57079632679" upper="2.094" velocity="4.0" effort="15.0"/><dynamics damping="0.7" friction="0"/></joint>
  <link name="right_wrist">
    <inertial><origin xyz="0.00198 0.00125 0.01855" rpy="0 0 0"/><mass value="0.35093"/>
      <inertia ixx="0.00025289155" ixy="5.75311e-06" ixz="-1.59345e-06" iyy="0.0002688601" iyz="-5.19818e-06" izz="0.0003074118"/></inertial>
    <collision name="right_wrist_0"><origin xyz="0 0 0.0" rpy="0 0 0"/><geometry><cylinder length="0.165" radius="0.06"/></geometry></collision>
  </link>
  <joint name="right_w2" type="revolute"><parent link="right_lower_forearm"/><child link="right_wrist"/>
    <origin xyz="0.115975 0 0" rpy="1.57079632679 0 1.57079632679"/><axis xyz="0 0 1"/>
    <limit lower="-3.059" upper="3.059" velocity="4.0" effort="15.0"/><dynamics damping="0.7" friction="0"/></joint>
  <link name="right_hand">
    <inertial><origin xyz="0.01093 0.00042 -0.01532" rpy="0 0 0"/><mass value="0.19125"/>
      <inertia ixx="0.00017588" ixy="1.47073e-06" ixz="2.43633e-05" iyy="0.00021166377" iyz="1.72689e-06" izz="0.00023745397"/></inertial>
    <collision name="right_hand_0"><origin xyz="0 0 -0.0232" rpy="0 0 0"/><geometry><cylinder length="0.0464" radius="0.04"/></geometry></collision>
  </link>
  <joint name="right_hand" type="fixed"><parent link="right_wrist"/><child link="right_hand"/><origin xyz="0 0 0.11355" rpy="0 0 0"/></joint>
  <link name="right_gripper_base"/>
  <joint name="right_gripper_base" type="fixed"><parent link="right_hand"/><child link="right_gripper_base"/><origin xyz="0 0 0" rpy="0 0 0"/></joint>
  <link name="right_gripper"/>
  <joint name="right_endpoint" type="fixed"><parent link="right_gripper_base"/><child link="right_gripper"/><origin xyz="0 0 0.025" rpy="0 0 0"/></joint>
</robot>
