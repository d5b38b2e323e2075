<?xml version="1.0"?>
<!-- For fail_robot_load_failed.natmo: a one-joint arm whose moving link has
     no <inertial>, so its dynamics cannot be built. -->
<robot name="massless_arm">
  <link name="stand">
    <inertial>
      <mass value="3"/>
      <inertia ixx="0.05" iyy="0.05" izz="0.05" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <link name="boom"/>
  <joint name="swing" type="revolute">
    <parent link="stand"/>
    <child link="boom"/>
    <origin xyz="0 0 0.2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" velocity="2" effort="20"/>
  </joint>
</robot>
