<?xml version="1.0"?>
<!--
  natmo built-in: panda, the Franka Emika Panda arm with the Franka hand.
  Kinematics: the modified (Craig) DH table of Gaz et al. 2019 (a_{i-1}, d_i, alpha_{i-1}); each
  joint origin is Rx(alpha_{i-1}) Tx(a_{i-1}) Tz(d_i), i.e. xyz = (a, -sin(alpha) d, cos(alpha) d),
  rpy = (alpha, 0, 0), so link i is MDH frame i; flange link8 at d = 0.107 on link7.
  Inertials: C. Gaz, M. Cognetti, A. Oliva, P. Robuffo Giordano, A. De Luca, 'Dynamic Identification
  of the Franka Emika Panda Robot With Retrieval of Feasible Parameters Using Penalty-Based
  Optimization', IEEE RA-L 2019 (supplementary tables VIII/IX): mass, COM and inertia about the COM
  in frame i. link0 (fixed base): franka_description inertials.yaml.
  Joint limits, velocity and effort: franka_description (robots/fer) joint_limits.yaml.
  Friction: Gaz et al. identify a sigmoid tau_f = phi1/(1+exp(-phi2 (dq+phi3))) - phi1/(1+exp(-phi2 phi3)).
  URDF has viscous + Coulomb only, so each joint's <dynamics> is the least-squares fit of
  damping*dq + friction*sign(dq) to the sigmoid's odd part over 0 < dq <= velocity limit
  (2000 samples; taking the odd part averages out the small asymmetry that phi3 adds).
  Armature: not published, 0.
  Collision spheres: the sphere set of VAMP (Kavraki Lab, resources/panda/panda_spherized.urdf), arm, hand and fingers (59).
  Disabled collision pairs (natmo extension): the disable_collisions list of VAMP's panda.srdf.
  Hand: franka_description franka_hand_inertials.yaml, on link8 rotated by -pi/4 about z. The
  fingers are fixed links at the closed position (finger joint origin 0 0 0.0584 in the hand);
  the right finger's inertial is the left one mirrored in y (it faces the left finger).
  panda_hand_tcp: 0.1034 m along the hand's z axis; it is the default tip.
