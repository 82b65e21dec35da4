<?xml version="1.0"?>
<!-- An insect-like hexapod for cpgait's import tests (issue 16): yaw-pitch-pitch legs
     whose femur and tibia turn about +y, the tibia straight down at 0; no keyframe. 1.75 kg. -->
<robot name="bug6">
  <link name="base_link">
    <inertial><origin xyz="0 0 0"/><mass value="0.886"/><inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/></inertial>
    <collision><geometry><box size="0.32 0.12 0.04"/></geometry></collision>
  </link>
  <link name="l1_coxa">
    <inertial><origin xyz="0.02 0 0"/><mass value="0.05"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <joint name="l1_yaw" type="revolute"><parent link="base_link"/><child link="l1_coxa"/>
    <origin xyz="0.15 0.06 0" rpy="0 0 0.785398163"/><axis xyz="0 0 1"/><limit lower="-0.8" upper="0.8" effort="2" velocity="6"/></joint>
  <link name="l1_femur">
    <inertial><origin xyz="0.04 0 0"/><mass value="0.06"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <collision><origin xyz="0.04 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.008" length="0.08"/></geometry></collision>
  </link>
  <joint name="l1_lift" type="revolute"><parent link="l1_coxa"/><child link="l1_femur"/>
    <origin xyz="0.04 0 0"/><axis xyz="0 1 0"/><limit lower="-1.2" upper="1.2" effort="2" velocity="6"/></joint>
  <link name="l1_tibia">
    <inertial><origin xyz="0 0 -0.06"/><mass value="0.03"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <joint name="l1_knee" type="revolute"><parent link="l1_femur"/><child link="l1_tibia"/>
    <origin xyz="0.08 0 0"/><axis xyz="0 1 0"/><limit lower="-1.2" upper="1.2" effort="2" velocity="6"/></joint>
  <link name="l1_tip">
    <collision><geometry><sphere radius="0.008"/></geometry></collision>
  </link>
  <joint name="l1_tip" type="fixed"><parent link="l1_tibia"/><child link="l1_tip"/><origin xyz="0 0 -0.12"/></joint>
  <link name="r1_coxa">
    <inertial><origin xyz="0.02 0 0"/><mass value="0.05"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <joint name="r1_yaw" type="revolute"><parent link="base_link"/><child link="r1_coxa"/>
    <origin xyz="0.15 -0.06 0" rpy="0 0 -0.785398163"/><axis xyz="0 0 1"/><limit lower="-0.8" upper="0.8" effort="2" velocity="6"/></joint>
  <link name="r1_femur">
    <inertial><origin xyz="0.04 0 0"/><mass value="0.06"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <collision><origin xyz="0.04 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.008" length="0.08"/></geometry></collision>
  </link>
  <joint name="r1_lift" type="revolute"><parent link="r1_coxa"/><child link="r1_femur"/>
    <origin xyz="0.04 0 0"/><axis xyz="0 1 0"/><limit lower="-1.2" upper="1.2" effort="2" velocity="6"/></joint>
  <link name="r1_tibia">
    <inertial><origin xyz="0 0 -0.06"/><mass value="0.03"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <joint name="r1_knee" type="revolute"><parent link="r1_femur"/><child link="r1_tibia"/>
    <origin xyz="0.08 0 0"/><axis xyz="0 1 0"/><limit lower="-1.2" upper="1.2" effort="2" velocity="6"/></joint>
  <link name="r1_tip">
    <collision><geometry><sphere radius="0.008"/></geometry></collision>
  </link>
  <joint name="r1_tip" type="fixed"><parent link="r1_tibia"/><child link="r1_tip"/><origin xyz="0 0 -0.12"/></joint>
  <link name="l2_coxa">
    <inertial><origin xyz="0.02 0 0"/><mass value="0.05"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <joint name="l2_yaw" type="revolute"><parent link="base_link"/><child link="l2_coxa"/>
    <origin xyz="0.0 0.07 0" rpy="0 0 1.570796327"/><axis xyz="0 0 1"/><limit lower="-0.8" upper="0.8" effort="2" velocity="6"/></joint>
  <link name="l2_femur">
    <inertial><origin xyz="0.04 0 0"/><mass value="0.06"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <collision><origin xyz="0.04 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.008" length="0.08"/></geometry></collision>
  </link>
  <joint name="l2_lift" type="revolute"><parent link="l2_coxa"/><child link="l2_femur"/>
    <origin xyz="0.04 0 0"/><axis xyz="0 1 0"/><limit lower="-1.2" upper="1.2" effort="2" velocity="6"/></joint>
  <link name="l2_tibia">
    <inertial><origin xyz="0 0 -0.06"/><mass value="0.03"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <joint name="l2_knee" type="revolute"><parent link="l2_femur"/><child link="l2_tibia"/>
    <origin xyz="0.08 0 0"/><axis xyz="0 1 0"/><limit lower="-1.2" upper="1.2" effort="2" velocity="6"/></joint>
  <link name="l2_tip">
    <collision><geometry><sphere radius="0.008"/></geometry></collision>
  </link>
  <joint name="l2_tip" type="fixed"><parent link="l2_tibia"/><child link="l2_tip"/><origin xyz="0 0 -0.12"/></joint>
  <link name="r2_coxa">
    <inertial><origin xyz="0.02 0 0"/><mass value="0.05"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <joint name="r2_yaw" type="revolute"><parent link="base_link"/><child link="r2_coxa"/>
    <origin xyz="0.0 -0.07 0" rpy="0 0 -1.570796327"/><axis xyz="0 0 1"/><limit lower="-0.8" upper="0.8" effort="2" velocity="6"/></joint>
  <link name="r2_femur">
    <inertial><origin xyz="0.04 0 0"/><mass value="0.06"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <collision><origin xyz="0.04 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.008" length="0.08"/></geometry></collision>
  </link>
  <joint name="r2_lift" type="revolute"><parent link="r2_coxa"/><child link="r2_femur"/>
    <origin xyz="0.04 0 0"/><axis xyz="0 1 0"/><limit lower="-1.2" upper="1.2" effort="2" velocity="6"/></joint>
  <link name="r2_tibia">
    <inertial><origin xyz="0 0 -0.06"/><mass value="0.03"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <joint name="r2_knee" type="revolute"><parent link="r2_femur"/><child link="r2_tibia"/>
    <origin xyz="0.08 0 0"/><axis xyz="0 1 0"/><limit lower="-1.2" upper="1.2" effort="2" velocity="6"/></joint>
  <link name="r2_tip">
    <collision><geometry><sphere radius="0.008"/></geometry></collision>
  </link>
  <joint name="r2_tip" type="fixed"><parent link="r2_tibia"/><child link="r2_tip"/><origin xyz="0 0 -0.12"/></joint>
  <link name="l3_coxa">
    <inertial><origin xyz="0.02 0 0"/><mass value="0.05"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <joint name="l3_yaw" type="revolute"><parent link="base_link"/><child link="l3_coxa"/>
    <origin xyz="-0.15 0.06 0" rpy="0 0 2.356194490"/><axis xyz="0 0 1"/><limit lower="-0.8" upper="0.8" effort="2" velocity="6"/></joint>
  <link name="l3_femur">
    <inertial><origin xyz="0.04 0 0"/><mass value="0.06"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <collision><origin xyz="0.04 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.008" length="0.08"/></geometry></collision>
  </link>
  <joint name="l3_lift" type="revolute"><parent link="l3_coxa"/><child link="l3_femur"/>
    <origin xyz="0.04 0 0"/><axis xyz="0 1 0"/><limit lower="-1.2" upper="1.2" effort="2" velocity="6"/></joint>
  <link name="l3_tibia">
    <inertial><origin xyz="0 0 -0.06"/><mass value="0.03"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <joint name="l3_knee" type="revolute"><parent link="l3_femur"/><child link="l3_tibia"/>
    <origin xyz="0.08 0 0"/><axis xyz="0 1 0"/><limit lower="-1.2" upper="1.2" effort="2" velocity="6"/></joint>
  <link name="l3_tip">
    <collision><geometry><sphere radius="0.008"/></geometry></collision>
  </link>
  <joint name="l3_tip" type="fixed"><parent link="l3_tibia"/><child link="l3_tip"/><origin xyz="0 0 -0.12"/></joint>
  <link name="r3_coxa">
    <inertial><origin xyz="0.02 0 0"/><mass value="0.05"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <joint name="r3_yaw" type="revolute"><parent link="base_link"/><child link="r3_coxa"/>
    <origin xyz="-0.15 -0.06 0" rpy="0 0 -2.356194490"/><axis xyz="0 0 1"/><limit lower="-0.8" upper="0.8" effort="2" velocity="6"/></joint>
  <link name="r3_femur">
    <inertial><origin xyz="0.04 0 0"/><mass value="0.06"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
    <collision><origin xyz="0.04 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.008" length="0.08"/></geometry></collision>
  </link>
  <joint name="r3_lift" type="revolute"><parent link="r3_coxa"/><child link="r3_femur"/>
    <origin xyz="0.04 0 0"/><axis xyz="0 1 0"/><limit lower="-1.2" upper="1.2" effort="2" velocity="6"/></joint>
  <link name="r3_tibia">
    <inertial><origin xyz="0 0 -0.06"/><mass value="0.03"/><inertia ixx="1e-05" ixy="0" ixz="0" iyy="1e-05" iyz="0" izz="1e-05"/></inertial>
  </link>
  <joint name="r3_knee" type="revolute"><parent link="r3_femur"/><child link="r3_tibia"/>
    <origin xyz="0.08 0 0"/><axis xyz="0 1 0"/><limit lower="-1.2" upper="1.2" effort="2" velocity="6"/></joint>
  <link name="r3_tip">
    <collision><geometry><sphere radius="0.008"/></geometry></collision>
  </link>
  <joint name="r3_tip" type="fixed"><parent link="r3_tibia"/><child link="r3_tip"/><origin xyz="0 0 -0.12"/></joint>
</robot>
