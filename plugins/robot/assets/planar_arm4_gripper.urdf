<?xml version="1.0"?>
<!--
  The planar 4-link arm of planar_arm4.urdf with MoPA-RL's U-shaped gripper
  on its last link: a palm across the arm 0.11 m past the last joint (just
  clear of the last link's capsule end) and two fingers from its ends,
  pointing forward, all capsules of radius 0.01. The end effector
  (fingertip) is the palm's centre, as MoPA-RL's fingertip site.

  Sized for the pusher's object, a disc of radius 0.02 (MoPA-RL's is a cube
  of half-size 0.01, its fingers 0.06 apart and 0.03 long): fingers 0.07
  apart and 0.04 long, so the disc sits between them with 0.005 to spare on
  each side and, pressed against the palm, is covered to its far edge. The
  gap between the fingers (0.05) is narrower than the tasks' smallest
  obstacle (0.06 across): a gripper that an obstacle fits into can hug it,
  and such states are pockets the planner rarely finds a way out of.

  Capsules are written as cylinders (see planar_arm4.urdf); waymaker-robot
  reads the capsules of links fixed past the last joint as the arm's tool.
-->
<robot name="planar_arm4_gripper">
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
    <origin xyz="0.11 0 0" rpy="0 0 0"/>
  </joint>
  <link name="fingertip">
    <!-- The palm, from (0, -0.035) to (0, 0.035). -->
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder length="0.07" radius="0.01"/></geometry>
    </collision>
    <!-- The fingers, from (0, +-0.035) to (0.04, +-0.035). -->
    <collision>
      <origin xyz="0.02 0.035 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder length="0.04" radius="0.01"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.02 -0.035 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder length="0.04" radius="0.01"/></geometry>
    </collision>
  </link>
</robot>
