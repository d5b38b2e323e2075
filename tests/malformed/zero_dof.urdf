<?xml version="1.0"?>
<!-- natmo malformed-input corpus: only fixed joints: no degree of freedom -->
<robot name="zero_dof">
  <link name="base"/>
  <link name="arm">
    <inertial>
      <mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <joint name="weld" type="fixed">
    <parent link="base"/>
    <child link="arm"/>
  </joint>
</robot>
