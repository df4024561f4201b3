<?xml version="1.0"?>
<!-- KUKA LBR Med 7 R800 (kinematics of the LBR iiwa 7 R800), written from the modified-DH table of
     docs (robots/kuka_lbr_med7_r800.toml, ivf-math.md): joint i has origin RotX(alpha_{i-1}) Trans(0, 0, d_i),
     i.e. xyz = (0, -sin(alpha) d, cos(alpha) d), rpy = (alpha, 0, 0), and axis z. Kinematics only: no
     inertia, no meshes. The tcp link is the flange (0.126 m after link_7). Must equal the DH preset to
     1e-12 (test in crates/kinematics/src/urdf.rs). -->
<robot name="kuka_lbr_med7_r800">
  <link name="link_0"/>
  <link name="link_1"/>
  <joint name="A1" type="revolute">
    <parent link="link_0"/>
    <child link="link_1"/>
    <origin xyz="0 0.0 0.34" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="0" velocity="1.710422666954443"/>
  </joint>
  <link name="link_2"/>
  <joint name="A2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0 0.0 0.0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="0" velocity="1.710422666954443"/>
  </joint>
  <link name="link_3"/>
  <joint name="A3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0 -0.4 0.0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="0" velocity="1.7453292519943295"/>
  </joint>
  <link name="link_4"/>
  <joint name="A4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0 0.0 0.0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="0" velocity="2.2689280275926285"/>
  </joint>
  <link name="link_5"/>
  <joint name="A5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0 0.4 0.0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="0" velocity="2.443460952792061"/>
  </joint>
  <link name="link_6"/>
  <joint name="A6" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0 0.0 0.0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="0" velocity="3.141592653589793"/>
  </joint>
  <link name="link_7"/>
  <joint name="A7" type="revolute">
    <parent link="link_6"/>
    <child link="link_7"/>
    <origin xyz="0 0.0 0.0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0543261909900767" upper="3.0543261909900767" effort="0" velocity="3.141592653589793"/>
  </joint>
  <link name="tcp"/>
  <joint name="flange" type="fixed">
    <parent link="link_7"/>
    <child link="tcp"/>
    <origin xyz="0 0 0.126" rpy="0 0 0"/>
  </joint>
</robot>
