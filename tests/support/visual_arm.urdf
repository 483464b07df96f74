<?xml version="1.0"?>
<!-- A three-joint arm with its own <visual> and <collision> elements (primitives, colours by
     name and inline, and a mesh visual by package URI) for the plan-file drawing tests (#19). -->
<robot name="visual_arm">
  <material name="steel"><color rgba="0.6 0.62 0.65 1"/></material>
  <link name="base_link">
    <visual><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.08" length="0.1"/></geometry><material name="steel"/></visual>
    <collision><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.08" length="0.1"/></geometry></collision>
  </link>
  <link name="shoulder">
    <inertial><origin xyz="0 0 0.1"/><mass value="2"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/></inertial>
    <visual><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.05" length="0.2"/></geometry><material name="orange"><color rgba="0.95 0.5 0.1 1"/></material></visual>
    <collision><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.05" length="0.2"/></geometry></collision>
  </link>
  <link name="upper_arm">
    <inertial><origin xyz="0.15 0 0"/><mass value="1.5"/><inertia ixx="0.005" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial>
    <visual><origin xyz="0.15 0 0"/><geometry><box size="0.3 0.06 0.06"/></geometry><material name="steel"/></visual>
    <collision><origin xyz="0.15 0 0"/><geometry><box size="0.3 0.06 0.06"/></geometry></collision>
  </link>
  <link name="forearm">
    <inertial><origin xyz="0.12 0 0"/><mass value="1"/><inertia ixx="0.003" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/><geometry><mesh filename="package://visual_arm/meshes/forearm.stl" scale="0.001 0.001 0.001"/></geometry></visual>
    <collision><origin xyz="0.12 0 0" rpy="0 1.5707963267948966 0"/><geometry><capsule radius="0.03" length="0.2"/></geometry></collision>
    <collision><origin xyz="0.25 0 0"/><geometry><sphere radius="0.035"/></geometry></collision>
  </link>
  <link name="tool"/>
  <joint name="j1" type="revolute">
    <origin xyz="0 0 0.1"/><parent link="base_link"/><child link="shoulder"/><axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="40" velocity="2"/>
  </joint>
  <joint name="j2" type="revolute">
    <origin xyz="0 0 0.2"/><parent link="shoulder"/><child link="upper_arm"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="40" velocity="2"/>
  </joint>
  <joint name="j3" type="revolute">
    <origin xyz="0.3 0 0"/><parent link="upper_arm"/><child link="forearm"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="20" velocity="3"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <origin xyz="0.28 0 0"/><parent link="forearm"/><child link="tool"/>
  </joint>
</robot>
