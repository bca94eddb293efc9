<?xml version="1.0"?>
<!--
  The robot of tutorial 2 (docs/tutorials/02-own-robot.md): a planar arm of
  three revolute joints about z with links of 0.25, 0.2 and 0.15 m (capsules
  of radius 0.02, written as cylinders along each link's x axis, the form
  waymaker-robot reads as a planar capsule chain). Joint limits +-2.6 rad.
  The tip link (no geometry) marks the end effector.
-->
<robot name="three_link_arm">
  <link name="base"/>

  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="10" velocity="2"/>
  </joint>
  <link name="upper_arm">
    <collision>
      <origin xyz="0.125 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder length="0.25" radius="0.02"/></geometry>
    </collision>
  </link>

  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="10" velocity="2"/>
  </joint>
  <link name="forearm">
    <collision>
      <origin xyz="0.1 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder length="0.2" radius="0.02"/></geometry>
    </collision>
  </link>

  <joint name="wrist" type="revolute">
    <parent link="forearm"/>
    <child link="hand"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="10" velocity="2"/>
  </joint>
  <link name="hand">
    <collision>
      <origin xyz="0.075 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder length="0.15" radius="0.02"/></geometry>
    </collision>
  </link>

  <joint name="tip_joint" type="fixed">
    <parent link="hand"/>
    <child link="tip"/>
    <origin xyz="0.15 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
