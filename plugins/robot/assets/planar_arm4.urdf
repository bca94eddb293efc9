<?xml version="1.0"?>
<!--
  The planar 4-link arm of waymaker's 2-D tasks (after MoPA-RL's 2-D pusher):
  4 revolute joints about z, links of 0.1 m in the x-y plane, capsule links of
  radius 0.01. Joint 0 is limited to +-3.14159 (MoPA-RL's "unlimited" hinge),
  joints 1-3 to +-3.0 rad.

  Capsules: each link's collision <cylinder length="0.1" radius="0.01"> is
  centred half-way along the link and rotated (pitch pi/2) so that its axis
  runs along the link's x axis from the joint to the next joint. waymaker-robot
  reads a cylinder as the capsule of that axis segment swept by its radius
  (a half-ball of radius 0.01 past each end), the link shape of MuJoCo's
  fromto capsules and of the bench scene format.

  The fingertip link (no collision geometry) marks the end effector.
-->
<robot name="planar_arm4">
  <link name="base_link"/>

  <joint name="joint0" type="revolute">
    <parent link="base_link"/>
    <child link="link0"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="2"/>
  </joint>
  <link name="link0">
    <visual>
      <origin xyz="0.05 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder length="0.1" radius="0.01"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.05 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder length="0.1" radius="0.01"/></geometry>
    </collision>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="link0"/>
    <child link="link1"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0" upper="3.0" effort="10" velocity="2"/>
  </joint>
  <link name="link1">
    <visual>
      <origin xyz="0.05 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder length="0.1" radius="0.01"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.05 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder length="0.1" radius="0.01"/></geometry>
    </collision>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0" upper="3.0" effort="10" velocity="2"/>
  </joint>
  <link name="link2">
    <visual>
      <origin xyz="0.05 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder length="0.1" radius="0.01"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.05 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder length="0.1" radius="0.01"/></geometry>
    </collision>
  </link>

  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0" upper="3.0" effort="10" velocity="2"/>
  </joint>
  <link name="link3">
    <visual>
      <origin xyz="0.05 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder length="0.1" radius="0.01"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.05 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder length="0.1" radius="0.01"/></geometry>
    </collision>
  </link>

  <joint name="fingertip_joint" type="fixed">
    <parent link="link3"/>
    <child link="fingertip"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
  </joint>
  <link name="fingertip"/>
</robot>
