<?xml version="1.0"?>
<!-- natmo malformed-input corpus: an inertial origin of NaN -->
<robot name="inertial_origin_nan">
  <link name="base"/>
  <link name="arm">
    <inertial>
      <origin xyz="nan 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="arm"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="1" effort="10"/>
  </joint>
</robot>
