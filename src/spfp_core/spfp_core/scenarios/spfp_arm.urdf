<?xml version="1.0"?>
<!--
  spfp_arm: a small 4-joint manipulator for the synchronized path following scenario.
  Base yaw (q1) and three pitch joints (q2 shoulder, q3 elbow, q4 wrist), all pitch axes parallel, so
  phi = q2 + q3 + q4 is the tool pitch (paper, Section III). The output point y_b of (3) is the frame
  `wrist` (the q4 axis), which depends on (q1, q2, q3) only.
  Lengths and masses are those of a small (0.75 m reach, 5 kg) arm; every joint is driven by a DC motor
  through a harmonic-drive reduction: gear ratio and rotor inertia are given per joint in the
  <transmission> elements, and the reflected rotor inertia G^2 * J_rotor enters the dynamics as Pinocchio's
  armature. Joint damping (viscous, joint side) is in <dynamics damping>. SI units throughout.
-->
<robot name="spfp_arm">
  <link name="base_link"/>

  <joint name="base_yaw" type="revolute">
    <parent link="base_link"/>
    <child link="turret"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="3.1416" effort="60" velocity="3.0"/>
    <dynamics damping="0.8" friction="0"/>
  </joint>
  <link name="turret">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.0117" ixy="0" ixz="0" iyy="0.0117" iyz="0" izz="0.0050"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.2"/></geometry>
    </visual>
  </link>

  <joint name="shoulder_pitch" type="revolute">
    <parent link="turret"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="60" velocity="3.0"/>
    <dynamics damping="0.8" friction="0"/>
  </joint>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.0007" ixy="0" ixz="0" iyy="0.0137" iyz="0" izz="0.0137"/>
    </inertial>
    <visual>
      <origin xyz="0.2 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.03" length="0.4"/></geometry>
    </visual>
  </link>

  <joint name="elbow_pitch" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.8" upper="2.8" effort="40" velocity="3.0"/>
    <dynamics damping="0.5" friction="0"/>
  </joint>
  <link name="forearm">
    <inertial>
      <origin xyz="0.175 0 0" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.0063" iyz="0" izz="0.0063"/>
    </inertial>
    <visual>
      <origin xyz="0.175 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.025" length="0.35"/></geometry>
    </visual>
  </link>

  <!-- The output point y_b: on the wrist axis, at the end of the forearm. -->
  <joint name="wrist_point" type="fixed">
    <parent link="forearm"/>
    <child link="wrist"/>
    <origin xyz="0.35 0 0" rpy="0 0 0"/>
  </joint>
  <link name="wrist"/>

  <joint name="wrist_pitch" type="revolute">
    <parent link="forearm"/>
    <child link="hand"/>
    <origin xyz="0.35 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.8" upper="2.8" effort="20" velocity="4.0"/>
    <dynamics damping="0.2" friction="0"/>
  </joint>
  <link name="hand">
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.00025" iyz="0" izz="0.00025"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <geometry><box size="0.1 0.04 0.04"/></geometry>
    </visual>
  </link>

  <!-- Actuators: gear ratio (mechanicalReduction) and rotor inertia [kg m^2, motor side]. -->
  <transmission name="base_yaw_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="base_yaw"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="base_yaw_motor">
      <mechanicalReduction>160</mechanicalReduction>
      <rotorInertia>2.0e-5</rotorInertia>
    </actuator>
  </transmission>
  <transmission name="shoulder_pitch_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="shoulder_pitch"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="shoulder_pitch_motor">
      <mechanicalReduction>160</mechanicalReduction>
      <rotorInertia>4.5e-5</rotorInertia>
    </actuator>
  </transmission>
  <transmission name="elbow_pitch_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="elbow_pitch"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="elbow_pitch_motor">
      <mechanicalReduction>160</mechanicalReduction>
      <rotorInertia>2.0e-5</rotorInertia>
    </actuator>
  </transmission>
  <transmission name="wrist_pitch_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="wrist_pitch"><hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface></joint>
    <actuator name="wrist_pitch_motor">
      <mechanicalReduction>100</mechanicalReduction>
      <rotorInertia>1.0e-5</rotorInertia>
    </actuator>
  </transmission>
</robot>
