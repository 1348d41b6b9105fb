<?xml version="1.0"?>
<!--
  Planar RR arm of the paper's validation experiment ("Validation Experiment on the RR Platform").

  Two unit links in the x-y plane (z = 0), both joints revolute about +z. With q = (q1, q2) the
  tip is at (cos q1 + cos(q1 + q2), sin q1 + sin(q1 + q2), 0) [m].

  Joint limits: q1 in [-pi/2, 3pi/2], q2 in [0, pi] [rad]. The paper only gives the upper bounds
  q_ub = [3pi/2, pi]; the lower bounds are our reconstruction (a 2pi-wide window for q1 and the
  elbow-up half for q2), so they are an assumption, not a quote.

  Collision geometry: each link is a segment, modelled as a cylinder of radius 0 and length 1 whose
  axis (the cylinder's local z) is rotated onto the link's x axis. Pinocchio's URDF parser
  (urdfdom) rejects <capsule>, so a cylinder is the only primitive that both parses and is a
  segment; Coal measures sphere-cylinder pairs in closed form, so with radius 0 the task-space
  distance is the exact point-to-segment distance (no inflation). A nonzero radius rho would lower
  every distance by rho and shrink the free C-space accordingly.

  The visual geometry is a thin cylinder (radius 0.02) so that the links show up in viewers; it
  plays no part in any distance.
-->
<robot name="rr">
  <material name="grey"><color rgba="0.6 0.6 0.6 1.0"/></material>
  <material name="blue"><color rgba="0.2 0.4 0.8 1.0"/></material>

  <link name="base_link">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.04"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5707963267948966" upper="4.71238898038469" effort="10.0" velocity="2.0"/>
  </joint>

  <link name="link1">
    <!-- Uniform unit rod of 1 kg; inertia about its centre: m l^2 / 12. -->
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="0.08333333333333333" iyz="0" izz="0.08333333333333333"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="1.0"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.0" length="1.0"/></geometry>
    </collision>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="3.141592653589793" effort="10.0" velocity="2.0"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="0.08333333333333333" iyz="0" izz="0.08333333333333333"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="1.0"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.0" length="1.0"/></geometry>
    </collision>
  </link>

  <!-- End-effector frame at the tip of link 2 (a fixed joint becomes an operational frame). -->
  <joint name="tip_joint" type="fixed">
    <parent link="link2"/>
    <child link="tip"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
