<?xml version="1.0" encoding="UTF-8"?>
<!--
  Force observer on the foam bench (seed 002 §2.1; issue 15's force-observer goal: contact force
  RMS error <= 0.05 N while the arm moves). No estimator: the observer's contact wrench is scored
  against the bench's true contact wrench.

    foam_bench (truth FEM + LWR 4+ + hand + Net F/T emulator on UDP + IMU)
      -> force_observer (RDT client, payload identification, compensation, Ad_g^T, MA 50)
      -> foam_force_metrics (scorer, reads truth/foam/contact_wrench)
    foam_motion: no-contact calibration swing (hand open), grasp, grasped excitation.

  pliant launch deployments/foam_force_observer.xml object:=bar material:=soft seed:=1

  Lockstep clock: the F/T records and the arm / IMU samples are aligned by time to within one
  step only when every process reads the same sim time; the free clock's per-process
  extrapolation (tens of ms apart under load) misaligns a swinging 4.3 kg hand by up to ~1 N.
  The result line carries force_rms_error_N, force_max_error_N, force_bias_N, truth_force_rms_N,
  torque_rms_error_Nm, samples, invalid, dropped.
-->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="deployment.xsd"
            name="foam_force_observer" domain="$(arg domain)" clock="sim" real_time_factor="$(arg rtf)"
            clock_mode="lockstep" clock_master="bench" qos_file="$(dirname)/profiles/pliant_qos.xml">
  <arg name="domain" default="$(env PLIANT_DOMAIN 0)" doc="DDS domain: $PLIANT_DOMAIN, else 0"/>
  <arg name="object" default="bar" doc="seed Table 1 object: bar | block"/>
  <arg name="material" default="soft" doc="seed Table 2 foam: soft (Bultex 26) | hard (HR 45)"/>
  <arg name="seed" default="1" doc="bench randomness: E draw, sensor offsets and noise"/>
  <arg name="rtf" default="1" doc="real-time factor of the sim clock"/>
  <arg name="netft_port" default="49152" doc="Net F/T RDT UDP port (the calibration TCP port is netft_port - 1)"/>
  <arg name="netft_tcp_port" default="49151" doc="Net F/T calibration TCP port"/>
  <arg name="fem_rate" default="50" doc="bench: truth FEM step rate, Hz"/>
  <arg name="calibration_time" default="6" doc="no-contact swing, s"/>
  <arg name="excite_time" default="6" doc="grasped motion, s"/>
  <arg name="acceleration_source" default="imu" doc="force_observer: imu | kinematics"/>
  <arg name="window" default="50" doc="force_observer: moving-average samples (seed: 50)"/>
  <arg name="force_goal" default="0.05" doc="metrics: success iff the force RMS error is within, N"/>
  <arg name="trace_file" default="" doc="metrics CSV trace; empty: none"/>
  <arg name="fault_short_every" default="0" doc="bench fault: every n-th RDT record as a 20-byte datagram (0: off)"/>
  <arg name="fault_gap_every" default="0" doc="bench fault: every n-th RDT record lost (0: off)"/>
  <arg name="fault_stall" default="0 0" doc="bench fault: no RDT records from t0 for d s, 't0 d'"/>

  <component name="bench" type="foam_bench">
    <param name="object" value="$(arg object)"/>
    <param name="material" value="$(arg material)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="fem_rate" value="$(arg fem_rate)"/>
    <param name="netft_port" value="$(arg netft_port)"/>
    <param name="netft_tcp_port" value="$(arg netft_tcp_port)"/>
    <param name="netft_fault_short_every" value="$(arg fault_short_every)"/>
    <param name="netft_fault_gap_every" value="$(arg fault_gap_every)"/>
    <param name="netft_fault_stall" value="$(arg fault_stall)"/>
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
    <param name="acceleration_source" value="$(arg acceleration_source)"/>
    <param name="window" value="$(arg window)"/>
    <!-- one poll per bench step: in lockstep every instant is on the bench's 500 Hz grid -->
    <param name="poll_rate" value="500"/>
    <param name="stale_timeout" value="0.25"/>
    <port name="arm_state" topic="arm/state" qos="sensor"/>
    <port name="imu" topic="arm/imu" qos="sensor"/>
    <port name="command" topic="force_observer/command" qos="reliable" external="true"/>
    <port name="contact_wrench" topic="foam/contact_wrench" qos="sensor"/>
    <port name="payload" topic="force_observer/payload" qos="latched"/>
    <port name="grasp_pose" topic="foam/grasp_pose" qos="sensor"/>
  </component>

  <component name="motion" type="foam_motion" after="observer">
    <param name="calibration_time" value="$(arg calibration_time)"/>
    <param name="excite_time" value="$(arg excite_time)"/>
    <param name="start_delay" value="0.5"/>
    <param name="return_time" value="2"/>
    <param name="settle" value="0.5"/>
    <port name="arm_state" topic="arm/state" qos="sensor"/>
    <port name="ee_cmd_vel" topic="arm/ee_cmd_vel" qos="sensor"/>
    <port name="hand_command" topic="hand/command" qos="reliable"/>
  </component>

  <component name="metrics" type="foam_force_metrics" after="bench">
    <param name="score_time" value="$(arg excite_time)"/>
    <param name="force_goal" value="$(arg force_goal)"/>
    <param name="trace_file" value="$(arg trace_file)"/>
    <port name="contact_wrench" topic="foam/contact_wrench" qos="sensor"/>
    <port name="truth_wrench" topic="truth/foam/contact_wrench" qos="sensor"/>
  </component>
</deployment>
