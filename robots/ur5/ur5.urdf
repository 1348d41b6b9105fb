<?xml version='1.0' encoding='utf-8'?>
<robot name="ur5_robotiq85">
  <link name="offset_link">
  </link>
  <joint name="offset_joint" type="fixed">
    <parent link="offset_link" />
    <child link="base_link" />
    <origin xyz="0.0 0.0 0.9144" rpy="0 0 1.57" />
  </joint>
  <link name="base_link">
    <visual>
      <geometry>
        <mesh filename="package://meshes/ur5/collision/base.stl" />
      </geometry>
      <material name="LightGrey">
        <color rgba="0.7 0.7 0.7 1.0" />
      </material>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://meshes/ur5/collision/base.stl" />
      </geometry>
    </collision>
    <inertial>
      <mass value="4.0" />
      <origin rpy="0 0 0" xyz="0.0 0.0 0.0" />
      <inertia ixx="0.00443333156" ixy="0.0" ixz="0.0" iyy="0.00443333156" iyz="0.0" izz="0.0072" />
    </inertial>
  </link>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link" />
    <child link="shoulder_link" />
    <origin rpy="0 0.0 0" xyz="0.0 0.0 0.089159" />
    <axis xyz="0 0 1" />
    <limit effort="150.0" lower="-3.14159265" upper="3.14159265" velocity="0.5" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="shoulder_link">
    <visual>
      <geometry>
        <mesh filename="package://meshes/ur5/collision/shoulder.stl" />
      </geometry>
      <material name="LightGrey">
        <color rgba="0.7 0.7 0.7 1.0" />
      </material>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://meshes/ur5/collision/shoulder.stl" />
      </geometry>
    </collision>
    <inertial>
      <mass value="3.7" />
      <origin rpy="0 0 0" xyz="0.0 0.0 0.0" />
      <inertia ixx="0.010267495893" ixy="0.0" ixz="0.0" iyy="0.010267495893" iyz="0.0" izz="0.00666" />
    </inertial>
  </link>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link" />
    <child link="upper_arm_link" />
    <origin rpy="0.0 1.570796325 0.0" xyz="0.0 0.13585 0.0" />
    <axis xyz="0 1 0" />
    <limit effort="150.0" lower="-3.14159265" upper="3.14159265" velocity="0.5" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="upper_arm_link">
    <visual>
      <geometry>
        <mesh filename="package://meshes/ur5/collision/upperarm.stl" />
      </geometry>
      <material name="LightGrey">
        <color rgba="0.7 0.7 0.7 1.0" />
      </material>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://meshes/ur5/collision/upperarm.stl" />
      </geometry>
    </collision>
    <inertial>
      <mass value="8.393" />
      <origin rpy="0 0 0" xyz="0.0 0.0 0.28" />
      <inertia ixx="0.22689067591036005" ixy="0.0" ixz="0.0" iyy="0.22689067591036005" iyz="0.0" izz="0.0151074" />
    </inertial>
  </link>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link" />
    <child link="forearm_link" />
    <origin rpy="0.0 0.0 0.0" xyz="0.0 -0.1197 0.425" />
    <axis xyz="0 1 0" />
    <limit effort="150.0" lower="-3.14159265" upper="3.14159265" velocity="0.5" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="forearm_link">
    <visual>
      <geometry>
        <mesh filename="package://meshes/ur5/collision/forearm.stl" />
      </geometry>
      <material name="LightGrey">
        <color rgba="0.7 0.7 0.7 1.0" />
      </material>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://meshes/ur5/collision/forearm.stl" />
      </geometry>
    </collision>
    <inertial>
      <mass value="2.275" />
      <origin rpy="0 0 0" xyz="0.0 0.0 0.25" />
      <inertia ixx="0.04944331355599999" ixy="0.0" ixz="0.0" iyy="0.04944331355599999" iyz="0.0" izz="0.004095" />
    </inertial>
  </link>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link" />
    <child link="wrist_1_link" />
    <origin rpy="0.0 1.570796325 0.0" xyz="0.0 0.0 0.39225" />
    <axis xyz="0 1 0" />
    <limit effort="28.0" lower="-3.14159265" upper="3.14159265" velocity="0.5" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="wrist_1_link">
    <visual>
      <geometry>
        <mesh filename="package://meshes/ur5/collision/wrist1.stl" />
      </geometry>
      <material name="LightGrey">
        <color rgba="0.7 0.7 0.7 1.0" />
      </material>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://meshes/ur5/collision/wrist1.stl" />
      </geometry>
    </collision>
    <inertial>
      <mass value="1.219" />
      <origin rpy="0 0 0" xyz="0.0 0.0 0.0" />
      <inertia ixx="0.11117275553087999" ixy="0.0" ixz="0.0" iyy="0.11117275553087999" iyz="0.0" izz="0.21942" />
    </inertial>
  </link>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link" />
    <child link="wrist_2_link" />
    <origin rpy="0.0 0.0 0.0" xyz="0.0 0.093 0.0" />
    <axis xyz="0 0 1" />
    <limit effort="28.0" lower="-3.14159265" upper="3.14159265" velocity="0.5" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="wrist_2_link">
    <visual>
      <geometry>
        <mesh filename="package://meshes/ur5/collision/wrist2.stl" />
      </geometry>
      <material name="LightGrey">
        <color rgba="0.7 0.7 0.7 1.0" />
      </material>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://meshes/ur5/collision/wrist2.stl" />
      </geometry>
    </collision>
    <inertial>
      <mass value="1.219" />
      <origin rpy="0 0 0" xyz="0.0 0.0 0.0" />
      <inertia ixx="0.11117275553087999" ixy="0.0" ixz="0.0" iyy="0.11117275553087999" iyz="0.0" izz="0.21942" />
    </inertial>
  </link>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link" />
    <child link="wrist_3_link" />
    <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.09465" />
    <axis xyz="0 1 0" />
    <limit effort="28.0" lower="-3.14159265" upper="3.14159265" velocity="0.5" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="wrist_3_link">
    <visual>
      <geometry>
        <mesh filename="package://meshes/ur5/collision/wrist3.stl" />
      </geometry>
      <material name="LightGrey">
        <color rgba="0.7 0.7 0.7 1.0" />
      </material>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://meshes/ur5/collision/wrist3.stl" />
      </geometry>
    </collision>
    <inertial>
      <mass value="0.1879" />
      <origin rpy="0 0 0" xyz="0.0 0.0 0.0" />
      <inertia ixx="0.017136473145408" ixy="0.0" ixz="0.0" iyy="0.017136473145408" iyz="0.0" izz="0.033822" />
    </inertial>
  </link>
  <joint name="ee_fixed_joint" type="fixed">
    <parent link="wrist_3_link" />
    <child link="ee_link" />
    <origin rpy="0.0 0.0 1.570796325" xyz="0.0 0.0823 0.0" />
  </joint>
  <link name="ee_link">
    <collision>
      <geometry>
        <box size="0.01 0.01 0.01" />
      </geometry>
      <origin rpy="0 0 0" xyz="-0.01 0 0" />
    </collision>
  </link>
  <link name="tool0" />
  <joint name="wrist_3_link-tool0_fixed_joint" type="fixed">
    <origin rpy="-1.570796325 0 0" xyz="0 0.0823 0" />
    <parent link="wrist_3_link" />
    <child link="tool0" />
  </joint>
  <joint name="fts_fix" type="fixed">
    <origin rpy="0.0 0 -1.57" xyz="0.035 0 0.0" />
    <parent link="ee_link" />
    <child link="fts_robotside" />
  </joint>
  <link name="fts_robotside">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0.01875" />
      <mass value="0.65" />
      <inertia ixx="0.000661171875" ixy="0" ixz="0" iyy="0.000661171875" iyz="0" izz="0.00117" />
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 0" />
      <geometry>
        <mesh filename="package://meshes/robotiq_fts300.stl" />
      </geometry>
      <material name="black" />
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 0" />
      <geometry>
        <mesh filename="package://meshes/robotiq_fts300.stl" />
      </geometry>
    </collision>
  </link>
  <joint name="measurment_joint" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0.01625" />
    <parent link="fts_robotside" />
    <child link="robotiq_force_torque_frame_id" />
  </joint>
  <link name="robotiq_force_torque_frame_id" />
  <joint name="toolside_joint" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0.0375" />
    <parent link="fts_robotside" />
    <child link="fts_toolside" />
  </joint>
  <link name="fts_toolside" />
  <link name="robotiq_85_base_link">
    <visual>
      <geometry>
        <mesh filename="package://meshes/robotiq/robotiq_85_base_link_fine.STL" />
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://meshes/robotiq/robotiq_85_base_link_fine.STL" />
      </geometry>
    </collision>
    <inertial>
      <mass value="0.636951" />
      <origin xyz="0.0 0.0 0.0" />
      <inertia ixx="0.000380" ixy="0.000000" ixz="0.000000" iyx="0.000000" iyy="0.001110" iyz="0.000000" izx="0.000000" izy="0.000000" izz="0.001171" />
    </inertial>
  </link>
  <link name="robotiq_85_left_knuckle_link">
    <visual>
      <geometry>
        <mesh filename="meshes/robotiq/outer_knuckle_fine.STL" />
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="meshes/robotiq/outer_knuckle_fine.STL" />
      </geometry>
    </collision>
    <inertial>
      <mass value="0.018491" />
      <origin xyz="0.0 0.0 0.0" />
      <inertia ixx="0.000009" ixy="-0.000001" ixz="0.000000" iyx="-0.000001" iyy="0.000001" iyz="0.000000" izx="0.000000" izy="0.000000" izz="0.000010" />
    </inertial>
  </link>
  <link name="robotiq_85_right_knuckle_link">
    <visual>
      <geometry>
        <mesh filename="meshes/robotiq/outer_knuckle_fine.STL" />
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="meshes/robotiq/outer_knuckle_fine.STL" />
      </geometry>
    </collision>
    <inertial>
      <mass value="0.018491" />
      <origin xyz="0.0 0.0 0.0" />
      <inertia ixx="0.000009" ixy="-0.000001" ixz="0.000000" iyx="-0.000001" iyy="0.000001" iyz="0.000000" izx="0.000000" izy="0.000000" izz="0.000010" />
    </inertial>
  </link>
  <link name="robotiq_85_left_finger_link">
    <visual>
      <geometry>
        <mesh filename="meshes/robotiq/outer_finger_fine.STL" />
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="meshes/robotiq/outer_finger_fine.STL" />
      </geometry>
    </collision>
    <inertial>
      <mass value="0.027309" />
      <origin xyz="0.0 0.0 0.0" />
      <inertia ixx="0.000003" ixy="-0.000002" ixz="0.000000" iyx="-0.000002" iyy="0.000021" iyz="0.000000" izx="0.000000" izy="0.000000" izz="0.000020" />
    </inertial>
  </link>
  <link name="robotiq_85_right_finger_link">
    <visual>
      <geometry>
        <mesh filename="meshes/robotiq/outer_finger_fine.STL" />
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="meshes/robotiq/outer_finger_fine.STL" />
      </geometry>
    </collision>
    <inertial>
      <mass value="0.027309" />
      <origin xyz="0.0 0.0 0.0" />
      <inertia ixx="0.000003" ixy="-0.000002" ixz="0.000000" iyx="-0.000002" iyy="0.000021" iyz="0.000000" izx="0.000000" izy="0.000000" izz="0.000020" />
    </inertial>
  </link>
  <link name="robotiq_85_left_inner_knuckle_link">
    <visual>
      <geometry>
        <mesh filename="meshes/robotiq/inner_knuckle_fine.STL" />
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="meshes/robotiq/inner_knuckle_fine.STL" />
      </geometry>
    </collision>
    <inertial>
      <mass value="0.029951" />
      <origin xyz="0.0 0.0 0.0" />
      <inertia ixx="0.000039" ixy="0.000000" ixz="0.000000" iyx="0.000000" iyy="0.000005" iyz="0.000000" izx="0.000000" izy="0.000000" izz="0.000035" />
    </inertial>
  </link>
  <link name="robotiq_85_right_inner_knuckle_link">
    <visual>
      <geometry>
        <mesh filename="meshes/robotiq/inner_knuckle_fine.STL" />
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="meshes/robotiq/inner_knuckle_fine.STL" />
      </geometry>
    </collision>
    <inertial>
      <mass value="0.029951" />
      <origin xyz="0.0 0.0 0.0" />
      <inertia ixx="0.000039" ixy="0.000000" ixz="0.000000" iyx="0.000000" iyy="0.000005" iyz="0.000000" izx="0.000000" izy="0.000000" izz="0.000035" />
    </inertial>
  </link>
  <link name="robotiq_85_left_finger_tip_link">
    <visual>
      <geometry>
        <mesh filename="meshes/robotiq/inner_finger_fine.STL" />
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="meshes/robotiq/inner_finger_fine.STL" />
      </geometry>
    </collision>
    <inertial>
      <mass value="0.019555" />
      <origin xyz="0.0 0.0 0.0" />
      <inertia ixx="0.000002" ixy="0.000000" ixz="0.000000" iyx="0.000000" iyy="0.000005" iyz="0.000000" izx="0.000000" izy="0.000000" izz="0.000006" />
    </inertial>
  </link>
  <link name="robotiq_85_right_finger_tip_link">
    <visual>
      <geometry>
        <mesh filename="meshes/robotiq/inner_finger_fine.STL" />
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="meshes/robotiq/inner_finger_fine.STL" />
      </geometry>
    </collision>
    <inertial>
      <mass value="0.019555" />
      <origin xyz="0.0 0.0 0.0" />
      <inertia ixx="0.000002" ixy="0.000000" ixz="0.000000" iyx="0.000000" iyy="0.000005" iyz="0.000000" izx="0.000000" izy="0.000000" izz="0.000006" />
    </inertial>
  </link>
  <joint name="robotiq_85_base_joint" type="fixed">
    <parent link="fts_toolside" />
    <child link="robotiq_85_base_link" />
    <origin rpy="-1.57 0.0 0.0" xyz="0.0 0.0 -0.037" />
  </joint>
  <joint name="robotiq_85_left_knuckle_joint" type="fixed">
    <origin xyz="0.0306011444260539 0 0.0627920162695395" rpy="0 0 0" />
    <parent link="robotiq_85_base_link" />
    <child link="robotiq_85_left_knuckle_link" />
    <axis xyz="0 -1 0" />
  </joint>
  <joint name="robotiq_85_left_finger_joint" type="fixed">
    <origin xyz="0.0316910442266543 0 -0.00193396375724605" rpy="0 0 0" />
    <parent link="robotiq_85_left_knuckle_link" />
    <child link="robotiq_85_left_finger_link" />
    <axis xyz="0 -1 0" />
  </joint>
  <joint name="robotiq_85_left_inner_knuckle_joint" type="fixed">
    <origin xyz="0.0127000000001501 0 0.0693074999999639" rpy="0 0 0" />
    <parent link="robotiq_85_base_link" />
    <child link="robotiq_85_left_inner_knuckle_link" />
    <axis xyz="0 -1 0" />
  </joint>
  <joint name="robotiq_85_left_finger_tip_joint" type="fixed">
    <origin xyz="0.034585310861294 0 0.0454970193817975" rpy="0 0 0" />
    <parent link="robotiq_85_left_inner_knuckle_link" />
    <child link="robotiq_85_left_finger_tip_link" />
    <axis xyz="0 -1 0" />
  </joint>
  <joint name="robotiq_85_right_inner_knuckle_joint" type="fixed">
    <origin xyz="-0.0126999999998499 0 0.0693075000000361" rpy="0 0 3.14159265358979" />
    <parent link="robotiq_85_base_link" />
    <child link="robotiq_85_right_inner_knuckle_link" />
    <axis xyz="0 1 0" />
  </joint>
  <joint name="robotiq_85_right_finger_tip_joint" type="fixed">
    <origin xyz="0.0341060475457406 0 0.0458573878541688" rpy="0 0 0" />
    <parent link="robotiq_85_right_inner_knuckle_link" />
    <child link="robotiq_85_right_finger_tip_link" />
    <axis xyz="0 1 0" />
  </joint>
  <joint name="robotiq_85_right_knuckle_joint" type="fixed">
    <origin xyz="-0.0306011444258893 0 0.0627920162695395" rpy="0 0 3.14159265358979" />
    <parent link="robotiq_85_base_link" />
    <child link="robotiq_85_right_knuckle_link" />
    <axis xyz="0 1 0" />
  </joint>
  <joint name="robotiq_85_right_finger_joint" type="fixed">
    <origin xyz="0.0317095909367246 0 -0.0016013564954687" rpy="0 0 0" />
    <parent link="robotiq_85_right_knuckle_link" />
    <child link="robotiq_85_right_finger_link" />
    <axis xyz="0 1 0" />
  </joint>
</robot>