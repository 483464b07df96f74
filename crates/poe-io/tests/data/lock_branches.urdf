<?xml version="1.0"?>
<!-- A small mobile manipulator for the locking tests (tests/urdf_lock.rs): a prismatic lift and a
     2-joint arm (the chain base -> tool), a 2-joint head branch on the torso and a finger on the
     last arm link (locked, merged onto them), two wheels off the fixed base. Golden numbers:
     lock_branches_pinocchio.py (its output: lock_branches_pinocchio.txt). -->
<robot name="lock_branches">
  <link name="base">
    <inertial><origin xyz="0 0 0.1"/><mass value="20"/><inertia ixx="0.5" ixy="0" ixz="0" iyy="0.5" iyz="0" izz="0.8"/></inertial>
  </link>
  <link name="wheel_left_link">
    <inertial><mass value="1.5"/><inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.007"/></inertial>
  </link>
  <link name="wheel_right_link">
    <inertial><mass value="1.5"/><inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.007"/></inertial>
  </link>
  <link name="torso">
    <inertial><origin xyz="0.02 0 0.3" rpy="0 0 0.3"/><mass value="8"/><inertia ixx="0.3" ixy="0.01" ixz="0" iyy="0.25" iyz="0.02" izz="0.1"/></inertial>
  </link>
  <link name="head_1_link">
    <inertial><origin xyz="0.01 0 0.05"/><mass value="0.6"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0012" iyz="0" izz="0.0009"/></inertial>
  </link>
  <link name="head_2_link">
    <inertial><origin xyz="0.06 0.01 0.03" rpy="0.1 0.2 0.3"/><mass value="0.9"/><inertia ixx="0.003" ixy="0.0001" ixz="0" iyy="0.002" iyz="0" izz="0.0025"/></inertial>
  </link>
  <link name="arm_1_link">
    <inertial><origin xyz="0.15 0 0"/><mass value="2.0"/><inertia ixx="0.002" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial>
  </link>
  <link name="arm_2_link">
    <inertial><origin xyz="0.12 0 0.01"/><mass value="1.2"/><inertia ixx="0.001" ixy="0" ixz="0.0001" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <link name="finger_link">
    <inertial><origin xyz="0.05 0 0.01"/><mass value="0.4"/><inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0004"/></inertial>
  </link>
  <link name="tool"/>
  <joint name="wheel_left_joint" type="continuous">
    <parent link="base"/><child link="wheel_left_link"/>
    <origin xyz="0 0.2 0.05" rpy="-1.5708 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="wheel_right_joint" type="continuous">
    <parent link="base"/><child link="wheel_right_link"/>
    <origin xyz="0 -0.2 0.05" rpy="-1.5708 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="lift" type="prismatic">
    <parent link="base"/><child link="torso"/>
    <origin xyz="0.05 0 0.4"/><axis xyz="0 0 1"/>
    <limit lower="0" upper="0.35" effort="2000" velocity="0.07"/>
  </joint>
  <joint name="head_1_joint" type="revolute">
    <parent link="torso"/><child link="head_1_link"/>
    <origin xyz="0.18 0 0.6"/><axis xyz="0 0 1"/>
    <limit lower="-1.2" upper="1.2" effort="5" velocity="3"/>
  </joint>
  <joint name="head_2_joint" type="revolute">
    <parent link="head_1_link"/><child link="head_2_link"/>
    <origin xyz="0.02 0 0.1"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="0.8" effort="5" velocity="3"/>
  </joint>
  <joint name="arm_1_joint" type="revolute">
    <parent link="torso"/><child link="arm_1_link"/>
    <origin xyz="0.15 0.1 0.35" rpy="0 0 0.2"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="40" velocity="2"/>
  </joint>
  <joint name="arm_2_joint" type="revolute">
    <parent link="arm_1_link"/><child link="arm_2_link"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 0.6 0.8"/>
    <limit lower="-2" upper="2" effort="20" velocity="2"/>
  </joint>
  <joint name="finger_joint" type="revolute">
    <parent link="arm_2_link"/><child link="finger_link"/>
    <origin xyz="0.2 0 0" rpy="0.3 0 0"/><axis xyz="1 0 1"/>
    <limit lower="-0.5" upper="1.0" effort="5" velocity="3"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="arm_2_link"/><child link="tool"/>
    <origin xyz="0.25 0 0"/>
  </joint>
</robot>
