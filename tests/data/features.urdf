<?xml version="1.0"?>
<!-- natmo test fixture: every feature the URDF loader reads, on a small
     3-joint arm with a fixed link in the chain, an off-chain fixed subtree, a
     prismatic joint, a mesh (skipped) and the <natmo> extension. -->
<robot name="features">
  <link name="base">
    <collision><origin xyz="0 0 0.05"/><geometry><box size="0.2 0.3 0.1"/></geometry></collision>
  </link>
  <link name="upper">
    <inertial>
      <origin xyz="0.1 0 0.2" rpy="0 0 1.5707963267948966"/>
      <mass value="2"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.03"/>
    </inertial>
    <collision><origin xyz="0 0 0.2"/><geometry><cylinder radius="0.05" length="0.4"/></geometry></collision>
  </link>
  <link name="elbow_plate">
    <inertial><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>
  <link name="fore">
    <inertial><origin xyz="0 0 0.1"/><mass value="1"/><inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.001"/></inertial>
    <collision><origin xyz="0 0 0.1"/><geometry><sphere radius="0.04"/></geometry></collision>
  </link>
  <link name="slide">
    <inertial><mass value="0.3"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>
  <link name="camera">
    <inertial><mass value="0.2"/><inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/></inertial>
  </link>
  <link name="tool"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/>
    <origin xyz="0 0 0.1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2.5" velocity="1.5" effort="40"/>
    <dynamics damping="0.7" friction="1.2"/>
  </joint>
  <joint name="plate" type="fixed">
    <parent link="upper"/><child link="elbow_plate"/>
    <origin xyz="0 0 0.4"/>
  </joint>
  <joint name="elbow" type="continuous">
    <parent link="elbow_plate"/><child link="fore"/>
    <axis xyz="0 1 0"/>
    <limit velocity="2" effort="20"/>
  </joint>
  <joint name="camera_mount" type="fixed">
    <parent link="upper"/><child link="camera"/>
    <origin xyz="0.05 0 0.3"/>
  </joint>
  <joint name="extend" type="prismatic">
    <parent link="fore"/><child link="slide"/>
    <origin xyz="0 0 0.2"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.1" velocity="0.2" effort="100"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="slide"/><child link="tool"/>
    <origin xyz="0 0 0.05"/>
  </joint>
  <natmo>
    <tip link="tool"/>
    <gravity xyz="0 0 -9.8"/>
    <armature joint="shoulder" value="0.25"/>
    <armature joint="extend" value="0.5"/>
    <capsule link="fore" radius="0.03" length="0.2" xyz="0 0 0.1" rpy="0 0 0"/>
    <disable_collisions link1="base" link2="fore" reason="Never"/>
  </natmo>
</robot>
