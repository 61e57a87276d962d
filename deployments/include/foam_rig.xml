<?xml version="1.0" encoding="UTF-8"?>
<!--
  The foam rig of the blind-FEM deployments (seed 002, issue 15): the bench (truth FEM, LWR 4+,
  hand, Net F/T emulator on loopback, wrist IMU) and the force observer (the real RDT driver:
  payload identification during the no-contact swing, compensation, Ad_g^T, MA 50), shared by
  foam_calibration.xml, foam_sensing.xml and foam_pose_control.xml. Every arg comes from the
  including file (pass_all_args="true"). Contracts: docs/foam_bench.md.
-->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="../deployment.xsd"
            name="foam_rig">
  <arg name="object"/>
  <arg name="material"/>
  <arg name="seed"/>
  <arg name="netft_port"/>
  <arg name="netft_tcp_port"/>
  <arg name="ft_window" default="50" doc="force_observer: moving-average window, samples (seed: 50)"/>
  <arg name="still_hold" default="0" doc="force_observer: hold the wrench (offset drift re-tared) once the arm is still this long, s; 0: off"/>
  <arg name="acceleration_source" default="imu" doc="force_observer: specific force at the sensor from the wrist IMU (seed) or from the arm kinematics (flange orientation + differentiated velocity)"/>
  <arg name="force_drift" default="0" doc="force_observer: force offset random walk for the covariance, N/sqrt(s); 0: off"/>
  <arg name="torque_drift" default="0" doc="force_observer: torque offset random walk for the covariance, N*m/sqrt(s)"/>
  <arg name="fem_rate" default="50" doc="bench: truth FEM step rate, Hz"/>
  <arg name="noise_seed" default="-1" doc="bench: sensor noise seed alone (-1: seed + 1); trials on one foam sample"/>

  <component name="bench" type="foam_bench">
    <param name="object" value="$(arg object)"/>
    <param name="material" value="$(arg material)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="noise_seed" value="$(arg noise_seed)"/>
    <param name="fem_rate" value="$(arg fem_rate)"/>
    <param name="netft_port" value="$(arg netft_port)"/>
    <param name="netft_tcp_port" value="$(arg netft_tcp_port)"/>
    <port name="ee_cmd_vel" topic="arm/ee_cmd_vel" qos="sensor"/>
    <port name="hand_command" topic="hand/command" qos="reliable"/>
    <port name="arm_state" topic="arm/state" qos="sensor"/>
    <port name="imu" topic="arm/imu" qos="sensor"/>
    <port name="truth_wrench" topic="truth/foam/contact_wrench" qos="sensor"/>
    <port name="truth_mesh" topic="truth/foam/mesh" qos="sensor"/>
    <port name="truth_material" topic="truth/foam/material" qos="latched"/>
  </component>

  <component name="observer" type="force_observer" after="bench" respawn="true" respawn_delay="0.5" max_retries="3">
    <param name="object" value="$(arg object)"/>
    <param name="netft_port" value="$(arg netft_port)"/>
    <param name="netft_tcp_port" value="$(arg netft_tcp_port)"/>
    <!-- one poll per bench step: in lockstep every instant is on the bench's 500 Hz grid -->
    <param name="poll_rate" value="500"/>
    <param name="stale_timeout" value="0.25"/>
    <param name="window" value="$(arg ft_window)"/>
    <param name="still_hold" value="$(arg still_hold)"/>
    <param name="acceleration_source" value="$(arg acceleration_source)"/>
    <param name="force_drift" value="$(arg force_drift)"/>
    <param name="torque_drift" value="$(arg torque_drift)"/>
    <port name="arm_state" topic="arm/state" qos="sensor"/>
    <port name="imu" topic="arm/imu" qos="sensor"/>
    <port name="command" topic="force_observer/command" qos="reliable" external="true"/>
    <port name="contact_wrench" topic="foam/contact_wrench" qos="sensor"/>
    <port name="payload" topic="force_observer/payload" qos="latched"/>
    <port name="grasp_pose" topic="foam/grasp_pose" qos="sensor"/>
  </component>
</deployment>
