<?xml version="1.0"?>
<robot name="grasp_explorer_scara">
  <material name="base"><color rgba="0.3 0.32 0.36 1"/></material>
  <material name="link"><color rgba="0.86 0.87 0.89 1"/></material>
  <material name="accent"><color rgba="0.91 0.35 0.05 1"/></material>
  <material name="steel"><color rgba="0.62 0.64 0.68 1"/></material>
  <material name="dark"><color rgba="0.15 0.15 0.17 1"/></material>
  <material name="finger1"><color rgba="0.86 0.2 0.2 1"/></material>
  <material name="finger2"><color rgba="0.16 0.35 0.86 1"/></material>
  <link name="base_link">
    <visual>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <geometry><cylinder radius="0.13" length="0.03"/></geometry>
      <material name="base"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.18" rpy="0 0 0"/>
      <geometry><cylinder radius="0.085" length="0.3"/></geometry>
      <material name="base"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.3175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.095" length="0.025"/></geometry>
      <material name="accent"/>
    </visual>
  </link>
  <link name="link1">
    <visual>
      <origin xyz="0.2125 0 0.02" rpy="0 0 0"/>
      <geometry><box size="0.425 0.11 0.04"/></geometry>
      <material name="link"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.04"/></geometry>
      <material name="link"/>
    </visual>
    <visual>
      <origin xyz="0.425 0 0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.04"/></geometry>
      <material name="link"/>
    </visual>
  </link>
  <link name="link2">
    <visual>
      <origin xyz="0.1875 0 0.02" rpy="0 0 0"/>
      <geometry><box size="0.375 0.09 0.04"/></geometry>
      <material name="link"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.04"/></geometry>
      <material name="link"/>
    </visual>
    <visual>
      <origin xyz="0.375 0 0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.04"/></geometry>
      <material name="link"/>
    </visual>
    <visual>
      <origin xyz="0.16875 0 0.043" rpy="0 0 0"/>
      <geometry><box size="0.225 0.05 0.006"/></geometry>
      <material name="accent"/>
    </visual>
  </link>
  <link name="quill">
    <visual>
      <origin xyz="0 0 0.1925" rpy="0 0 0"/>
      <geometry><cylinder radius="0.016" length="0.385"/></geometry>
      <material name="steel"/>
    </visual>
  </link>
  <link name="wrist">
    <visual>
      <origin xyz="0 0 -0.011" rpy="0 0 0"/>
      <geometry><cylinder radius="0.034" length="0.022"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0 0 -0.036" rpy="0 0 0"/>
      <geometry><box size="0.146 0.044 0.028"/></geometry>
      <material name="steel"/>
    </visual>
    <visual>
      <origin xyz="0 0.046 -0.012" rpy="0 0 0"/>
      <geometry><box size="0.026 0.02 0.012"/></geometry>
      <material name="dark"/>
    </visual>
  </link>
  <link name="camera">
    <visual>
      <origin xyz="0 0 -0.006" rpy="0 0 0"/>
      <geometry><box size="0.03 0.024 0.022"/></geometry>
      <material name="dark"/>
    </visual>
  </link>
  <link name="finger_1_link">
    <visual>
      <origin xyz="-0.006 0 -0.004" rpy="0 0 0"/>
      <geometry><box size="0.012 0.03 0.008"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="-0.004 0 -0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.004" length="0.05"/></geometry>
      <material name="finger1"/>
    </visual>
  </link>
  <link name="finger_2_link">
    <visual>
      <origin xyz="0.006 0 -0.004" rpy="0 0 0"/>
      <geometry><box size="0.012 0.03 0.008"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0.004 0 -0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.004" length="0.05"/></geometry>
      <material name="finger2"/>
    </visual>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0.33" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.61799388" upper="2.61799388" effort="100" velocity="2"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.425 0 0.04" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.565634" upper="2.565634" effort="100" velocity="2"/>
  </joint>
  <joint name="quill" type="prismatic">
    <parent link="link2"/>
    <child link="quill"/>
    <origin xyz="0.375 0 -0.11" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="0" upper="0.195" effort="100" velocity="2"/>
  </joint>
  <joint name="wrist" type="revolute">
    <parent link="quill"/>
    <child link="wrist"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.83456203" upper="4.83456203" effort="100" velocity="2"/>
  </joint>
  <joint name="camera_mount" type="fixed">
    <parent link="wrist"/>
    <child link="camera"/>
    <origin xyz="0 0.058 -0.022" rpy="2.65290046 0 0"/>
  </joint>
  <joint name="finger_1" type="prismatic">
    <parent link="wrist"/>
    <child link="finger_1_link"/>
    <origin xyz="0 0 -0.05" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0.005" upper="0.05" effort="100" velocity="2"/>
  </joint>
  <joint name="finger_2" type="prismatic">
    <parent link="wrist"/>
    <child link="finger_2_link"/>
    <origin xyz="0 0 -0.05" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.005" upper="0.05" effort="100" velocity="2"/>
  </joint>
</robot>