-->
<robot name="panda">
  <link name="panda_link0">
    <inertial>
      <origin xyz="-0.0172 0.0004 0.0745" rpy="0 0 0"/>
      <mass value="2.3966"/>
      <inertia ixx="0.009" ixy="0" ixz="0.002" iyy="0.0115" iyz="0" izz="0.0085"/>
    </inertial>
    <collision><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><sphere radius="0.08"/></geometry></collision>
  </link>
  <link name="panda_link1">
    <inertial>
      <origin xyz="0.003875 0.002081 0" rpy="0 0 0"/>
      <mass value="4.970684"/>
      <inertia ixx="0.70337" ixy="-0.000139" ixz="0.006772" iyy="0.70661" iyz="0.019169" izz="0.009117"/>
    </inertial>
    <collision><origin xyz="0 -0.08 0" rpy="0 0 0"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision><origin xyz="0 -0.03 0" rpy="0 0 0"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision><origin xyz="0 0 -0.12" rpy="0 0 0"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision><origin xyz="0 0 -0.17" rpy="0 0 0"/><geometry><sphere radius="0.06"/></geometry></collision>
  </link>
  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87"/>
    <dynamics damping="0.0741171645449646" friction="0.158243527800077"/>
  </joint>
  <link name="panda_link2">
    <inertial>
      <origin xyz="-0.003141 -0.02872 0.003495" rpy="0 0 0"/>
      <mass value="0.646926"/>
      <inertia ixx="0.007962" ixy="-0.003925" ixz="0.010254" iyy="0.02811" iyz="0.000704" izz="0.025995"/>
    </inertial>
    <collision><origin xyz="0 0 0.03" rpy="0 0 0"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision><origin xyz="0 0 0.08" rpy="0 0 0"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision><origin xyz="0 -0.12 0" rpy="0 0 0"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision><origin xyz="0 -0.17 0" rpy="0 0 0"/><geometry><sphere radius="0.06"/></geometry></collision>
  </link>
  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267949 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" velocity="2.175" effort="87"/>
    <dynamics damping="0.0748143441873304" friction="0.323861903988063"/>
  </joint>
  <link name="panda_link3">
    <inertial>
      <origin xyz="0.027518 0.039252 -0.066502" rpy="0 0 0"/>
      <mass value="3.228604"/>
      <inertia ixx="0.037242" ixy="-0.004761" ixz="-0.011396" iyy="0.036155" iyz="-0.012805" izz="0.01083"/>
    </inertial>
    <collision><origin xyz="0 0 -0.1" rpy="0 0 0"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision><origin xyz="0 0 -0.06" rpy="0 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
    <collision><origin xyz="0.08 0.06 0" rpy="0 0 0"/><geometry><sphere radius="0.055"/></geometry></collision>
    <collision><origin xyz="0.08 0.02 0" rpy="0 0 0"/><geometry><sphere radius="0.055"/></geometry></collision>
  </link>
  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0 -0.316 1.93494194265282e-17" rpy="1.5707963267949 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87"/>
    <dynamics damping="0.0511644526502738" friction="0.243822048760703"/>
  </joint>
  <link name="panda_link4">
    <inertial>
      <origin xyz="-0.05317 0.104419 0.027454" rpy="0 0 0"/>
      <mass value="3.587895"/>
      <inertia ixx="0.025853" ixy="0.007796" ixz="-0.001332" iyy="0.019552" iyz="0.008641" izz="0.028323"/>
    </inertial>
    <collision><origin xyz="-0.08 0.095 0" rpy="0 0 0"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision><origin xyz="0 0 0.02" rpy="0 0 0"/><geometry><sphere radius="0.055"/></geometry></collision>
    <collision><origin xyz="0 0 0.06" rpy="0 0 0"/><geometry><sphere radius="0.055"/></geometry></collision>
    <collision><origin xyz="-0.08 0.06 0" rpy="0 0 0"/><geometry><sphere radius="0.055"/></geometry></collision>
  </link>
  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267949 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" velocity="2.175" effort="87"/>
    <dynamics damping="0.162587253707322" friction="0.389485559434066"/>
  </joint>
  <link name="panda_link5">
    <inertial>
      <origin xyz="-0.011953 0.041065 -0.038437" rpy="0 0 0"/>
      <mass value="1.225946"/>
      <inertia ixx="0.035549" ixy="-0.002117" ixz="-0.004037" iyy="0.029474" iyz="0.000229" izz="0.008627"/>
    </inertial>
    <collision><origin xyz="0 0.055 0" rpy="0 0 0"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision><origin xyz="0 0.075 0" rpy="0 0 0"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision><origin xyz="0 0 -0.22" rpy="0 0 0"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision><origin xyz="0 0.05 -0.18" rpy="0 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
    <collision><origin xyz="0.01 0.08 -0.14" rpy="0 0 0"/><geometry><sphere radius="0.025"/></geometry></collision>
    <collision><origin xyz="0.01 0.085 -0.11" rpy="0 0 0"/><geometry><sphere radius="0.025"/></geometry></collision>
    <collision><origin xyz="0.01 0.09 -0.08" rpy="0 0 0"/><geometry><sphere radius="0.025"/></geometry></collision>
    <collision><origin xyz="0.01 0.095 -0.05" rpy="0 0 0"/><geometry><sphere radius="0.025"/></geometry></collision>
    <collision><origin xyz="-0.01 0.08 -0.14" rpy="0 0 0"/><geometry><sphere radius="0.025"/></geometry></collision>
    <collision><origin xyz="-0.01 0.085 -0.11" rpy="0 0 0"/><geometry><sphere radius="0.025"/></geometry></collision>
    <collision><origin xyz="-0.01 0.09 -0.08" rpy="0 0 0"/><geometry><sphere radius="0.025"/></geometry></collision>
    <collision><origin xyz="-0.01 0.095 -0.05" rpy="0 0 0"/><geometry><sphere radius="0.025"/></geometry></collision>
  </link>
  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 2.35132185436292e-17" rpy="-1.5707963267949 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12"/>
    <dynamics damping="0.0549063435202828" friction="0.321010176301237"/>
  </joint>
  <link name="panda_link6">
    <inertial>
      <origin xyz="0.060149 -0.014117 -0.010517" rpy="0 0 0"/>
      <mass value="1.666555"/>
      <inertia ixx="0.001964" ixy="0.000109" ixz="-0.001158" iyy="0.004354" iyz="0.000341" izz="0.005433"/>
    </inertial>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
    <collision><origin xyz="0.08 -0.01 0" rpy="0 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
    <collision><origin xyz="0.08 0.035 0" rpy="0 0 0"/><geometry><sphere radius="0.052"/></geometry></collision>
  </link>
  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267949 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" velocity="2.61" effort="12"/>
    <dynamics damping="0.0103721509110179" friction="0.133193966405268"/>
  </joint>
  <link name="panda_link7">
    <inertial>
      <origin xyz="0.010517 -0.004252 0.061597" rpy="0 0 0"/>
      <mass value="0.735522"/>
      <inertia ixx="0.012516" ixy="-0.000428" ixz="-0.001196" iyy="0.010027" iyz="-0.000741" izz="0.004815"/>
    </inertial>
    <collision><origin xyz="0 0 0.07" rpy="0 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
    <collision><origin xyz="0.02 0.04 0.08" rpy="0 0 0"/><geometry><sphere radius="0.025"/></geometry></collision>
    <collision><origin xyz="0.04 0.02 0.08" rpy="0 0 0"/><geometry><sphere radius="0.025"/></geometry></collision>
    <collision><origin xyz="0.04 0.06 0.085" rpy="0 0 0"/><geometry><sphere radius="0.02"/></geometry></collision>
    <collision><origin xyz="0.06 0.04 0.085" rpy="0 0 0"/><geometry><sphere radius="0.02"/></geometry></collision>
  </link>
  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267949 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12"/>
    <dynamics damping="0.0302924377834731" friction="0.22844629759755"/>
  </joint>
  <link name="panda_link8"/>
  <joint name="panda_joint8" type="fixed">
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
  <link name="panda_hand">
    <inertial>
      <origin xyz="-3.76e-05 0.0119128 0.020726" rpy="0 0 0"/>
      <mass value="0.6544"/>
      <inertia ixx="0.00186" ixy="0" ixz="0" iyy="0.0003" iyz="-2e-05" izz="0.00174"/>
    </inertial>
    <collision><origin xyz="0 -0.075 0.01" rpy="0 0 0"/><geometry><sphere radius="0.028"/></geometry></collision>
    <collision><origin xyz="0 -0.045 0.01" rpy="0 0 0"/><geometry><sphere radius="0.028"/></geometry></collision>
    <collision><origin xyz="0 -0.015 0.01" rpy="0 0 0"/><geometry><sphere radius="0.028"/></geometry></collision>
    <collision><origin xyz="0 0.015 0.01" rpy="0 0 0"/><geometry><sphere radius="0.028"/></geometry></collision>
    <collision><origin xyz="0 0.045 0.01" rpy="0 0 0"/><geometry><sphere radius="0.028"/></geometry></collision>
    <collision><origin xyz="0 0.075 0.01" rpy="0 0 0"/><geometry><sphere radius="0.028"/></geometry></collision>
    <collision><origin xyz="0 -0.075 0.03" rpy="0 0 0"/><geometry><sphere radius="0.026"/></geometry></collision>
    <collision><origin xyz="0 -0.045 0.03" rpy="0 0 0"/><geometry><sphere radius="0.026"/></geometry></collision>
    <collision><origin xyz="0 -0.015 0.03" rpy="0 0 0"/><geometry><sphere radius="0.026"/></geometry></collision>
    <collision><origin xyz="0 0.015 0.03" rpy="0 0 0"/><geometry><sphere radius="0.026"/></geometry></collision>
    <collision><origin xyz="0 0.045 0.03" rpy="0 0 0"/><geometry><sphere radius="0.026"/></geometry></collision>
    <collision><origin xyz="0 0.075 0.03" rpy="0 0 0"/><geometry><sphere radius="0.026"/></geometry></collision>
    <collision><origin xyz="0 -0.075 0.05" rpy="0 0 0"/><geometry><sphere radius="0.024"/></geometry></collision>
    <collision><origin xyz="0 -0.045 0.05" rpy="0 0 0"/><geometry><sphere radius="0.024"/></geometry></collision>
    <collision><origin xyz="0 -0.015 0.05" rpy="0 0 0"/><geometry><sphere radius="0.024"/></geometry></collision>
    <collision><origin xyz="0 0.015 0.05" rpy="0 0 0"/><geometry><sphere radius="0.024"/></geometry></collision>
    <collision><origin xyz="0 0.045 0.05" rpy="0 0 0"/><geometry><sphere radius="0.024"/></geometry></collision>
    <collision><origin xyz="0 0.075 0.05" rpy="0 0 0"/><geometry><sphere radius="0.024"/></geometry></collision>
  </link>
  <joint name="panda_hand_joint" type="fixed">
    <parent link="panda_link8"/>
    <child link="panda_hand"/>
    <origin xyz="0 0 0" rpy="0 0 -0.785398163397448"/>
  </joint>
  <link name="panda_leftfinger">
    <inertial>
      <origin xyz="0 0.015285 0.0219675" rpy="0 0 0"/>
      <mass value="0.0291"/>
      <inertia ixx="8.49e-06" ixy="0" ixz="0" iyy="8.53e-06" iyz="-1.06e-06" izz="1.77e-06"/>
    </inertial>
    <collision><origin xyz="0 0.015 0.022" rpy="0 0 0"/><geometry><sphere radius="0.012"/></geometry></collision>
    <collision><origin xyz="0 0.008 0.044" rpy="0 0 0"/><geometry><sphere radius="0.012"/></geometry></collision>
  </link>
  <joint name="panda_finger_joint1" type="fixed">
    <parent link="panda_hand"/>
    <child link="panda_leftfinger"/>
    <origin xyz="0 0.065 0.0584" rpy="0 0 0"/>
  </joint>
  <link name="panda_rightfinger">
    <inertial>
      <origin xyz="0 -0.015285 0.0219675" rpy="0 0 0"/>
      <mass value="0.0291"/>
      <inertia ixx="8.49e-06" ixy="0" ixz="0" iyy="8.53e-06" iyz="1.06e-06" izz="1.77e-06"/>
    </inertial>
    <collision><origin xyz="0 -0.015 0.022" rpy="0 0 0"/><geometry><sphere radius="0.012"/></geometry></collision>
    <collision><origin xyz="0 -0.008 0.044" rpy="0 0 0"/><geometry><sphere radius="0.012"/></geometry></collision>
  </link>
  <joint name="panda_finger_joint2" type="fixed">
    <parent link="panda_hand"/>
    <child link="panda_rightfinger"/>
    <origin xyz="0 -0.065 0.0584" rpy="0 0 0"/>
  </joint>
  <link name="panda_hand_tcp"/>
  <joint name="panda_hand_tcp_joint" type="fixed">
    <parent link="panda_hand"/>
    <child link="panda_hand_tcp"/>
    <origin xyz="0 0 0.1034" rpy="0 0 0"/>
  </joint>
  <!-- natmo extension: standard URDF parsers ignore this element. -->
  <natmo>
    <tip link="panda_hand_tcp"/>
    <gravity xyz="0 0 -9.81"/>
    <disable_collisions link1="panda_link0" link2="panda_link1" reason="Adjacent"/>
    <disable_collisions link1="panda_link0" link2="panda_link2" reason="Never"/>
    <disable_collisions link1="panda_link0" link2="panda_link3" reason="Never"/>
    <disable_collisions link1="panda_link0" link2="panda_link4" reason="Never"/>
    <disable_collisions link1="panda_link1" link2="panda_link2" reason="Adjacent"/>
    <disable_collisions link1="panda_link1" link2="panda_link3" reason="Never"/>
    <disable_collisions link1="panda_link1" link2="panda_link4" reason="Never"/>
    <disable_collisions link1="panda_link2" link2="panda_link3" reason="Adjacent"/>
    <disable_collisions link1="panda_link2" link2="panda_link4" reason="Never"/>
    <disable_collisions link1="panda_link2" link2="panda_link6" reason="Never"/>
    <disable_collisions link1="panda_link3" link2="panda_link4" reason="Adjacent"/>
    <disable_collisions link1="panda_link3" link2="panda_link5" reason="Never"/>
    <disable_collisions link1="panda_link3" link2="panda_link6" reason="Never"/>
    <disable_collisions link1="panda_link3" link2="panda_link7" reason="Never"/>
    <disable_collisions link1="panda_link4" link2="panda_link5" reason="Adjacent"/>
    <disable_collisions link1="panda_link4" link2="panda_link6" reason="Never"/>
    <disable_collisions link1="panda_link4" link2="panda_link7" reason="Never"/>
    <disable_collisions link1="panda_link5" link2="panda_link6" reason="Adjacent"/>
    <disable_collisions link1="panda_link6" link2="panda_link7" reason="Adjacent"/>
    <disable_collisions link1="panda_hand" link2="panda_leftfinger" reason="Adjacent"/>
    <disable_collisions link1="panda_hand" link2="panda_rightfinger" reason="Adjacent"/>
    <disable_collisions link1="panda_leftfinger" link2="panda_rightfinger" reason="Default"/>
    <disable_collisions link1="panda_hand" link2="panda_link3" reason="Never"/>
    <disable_collisions link1="panda_hand" link2="panda_link4" reason="Never"/>
    <disable_collisions link1="panda_hand" link2="panda_link6" reason="Never"/>
    <disable_collisions link1="panda_hand" link2="panda_link7" reason="Adjacent"/>
    <disable_collisions link1="panda_leftfinger" link2="panda_link3" reason="Never"/>
    <disable_collisions link1="panda_leftfinger" link2="panda_link4" reason="Never"/>
    <disable_collisions link1="panda_leftfinger" link2="panda_link6" reason="Never"/>
    <disable_collisions link1="panda_leftfinger" link2="panda_link7" reason="Never"/>
    <disable_collisions link1="panda_link3" link2="panda_rightfinger" reason="Never"/>
    <disable_collisions link1="panda_link4" link2="panda_rightfinger" reason="Never"/>
    <disable_collisions link1="panda_link6" link2="panda_rightfinger" reason="Never"/>
    <disable_collisions link1="panda_link7" link2="panda_rightfinger" reason="Never"/>
  </natmo>
</robot>
