<?xml version="1.0"?>
<!-- The kinematics of alternating_snake_16.urdf, each module three bodies on fixed joints: flange (0.012 m), shell (0.036 m, its frame at the module's middle, rolled 45 deg), flange (0.012 m). Tool at x = 1.02 m at q = 0. -->
<robot name="welded_snake_16" xmlns:drake="http://drake.mit.edu">
  <material name="orange"><color rgba="0.93 0.55 0.13 1"/></material>
  <material name="blue"><color rgba="0.18 0.29 0.45 1"/></material>
  <link name="base">
    <inertial>
      <origin xyz="0.03 0 0" rpy="0 0 0"/>
      <mass value="0.0753982"/>
      <inertia ixx="1.50796e-05" ixy="0" ixz="0" iyy="3.01593e-05" iyz="0" izz="3.01593e-05"/>
    </inertial>
    <visual>
      <origin xyz="0.03 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.06"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.03 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.06"/></geometry>
    </collision>
  </link>
  <link name="module_0_flange_in">
    <inertial>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <mass value="0.0150796"/>
      <inertia ixx="3.01593e-06" ixy="0" ixz="0" iyy="1.68892e-06" iyz="0" izz="1.68892e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="joint_0" type="revolute">
    <parent link="base"/>
    <child link="module_0_flange_in"/>
    <origin xyz="0.06 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0471975511965976" upper="1.0471975511965976" effort="5" velocity="3"/>
  </joint>
  <transmission name="joint_0_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_0">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="joint_0_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <link name="module_0_shell">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0452389"/>
      <inertia ixx="9.04779e-06" ixy="0" ixz="0" iyy="9.4097e-06" iyz="0" izz="9.4097e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.036"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.036"/></geometry>
    </collision>
  </link>
  <joint name="module_0_shell_mount" type="fixed">
    <parent link="module_0_flange_in"/>
    <child link="module_0_shell"/>
    <origin xyz="0.03 0 0" rpy="0.7853981633974483 0 0"/>
  </joint>
  <link name="module_0_flange_out">
    <inertial>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <mass value="0.0150796"/>
      <inertia ixx="3.01593e-06" ixy="0" ixz="0" iyy="1.68892e-06" iyz="0" izz="1.68892e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="module_0_flange_mount" type="fixed">
    <parent link="module_0_shell"/>
    <child link="module_0_flange_out"/>
    <origin xyz="0.018 0 0" rpy="-0.7853981633974483 0 0"/>
  </joint>
  <link name="module_1_flange_in">
    <inertial>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <mass value="0.0150796"/>
      <inertia ixx="3.01593e-06" ixy="0" ixz="0" iyy="1.68892e-06" iyz="0" izz="1.68892e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="joint_1" type="revolute">
    <parent link="module_0_flange_out"/>
    <child link="module_1_flange_in"/>
    <origin xyz="0.012 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0471975511965976" upper="1.0471975511965976" effort="5" velocity="3"/>
  </joint>
  <transmission name="joint_1_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_1">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="joint_1_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <link name="module_1_shell">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0452389"/>
      <inertia ixx="9.04779e-06" ixy="0" ixz="0" iyy="9.4097e-06" iyz="0" izz="9.4097e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.036"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.036"/></geometry>
    </collision>
  </link>
  <joint name="module_1_shell_mount" type="fixed">
    <parent link="module_1_flange_in"/>
    <child link="module_1_shell"/>
    <origin xyz="0.03 0 0" rpy="0.7853981633974483 0 0"/>
  </joint>
  <link name="module_1_flange_out">
    <inertial>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <mass value="0.0150796"/>
      <inertia ixx="3.01593e-06" ixy="0" ixz="0" iyy="1.68892e-06" iyz="0" izz="1.68892e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="module_1_flange_mount" type="fixed">
    <parent link="module_1_shell"/>
    <child link="module_1_flange_out"/>
    <origin xyz="0.018 0 0" rpy="-0.7853981633974483 0 0"/>
  </joint>
  <link name="module_2_flange_in">
    <inertial>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <mass value="0.0150796"/>
      <inertia ixx="3.01593e-06" ixy="0" ixz="0" iyy="1.68892e-06" iyz="0" izz="1.68892e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="joint_2" type="revolute">
    <parent link="module_1_flange_out"/>
    <child link="module_2_flange_in"/>
    <origin xyz="0.012 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0471975511965976" upper="1.0471975511965976" effort="5" velocity="3"/>
  </joint>
  <transmission name="joint_2_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_2">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="joint_2_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <link name="module_2_shell">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0452389"/>
      <inertia ixx="9.04779e-06" ixy="0" ixz="0" iyy="9.4097e-06" iyz="0" izz="9.4097e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.036"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.036"/></geometry>
    </collision>
  </link>
  <joint name="module_2_shell_mount" type="fixed">
    <parent link="module_2_flange_in"/>
    <child link="module_2_shell"/>
    <origin xyz="0.03 0 0" rpy="0.7853981633974483 0 0"/>
  </joint>
  <link name="module_2_flange_out">
    <inertial>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <mass value="0.0150796"/>
      <inertia ixx="3.01593e-06" ixy="0" ixz="0" iyy="1.68892e-06" iyz="0" izz="1.68892e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="module_2_flange_mount" type="fixed">
    <parent link="module_2_shell"/>
    <child link="module_2_flange_out"/>
    <origin xyz="0.018 0 0" rpy="-0.7853981633974483 0 0"/>
  </joint>
  <link name="module_3_flange_in">
    <inertial>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <mass value="0.0150796"/>
      <inertia ixx="3.01593e-06" ixy="0" ixz="0" iyy="1.68892e-06" iyz="0" izz="1.68892e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="joint_3" type="revolute">
    <parent link="module_2_flange_out"/>
    <child link="module_3_flange_in"/>
    <origin xyz="0.012 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0471975511965976" upper="1.0471975511965976" effort="5" velocity="3"/>
  </joint>
  <transmission name="joint_3_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_3">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="joint_3_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <link name="module_3_shell">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0452389"/>
      <inertia ixx="9.04779e-06" ixy="0" ixz="0" iyy="9.4097e-06" iyz="0" izz="9.4097e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.036"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.036"/></geometry>
    </collision>
  </link>
  <joint name="module_3_shell_mount" type="fixed">
    <parent link="module_3_flange_in"/>
    <child link="module_3_shell"/>
    <origin xyz="0.03 0 0" rpy="0.7853981633974483 0 0"/>
  </joint>
  <link name="module_3_flange_out">
    <inertial>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <mass value="0.0150796"/>
      <inertia ixx="3.01593e-06" ixy="0" ixz="0" iyy="1.68892e-06" iyz="0" izz="1.68892e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="module_3_flange_mount" type="fixed">
    <parent link="module_3_shell"/>
    <child link="module_3_flange_out"/>
    <origin xyz="0.018 0 0" rpy="-0.7853981633974483 0 0"/>
  </joint>
  <link name="module_4_flange_in">
    <inertial>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <mass value="0.0150796"/>
      <inertia ixx="3.01593e-06" ixy="0" ixz="0" iyy="1.68892e-06" iyz="0" izz="1.68892e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="joint_4" type="revolute">
    <parent link="module_3_flange_out"/>
    <child link="module_4_flange_in"/>
    <origin xyz="0.012 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0471975511965976" upper="1.0471975511965976" effort="5" velocity="3"/>
  </joint>
  <transmission name="joint_4_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_4">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="joint_4_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <link name="module_4_shell">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0452389"/>
      <inertia ixx="9.04779e-06" ixy="0" ixz="0" iyy="9.4097e-06" iyz="0" izz="9.4097e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.036"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.036"/></geometry>
    </collision>
  </link>
  <joint name="module_4_shell_mount" type="fixed">
    <parent link="module_4_flange_in"/>
    <child link="module_4_shell"/>
    <origin xyz="0.03 0 0" rpy="0.7853981633974483 0 0"/>
  </joint>
  <link name="module_4_flange_out">
    <inertial>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <mass value="0.0150796"/>
      <inertia ixx="3.01593e-06" ixy="0" ixz="0" iyy="1.68892e-06" iyz="0" izz="1.68892e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="module_4_flange_mount" type="fixed">
    <parent link="module_4_shell"/>
    <child link="module_4_flange_out"/>
    <origin xyz="0.018 0 0" rpy="-0.7853981633974483 0 0"/>
  </joint>
  <link name="module_5_flange_in">
    <inertial>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <mass value="0.0150796"/>
      <inertia ixx="3.01593e-06" ixy="0" ixz="0" iyy="1.68892e-06" iyz="0" izz="1.68892e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="joint_5" type="revolute">
    <parent link="module_4_flange_out"/>
    <child link="module_5_flange_in"/>
    <origin xyz="0.012 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0471975511965976" upper="1.0471975511965976" effort="5" velocity="3"/>
  </joint>
  <transmission name="joint_5_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_5">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="joint_5_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <link name="module_5_shell">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0452389"/>
      <inertia ixx="9.04779e-06" ixy="0" ixz="0" iyy="9.4097e-06" iyz="0" izz="9.4097e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.036"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.036"/></geometry>
    </collision>
  </link>
  <joint name="module_5_shell_mount" type="fixed">
    <parent link="module_5_flange_in"/>
    <child link="module_5_shell"/>
    <origin xyz="0.03 0 0" rpy="0.7853981633974483 0 0"/>
  </joint>
  <link name="module_5_flange_out">
    <inertial>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <mass value="0.0150796"/>
      <inertia ixx="3.01593e-06" ixy="0" ixz="0" iyy="1.68892e-06" iyz="0" izz="1.68892e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="module_5_flange_mount" type="fixed">
    <parent link="module_5_shell"/>
    <child link="module_5_flange_out"/>
    <origin xyz="0.018 0 0" rpy="-0.7853981633974483 0 0"/>
  </joint>
  <link name="module_6_flange_in">
    <inertial>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <mass value="0.0150796"/>
      <inertia ixx="3.01593e-06" ixy="0" ixz="0" iyy="1.68892e-06" iyz="0" izz="1.68892e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="joint_6" type="revolute">
    <parent link="module_5_flange_out"/>
    <child link="module_6_flange_in"/>
    <origin xyz="0.012 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0471975511965976" upper="1.0471975511965976" effort="5" velocity="3"/>
  </joint>
  <transmission name="joint_6_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_6">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="joint_6_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <link name="module_6_shell">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0452389"/>
      <inertia ixx="9.04779e-06" ixy="0" ixz="0" iyy="9.4097e-06" iyz="0" izz="9.4097e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.036"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.036"/></geometry>
    </collision>
  </link>
  <joint name="module_6_shell_mount" type="fixed">
    <parent link="module_6_flange_in"/>
    <child link="module_6_shell"/>
    <origin xyz="0.03 0 0" rpy="0.7853981633974483 0 0"/>
  </joint>
  <link name="module_6_flange_out">
    <inertial>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <mass value="0.0150796"/>
      <inertia ixx="3.01593e-06" ixy="0" ixz="0" iyy="1.68892e-06" iyz="0" izz="1.68892e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="module_6_flange_mount" type="fixed">
    <parent link="module_6_shell"/>
    <child link="module_6_flange_out"/>
    <origin xyz="0.018 0 0" rpy="-0.7853981633974483 0 0"/>
  </joint>
  <link name="module_7_flange_in">
    <inertial>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <mass value="0.0150796"/>
      <inertia ixx="3.01593e-06" ixy="0" ixz="0" iyy="1.68892e-06" iyz="0" izz="1.68892e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="joint_7" type="revolute">
    <parent link="module_6_flange_out"/>
    <child link="module_7_flange_in"/>
    <origin xyz="0.012 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0471975511965976" upper="1.0471975511965976" effort="5" velocity="3"/>
  </joint>
  <transmission name="joint_7_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_7">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="joint_7_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <link name="module_7_shell">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0452389"/>
      <inertia ixx="9.04779e-06" ixy="0" ixz="0" iyy="9.4097e-06" iyz="0" izz="9.4097e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.036"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.036"/></geometry>
    </collision>
  </link>
  <joint name="module_7_shell_mount" type="fixed">
    <parent link="module_7_flange_in"/>
    <child link="module_7_shell"/>
    <origin xyz="0.03 0 0" rpy="0.7853981633974483 0 0"/>
  </joint>
  <link name="module_7_flange_out">
    <inertial>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <mass value="0.0150796"/>
      <inertia ixx="3.01593e-06" ixy="0" ixz="0" iyy="1.68892e-06" iyz="0" izz="1.68892e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="module_7_flange_mount" type="fixed">
    <parent link="module_7_shell"/>
    <child link="module_7_flange_out"/>
    <origin xyz="0.018 0 0" rpy="-0.7853981633974483 0 0"/>
  </joint>
  <link name="module_8_flange_in">
    <inertial>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <mass value="0.0150796"/>
      <inertia ixx="3.01593e-06" ixy="0" ixz="0" iyy="1.68892e-06" iyz="0" izz="1.68892e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="joint_8" type="revolute">
    <parent link="module_7_flange_out"/>
    <child link="module_8_flange_in"/>
    <origin xyz="0.012 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0471975511965976" upper="1.0471975511965976" effort="5" velocity="3"/>
  </joint>
  <transmission name="joint_8_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_8">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="joint_8_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <link name="module_8_shell">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0452389"/>
      <inertia ixx="9.04779e-06" ixy="0" ixz="0" iyy="9.4097e-06" iyz="0" izz="9.4097e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.036"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.036"/></geometry>
    </collision>
  </link>
  <joint name="module_8_shell_mount" type="fixed">
    <parent link="module_8_flange_in"/>
    <child link="module_8_shell"/>
    <origin xyz="0.03 0 0" rpy="0.7853981633974483 0 0"/>
  </joint>
  <link name="module_8_flange_out">
    <inertial>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <mass value="0.0150796"/>
      <inertia ixx="3.01593e-06" ixy="0" ixz="0" iyy="1.68892e-06" iyz="0" izz="1.68892e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="module_8_flange_mount" type="fixed">
    <parent link="module_8_shell"/>
    <child link="module_8_flange_out"/>
    <origin xyz="0.018 0 0" rpy="-0.7853981633974483 0 0"/>
  </joint>
  <link name="module_9_flange_in">
    <inertial>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <mass value="0.0150796"/>
      <inertia ixx="3.01593e-06" ixy="0" ixz="0" iyy="1.68892e-06" iyz="0" izz="1.68892e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="joint_9" type="revolute">
    <parent link="module_8_flange_out"/>
    <child link="module_9_flange_in"/>
    <origin xyz="0.012 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0471975511965976" upper="1.0471975511965976" effort="5" velocity="3"/>
  </joint>
  <transmission name="joint_9_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_9">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="joint_9_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <link name="module_9_shell">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0452389"/>
      <inertia ixx="9.04779e-06" ixy="0" ixz="0" iyy="9.4097e-06" iyz="0" izz="9.4097e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.036"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.036"/></geometry>
    </collision>
  </link>
  <joint name="module_9_shell_mount" type="fixed">
    <parent link="module_9_flange_in"/>
    <child link="module_9_shell"/>
    <origin xyz="0.03 0 0" rpy="0.7853981633974483 0 0"/>
  </joint>
  <link name="module_9_flange_out">
    <inertial>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <mass value="0.0150796"/>
      <inertia ixx="3.01593e-06" ixy="0" ixz="0" iyy="1.68892e-06" iyz="0" izz="1.68892e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="module_9_flange_mount" type="fixed">
    <parent link="module_9_shell"/>
    <child link="module_9_flange_out"/>
    <origin xyz="0.018 0 0" rpy="-0.7853981633974483 0 0"/>
  </joint>
  <link name="module_10_flange_in">
    <inertial>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <mass value="0.0150796"/>
      <inertia ixx="3.01593e-06" ixy="0" ixz="0" iyy="1.68892e-06" iyz="0" izz="1.68892e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="joint_10" type="revolute">
    <parent link="module_9_flange_out"/>
    <child link="module_10_flange_in"/>
    <origin xyz="0.012 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0471975511965976" upper="1.0471975511965976" effort="5" velocity="3"/>
  </joint>
  <transmission name="joint_10_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_10">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="joint_10_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <link name="module_10_shell">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0452389"/>
      <inertia ixx="9.04779e-06" ixy="0" ixz="0" iyy="9.4097e-06" iyz="0" izz="9.4097e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.036"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.036"/></geometry>
    </collision>
  </link>
  <joint name="module_10_shell_mount" type="fixed">
    <parent link="module_10_flange_in"/>
    <child link="module_10_shell"/>
    <origin xyz="0.03 0 0" rpy="0.7853981633974483 0 0"/>
  </joint>
  <link name="module_10_flange_out">
    <inertial>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <mass value="0.0150796"/>
      <inertia ixx="3.01593e-06" ixy="0" ixz="0" iyy="1.68892e-06" iyz="0" izz="1.68892e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="module_10_flange_mount" type="fixed">
    <parent link="module_10_shell"/>
    <child link="module_10_flange_out"/>
    <origin xyz="0.018 0 0" rpy="-0.7853981633974483 0 0"/>
  </joint>
  <link name="module_11_flange_in">
    <inertial>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <mass value="0.0150796"/>
      <inertia ixx="3.01593e-06" ixy="0" ixz="0" iyy="1.68892e-06" iyz="0" izz="1.68892e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="joint_11" type="revolute">
    <parent link="module_10_flange_out"/>
    <child link="module_11_flange_in"/>
    <origin xyz="0.012 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0471975511965976" upper="1.0471975511965976" effort="5" velocity="3"/>
  </joint>
  <transmission name="joint_11_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_11">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="joint_11_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <link name="module_11_shell">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0452389"/>
      <inertia ixx="9.04779e-06" ixy="0" ixz="0" iyy="9.4097e-06" iyz="0" izz="9.4097e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.036"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.036"/></geometry>
    </collision>
  </link>
  <joint name="module_11_shell_mount" type="fixed">
    <parent link="module_11_flange_in"/>
    <child link="module_11_shell"/>
    <origin xyz="0.03 0 0" rpy="0.7853981633974483 0 0"/>
  </joint>
  <link name="module_11_flange_out">
    <inertial>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <mass value="0.0150796"/>
      <inertia ixx="3.01593e-06" ixy="0" ixz="0" iyy="1.68892e-06" iyz="0" izz="1.68892e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="module_11_flange_mount" type="fixed">
    <parent link="module_11_shell"/>
    <child link="module_11_flange_out"/>
    <origin xyz="0.018 0 0" rpy="-0.7853981633974483 0 0"/>
  </joint>
  <link name="module_12_flange_in">
    <inertial>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <mass value="0.0150796"/>
      <inertia ixx="3.01593e-06" ixy="0" ixz="0" iyy="1.68892e-06" iyz="0" izz="1.68892e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="joint_12" type="revolute">
    <parent link="module_11_flange_out"/>
    <child link="module_12_flange_in"/>
    <origin xyz="0.012 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0471975511965976" upper="1.0471975511965976" effort="5" velocity="3"/>
  </joint>
  <transmission name="joint_12_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_12">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="joint_12_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <link name="module_12_shell">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0452389"/>
      <inertia ixx="9.04779e-06" ixy="0" ixz="0" iyy="9.4097e-06" iyz="0" izz="9.4097e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.036"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.036"/></geometry>
    </collision>
  </link>
  <joint name="module_12_shell_mount" type="fixed">
    <parent link="module_12_flange_in"/>
    <child link="module_12_shell"/>
    <origin xyz="0.03 0 0" rpy="0.7853981633974483 0 0"/>
  </joint>
  <link name="module_12_flange_out">
    <inertial>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <mass value="0.0150796"/>
      <inertia ixx="3.01593e-06" ixy="0" ixz="0" iyy="1.68892e-06" iyz="0" izz="1.68892e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="module_12_flange_mount" type="fixed">
    <parent link="module_12_shell"/>
    <child link="module_12_flange_out"/>
    <origin xyz="0.018 0 0" rpy="-0.7853981633974483 0 0"/>
  </joint>
  <link name="module_13_flange_in">
    <inertial>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <mass value="0.0150796"/>
      <inertia ixx="3.01593e-06" ixy="0" ixz="0" iyy="1.68892e-06" iyz="0" izz="1.68892e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="joint_13" type="revolute">
    <parent link="module_12_flange_out"/>
    <child link="module_13_flange_in"/>
    <origin xyz="0.012 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0471975511965976" upper="1.0471975511965976" effort="5" velocity="3"/>
  </joint>
  <transmission name="joint_13_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_13">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="joint_13_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <link name="module_13_shell">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0452389"/>
      <inertia ixx="9.04779e-06" ixy="0" ixz="0" iyy="9.4097e-06" iyz="0" izz="9.4097e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.036"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.036"/></geometry>
    </collision>
  </link>
  <joint name="module_13_shell_mount" type="fixed">
    <parent link="module_13_flange_in"/>
    <child link="module_13_shell"/>
    <origin xyz="0.03 0 0" rpy="0.7853981633974483 0 0"/>
  </joint>
  <link name="module_13_flange_out">
    <inertial>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <mass value="0.0150796"/>
      <inertia ixx="3.01593e-06" ixy="0" ixz="0" iyy="1.68892e-06" iyz="0" izz="1.68892e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="module_13_flange_mount" type="fixed">
    <parent link="module_13_shell"/>
    <child link="module_13_flange_out"/>
    <origin xyz="0.018 0 0" rpy="-0.7853981633974483 0 0"/>
  </joint>
  <link name="module_14_flange_in">
    <inertial>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <mass value="0.0150796"/>
      <inertia ixx="3.01593e-06" ixy="0" ixz="0" iyy="1.68892e-06" iyz="0" izz="1.68892e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="joint_14" type="revolute">
    <parent link="module_13_flange_out"/>
    <child link="module_14_flange_in"/>
    <origin xyz="0.012 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0471975511965976" upper="1.0471975511965976" effort="5" velocity="3"/>
  </joint>
  <transmission name="joint_14_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_14">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="joint_14_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <link name="module_14_shell">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0452389"/>
      <inertia ixx="9.04779e-06" ixy="0" ixz="0" iyy="9.4097e-06" iyz="0" izz="9.4097e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.036"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.036"/></geometry>
    </collision>
  </link>
  <joint name="module_14_shell_mount" type="fixed">
    <parent link="module_14_flange_in"/>
    <child link="module_14_shell"/>
    <origin xyz="0.03 0 0" rpy="0.7853981633974483 0 0"/>
  </joint>
  <link name="module_14_flange_out">
    <inertial>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <mass value="0.0150796"/>
      <inertia ixx="3.01593e-06" ixy="0" ixz="0" iyy="1.68892e-06" iyz="0" izz="1.68892e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="module_14_flange_mount" type="fixed">
    <parent link="module_14_shell"/>
    <child link="module_14_flange_out"/>
    <origin xyz="0.018 0 0" rpy="-0.7853981633974483 0 0"/>
  </joint>
  <link name="module_15_flange_in">
    <inertial>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <mass value="0.0150796"/>
      <inertia ixx="3.01593e-06" ixy="0" ixz="0" iyy="1.68892e-06" iyz="0" izz="1.68892e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="joint_15" type="revolute">
    <parent link="module_14_flange_out"/>
    <child link="module_15_flange_in"/>
    <origin xyz="0.012 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.0471975511965976" upper="1.0471975511965976" effort="5" velocity="3"/>
  </joint>
  <transmission name="joint_15_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="joint_15">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="joint_15_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <link name="module_15_shell">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0452389"/>
      <inertia ixx="9.04779e-06" ixy="0" ixz="0" iyy="9.4097e-06" iyz="0" izz="9.4097e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.036"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.036"/></geometry>
    </collision>
  </link>
  <joint name="module_15_shell_mount" type="fixed">
    <parent link="module_15_flange_in"/>
    <child link="module_15_shell"/>
    <origin xyz="0.03 0 0" rpy="0.7853981633974483 0 0"/>
  </joint>
  <link name="module_15_flange_out">
    <inertial>
      <origin xyz="0.006 0 0" rpy="0 0 0"/>
      <mass value="0.0150796"/>
      <inertia ixx="3.01593e-06" ixy="0" ixz="0" iyy="1.68892e-06" iyz="0" izz="1.68892e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.006 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="module_15_flange_mount" type="fixed">
    <parent link="module_15_shell"/>
    <child link="module_15_flange_out"/>
    <origin xyz="0.018 0 0" rpy="-0.7853981633974483 0 0"/>
  </joint>
  <link name="tool">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.005"/>
      <inertia ixx="2e-07" ixy="0" ixz="0" iyy="2e-07" iyz="0" izz="2e-07"/>
    </inertial>
  </link>
  <joint name="tool_mount" type="fixed">
    <parent link="module_15_flange_out"/>
    <child link="tool"/>
    <origin xyz="0.012 0 0" rpy="0 0 0"/>
  </joint>
  <drake:collision_filter_group name="snake_self">
    <drake:member link="base"/>
    <drake:member link="module_0_flange_in"/>
    <drake:member link="module_0_shell"/>
    <drake:member link="module_0_flange_out"/>
    <drake:member link="module_1_flange_in"/>
    <drake:member link="module_1_shell"/>
    <drake:member link="module_1_flange_out"/>
    <drake:member link="module_2_flange_in"/>
    <drake:member link="module_2_shell"/>
    <drake:member link="module_2_flange_out"/>
    <drake:member link="module_3_flange_in"/>
    <drake:member link="module_3_shell"/>
    <drake:member link="module_3_flange_out"/>
    <drake:member link="module_4_flange_in"/>
    <drake:member link="module_4_shell"/>
    <drake:member link="module_4_flange_out"/>
    <drake:member link="module_5_flange_in"/>
    <drake:member link="module_5_shell"/>
    <drake:member link="module_5_flange_out"/>
    <drake:member link="module_6_flange_in"/>
    <drake:member link="module_6_shell"/>
    <drake:member link="module_6_flange_out"/>
    <drake:member link="module_7_flange_in"/>
    <drake:member link="module_7_shell"/>
    <drake:member link="module_7_flange_out"/>
    <drake:member link="module_8_flange_in"/>
    <drake:member link="module_8_shell"/>
    <drake:member link="module_8_flange_out"/>
    <drake:member link="module_9_flange_in"/>
    <drake:member link="module_9_shell"/>
    <drake:member link="module_9_flange_out"/>
    <drake:member link="module_10_flange_in"/>
    <drake:member link="module_10_shell"/>
    <drake:member link="module_10_flange_out"/>
    <drake:member link="module_11_flange_in"/>
    <drake:member link="module_11_shell"/>
    <drake:member link="module_11_flange_out"/>
    <drake:member link="module_12_flange_in"/>
    <drake:member link="module_12_shell"/>
    <drake:member link="module_12_flange_out"/>
    <drake:member link="module_13_flange_in"/>
    <drake:member link="module_13_shell"/>
    <drake:member link="module_13_flange_out"/>
    <drake:member link="module_14_flange_in"/>
    <drake:member link="module_14_shell"/>
    <drake:member link="module_14_flange_out"/>
    <drake:member link="module_15_flange_in"/>
    <drake:member link="module_15_shell"/>
    <drake:member link="module_15_flange_out"/>
    <drake:ignored_collision_filter_group name="snake_self"/>
  </drake:collision_filter_group>
</robot>
