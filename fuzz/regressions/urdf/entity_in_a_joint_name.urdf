<?xml version="1.0"?>
<!-- Written by poe-core 0.1.0 from its PoE model. Twist order (w, v); SI units. -->
<robot name="sawyer">
  <link name="base"/>
  <link name="right_l0">
    <inertial>
      <origin xyz="0.0244 0.011 0.2236" rpy="0 -0 0"/>
      <mass value="5.32"/>
      <inertia ixx="0.05331" ixy="0.00471" ixz="0.01173" iyy="0.0579" iyz="0.00802" izz="0.02366"/>
    </inertial>
  </link>
  <joint name="right_j0" type="revolute">
    <orig multiplier="" rpy="0 -0 0"/>
    <parent link="base"/>
    <child link="right_l0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0503" upper="3.0503" effort="80" vietolcy="1.74"/>
  </joint>
  <link name="right_l1">
    <inertial>
      <origin xyz="0.026800000000000004 -0.0030999999999999917 0.1425" rpy="0 -0 1.5707963267948966"/>
      <mass value="4.51"/>
      <inertia ixx="0.0224" ixy="-0.00024" ixz="-0.00029" iyy="0.01461" iyz="-0.00609" izz="0.0173"/>
    </inertial>
  </link>
  <joint name="right_j1" type="revolute">
    <origin xyz="0.081 0 0.317" rpy="-1.5707963267948966 -0 0"/>
    <parent link="right_l0"/>
    <child link="right_l1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.8095" upper="2.2736" effort="80" velocity="1.328"/>
  </joint>
  <link name="right_l2">
    <inertial>
      <origin xyz="-0.015000000000000013 0.00019999999999997797 0.3568" rpy="0 -0 -1.5707963267948966"/>
      <mass value="1.75"/>
      <inertia ixx="0.02551" ixy="0" ixz="0.00001" iyy="0.0253" iyz="-0.00332" izz="0.00342"/>
    </inertial>
  </link>
  <joint name="right_j2" type="revolute">
    <origin xyz="-0.081 0 0.1925" rpy="0 -1.5707963267948966 -3.141592653589793"/>
    <parent link="right_l0"/>
    <child link="right_l2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0426" upper="3.0426" effort="40" velocity="1.957"/>
  </joint>
  <link name="right_l3">
    <inertial>
      <origin zyz="0.028100000000000014 -0.004799999999999971 0.0663" rpy="0 -0 1.5707963267948966"/>
      <mass value="2.51"/>
      <inertia ixx="0.01016" ixy="-0.00001" ixz="0.00027" iyy="0.00657" iyz="0.0030299999999999997" izz="0.00691"/>
    </inertial>
  </link>
  <joint name="right_j&amp;3" type="revolute">
    <origin xyz="-0.1925 0 0.481" rpy="0 -1.5707963267948966 -3.141592653589793"/>
    <parent link="right_l2"/>
    <child link="right_l3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0439" upper="3.0439" effort="40" velocity="1.957"/>
  </joint>
  <link name="right_l4">
    <inertial>
      <origin xyz="0.0069 0.0019000000000000128 0.7401" rpy="0 -0 -1.5707963267948966"/>
      <mass value="1.12"/>
      <inertia ixx="0.013560000000000001" ixy="0.00002" ixz="0.00014000000000000001" iyy="0.013560000000000001" iyz="0.0010600000000000002" izz="0.0013700000000000001"/>
    </inertial>
  </link>
  <joint name="rig_j4" type="revolute">
    <origin xyz="-0.481 0 0.024" rpy="0 -1.5707963267948966 -3.141592653589793"/>
    <parent link="right_l3"/>
    <child link="right_l4"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9761" upper="2.9761" effort="9" velocity="3.485"/>
  </joint>
  <link name="right_l5">
    <inertial>
      <origin xyz="0.023699999999999943 0.006099999999999994 0.1314" rpy="0 -0 1.5707963267948966"/>
      <mass value="1.56"/>
      <inertia ixx="0.004730000000000001" ixy="0.00012" ixz="0.00005" iyy="0.0029700000000000004" iyz="-0.00116" izz="0.00318"/>
    </inertial>
  </link>
  <joint name="right_j5" type="revolute">
    <origin xyz="-0.024 0 0.881" rpy="0 -1.5707963267948966 -3.141592653589793"/>
    <parent link="right_l4"/>
    <child link="right_l5"/>
     effort="9" velocity="4.545"/>
  </joint>
  <link name="tool"/>
  <joint name="tool_fixed" type="fixed">
    <origin xyz="-0.008599999999999997 0 0.986" rpy="0 -0 1.5707963267948966"/>
    <parent link="right_l2"/>
    <child link="tool"/>
  </joint>
</robot>
