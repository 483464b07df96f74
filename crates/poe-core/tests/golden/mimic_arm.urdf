<?xml version="1.0"?>
<!-- A small arm with mimic joints, the source of mimic_arm.json (gen_mimic_golden.py):
     j1 revolute, j2 revolute, j3 revolute mimicking j2 ON the chain (×0.5, +0.1 rad), j4
     prismatic, a fixed hand, finger1 prismatic (the tool rides on it) and finger2 prismatic
     mimicking finger1 (×−1.5, +0.01 m): a moving branch off the tool's path. -->
<robot name="mimic_arm">
  <link name="base_link">
    <inertial><origin xyz="0 0 0.05"/><mass value="3.0"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.03"/></inertial>
  </link>
  <link name="link1">
    <inertial><origin xyz="0.01 -0.02 0.12" rpy="0.1 0.2 0.3"/><mass value="2.1"/><inertia ixx="0.031" ixy="0.001" ixz="-0.002" iyy="0.027" iyz="0.0015" izz="0.012"/></inertial>
  </link>
  <link name="link2">
    <inertial><origin xyz="0.15 0.01 -0.01" rpy="-0.2 0.1 0.05"/><mass value="1.7"/><inertia ixx="0.006" ixy="-0.0004" ixz="0.0003" iyy="0.021" iyz="0.0002" izz="0.019"/></inertial>
  </link>
  <link name="link3">
    <inertial><origin xyz="0.11 -0.015 0.02" rpy="0.3 -0.1 0.2"/><mass value="1.2"/><inertia ixx="0.004" ixy="0.0002" ixz="-0.0001" iyy="0.011" iyz="0.0003" izz="0.010"/></inertial>
  </link>
  <link name="link4">
    <inertial><origin xyz="0.02 0.01 0.04"/><mass value="0.6"/><inertia ixx="0.0012" ixy="0" ixz="0.0001" iyy="0.0011" iyz="0" izz="0.0006"/></inertial>
  </link>
  <link name="hand">
    <inertial><origin xyz="0 0 0.03" rpy="0 0 0.4"/><mass value="0.5"/><inertia ixx="0.0009" ixy="0.00005" ixz="0" iyy="0.0007" iyz="0" izz="0.0005"/></inertial>
  </link>
  <link name="finger1">
    <inertial><origin xyz="0 0.01 0.02"/><mass value="0.05"/><inertia ixx="0.00002" ixy="0" ixz="0" iyy="0.000018" iyz="0.000001" izz="0.000009"/></inertial>
  </link>
  <link name="finger2">
    <inertial><origin xyz="0.003 -0.01 0.022" rpy="0 0 0.7"/><mass value="0.07"/><inertia ixx="0.000025" ixy="0" ixz="0.000002" iyy="0.00002" iyz="0" izz="0.00001"/></inertial>
  </link>
  <link name="tool"/>
  <joint name="j1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="80" velocity="2.0"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0.02 0 0.2" rpy="0.3 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.8" upper="1.8" effort="80" velocity="2.0"/>
  </joint>
  <joint name="j3" type="revolute">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0.3 0.01 0" rpy="0 0.2 -0.1"/><axis xyz="0 0.6 0.8"/>
    <limit lower="-2.5" upper="2.5" effort="40" velocity="2.5"/>
    <mimic joint="j2" multiplier="0.5" offset="0.1"/>
  </joint>
  <joint name="j4" type="prismatic">
    <parent link="link3"/><child link="link4"/>
    <origin xyz="0.25 0 0.02" rpy="0 1.5707963267948966 0"/><axis xyz="0 0 1"/>
    <limit lower="-0.1" upper="0.1" effort="100" velocity="0.3"/>
  </joint>
  <joint name="hand_joint" type="fixed">
    <parent link="link4"/><child link="hand"/>
    <origin xyz="0 0 0.05" rpy="0 0 -0.785398"/>
  </joint>
  <joint name="finger1_joint" type="prismatic">
    <parent link="hand"/><child link="finger1"/>
    <origin xyz="0 0 0.06"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.2"/>
  </joint>
  <joint name="finger2_joint" type="prismatic">
    <parent link="hand"/><child link="finger2"/>
    <origin xyz="0 0 0.06" rpy="0 0 0.1"/><axis xyz="0 -1 0"/>
    <limit lower="-0.05" upper="0.05" effort="20" velocity="0.2"/>
    <mimic joint="finger1_joint" multiplier="-1.5" offset="0.01"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="finger1"/><child link="tool"/>
    <origin xyz="0.005 0.01 0.045" rpy="0.1 -0.2 0.3"/>
  </joint>
</robot>
