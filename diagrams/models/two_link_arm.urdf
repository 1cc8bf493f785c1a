<?xml version="1.0"?>
<!--
  A two-link planar arm written for drake-actuators (Acrobot-like proportions: the Acrobot of
  Spong, "The swing up control problem for the Acrobot", IEEE Control Systems 1995, as in Drake's
  examples: l1 = 1 m, m1 = 1 kg, lc1 = 0.5 m, I1 = 0.083 kg m^2 about the COM; l2 = 2 m,
  m2 = 1 kg, lc2 = 1 m, I2 = 0.33 kg m^2). Joints about y, links hanging along -z at q = 0.
  The shoulder has a transmission (a JointActuator); the elbow has none, so an actuator on it
  goes through the plant's applied generalized-force input.
-->
<robot name="two_link_arm">
  <link name="base_link"/>
  <joint name="base_weld" type="fixed">
    <parent link="world"/>
    <child link="base_link"/>
  </joint>
  <link name="upper_link">
    <inertial>
      <origin xyz="0 0 -0.5" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.083" ixy="0" ixz="0" iyy="0.083" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <link name="lower_link">
    <inertial>
      <origin xyz="0 0 -1" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.33" ixy="0" ixz="0" iyy="0.33" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="shoulder" type="continuous">
    <parent link="base_link"/>
    <child link="upper_link"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.0"/>
  </joint>
  <joint name="elbow" type="continuous">
    <parent link="upper_link"/>
    <child link="lower_link"/>
    <origin xyz="0 0 -1"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.0"/>
  </joint>
  <transmission type="SimpleTransmission" name="shoulder_trans">
    <actuator name="shoulder_motor"/>
    <joint name="shoulder"/>
    <mechanicalReduction>1</mechanicalReduction>
  </transmission>
</robot>
