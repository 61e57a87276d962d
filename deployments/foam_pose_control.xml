<?xml version="1.0" encoding="UTF-8"?>
<!--
  Blind pose control (seed 002 §5.2-5.3, issue 15): the pose on the grasp triangle of the
  estimated mesh is servoed to its rest + `target` with no camera; the only feedback is the
  FEM estimate driven by the force observer's contact wrench.

    foam_bench -> force_observer -> fem_deformation (the calibration's material record)
               -> pose_servo (gain 1.5 1/s with lag compensation, seed 0.25: docs/blind_fem.md; limits, stop tolerance) -> arm/ee_cmd_vel
    foam_motion: no-contact payload swing, grasp, then hands the arm over (mode handover);
                 pose_servo writes nothing until the estimator's first pose (wait_for_pose).
    foam_pose_metrics (scorer): the true grasp pose (truth mesh) against the target.

  pliant launch deployments/foam_calibration.xml object:=bar material:=soft   (once: the record)
  pliant launch deployments/foam_pose_control.xml object:=bar material:=soft target:="30 0 30"

  `target` is in mm in the object frame (x along the bar / across the block, z up); the rig yaws
  the object 90 deg about the base z axis (base_R_object). The seed's stop is 5 mm per axis;
  the default here is 1 mm (resume band 3 mm after a 1.2 s settle) so that the issue's 5 mm goal on
  the true error is not spent on the stop band alone. Result: final_error_mm, settling_s, overshoot_mm, est_error_mm, target_mm.
-->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="deployment.xsd"
            name="foam_pose_control" domain="$(arg domain)" clock="sim" real_time_factor="$(arg rtf)"
            clock_mode="lockstep" clock_master="bench" qos_file="$(dirname)/profiles/pliant_qos.xml">
  <arg name="domain" default="$(env PLIANT_DOMAIN 0)" doc="DDS domain: $PLIANT_DOMAIN, else 0"/>
  <arg name="object" default="bar" doc="seed Table 1 object: bar | block"/>
  <arg name="material" default="soft" doc="seed Table 2 foam: soft (Bultex 26) | hard (HR 45)"/>
  <arg name="seed" default="1" doc="bench randomness: E draw, sensor offsets and noise"/>
  <arg name="rtf" default="10" doc="real-time factor target (lockstep)"/>
  <arg name="netft_port" default="49152" doc="Net F/T RDT UDP port"/>
  <arg name="netft_tcp_port" default="49151" doc="Net F/T calibration TCP port"/>
  <arg name="calibration_time" default="6" doc="no-contact payload swing, s"/>
  <arg name="target" default="30 0 30" doc="controlled pose's displacement from rest, object frame, mm"/>
  <arg name="stop_position" default="0.001" doc="pose_servo: stop when every axis is within, m (seed 0.005; 0.002 before the lag compensation: the compensated approach stops at the band's edge and the settled estimate reads ~1 mm lower, docs/blind_fem.md)"/>
  <arg name="resume_position" default="0.003" doc="pose_servo: once stopped (and settled, settle_time), servo again beyond this per axis, m (0: stop_position; the estimate's noise otherwise restarts the arm at the band's edge)"/>
  <arg name="grasp" default="rigid" doc="fem_deformation: rigid (the hand's pad translates, docs/blind_fem.md) | force (the seed's free grasp nodes)"/>
  <arg name="gravity" default="0 0 -9.81" doc="fem_deformation: gravity in the object frame, m/s^2 (grasp rigid only)"/>
  <arg name="ft_window" default="500" doc="force_observer: moving-average window, samples (seed: 50; 500 = 1 s against the servo's 4 s)"/>
  <arg name="still_hold" default="1.0" doc="force_observer: hold the wrench once the arm is still this long (drift re-tared), s; 0: off (1.0 = the ft_window: after the compensated approach the held average must not contain motion; 0.5 with the slow servo before: docs/blind_fem.md)"/>
  <arg name="gain" default="1.5 1.5 1.5 0 0 0" doc="pose_servo: diagonal gain, 1/s (seed: 0.25; 0.75 without lag_compensation; 1.5 with it: the F/T offset random walk has ~2.5 s from the tare to the stop instead of ~4, and the stop is slow enough that the foam's creep after it is small (3: more creep, docs/blind_fem.md)"/>
  <arg name="max_linear" default="0.03" doc="pose_servo: linear speed limit per axis, m/s (seed 1.0; 0.03: a constant-speed start, then proportional)"/>
  <arg name="lag_compensation" default="true" doc="pose_servo: add the motion the servo commanded that the force observer's average (ft_window samples at 500 Hz, wired from the same arg) cannot show yet (Smith predictor, docs/blind_fem.md); false: off"/>
  <arg name="settle_time" default="1.2" doc="pose_servo: once within tolerance, stay stopped this long before the resume band applies, s; 0: off"/>
  <arg name="max_acceleration" default="0.2" doc="pose_servo: linear acceleration limit per axis, m/s^2; 0: none"/>
  <arg name="acceleration_source" default="kinematics" doc="force_observer: payload gravity/inertia from the arm kinematics (the wrist IMU's noise, 0.02 m/s^2 x 4.3 kg per sample, is the largest white term) | imu (seed)"/>
  <arg name="duration" default="40" doc="scorer: result at this sim time, s"/>
  <arg name="material_dir" default="$(env PLIANT_FOAM_MATERIAL_DIR /tmp)" doc="calibration records ($PLIANT_FOAM_MATERIAL_DIR, else /tmp)"/>
  <arg name="material_file" default="$(arg material_dir)/pliant-foam-material-$(arg object)-$(arg material).txt"
       doc="the estimator's material: foam_calibration.xml's record; empty: youngs_modulus / poisson_ratio / density"/>
  <arg name="youngs_modulus" default="9000" doc="estimator E with material_file:='' only, Pa (Table 2: soft 9000, hard 18500)"/>
  <arg name="density" default="26" doc="estimator density with material_file:='' only, kg/m^3 (Table 2: soft 26, hard 45)"/>
  <arg name="trace_file" default="" doc="scorer CSV trace (t, true, estimated, target); empty: none"/>

  <include file="$(dirname)/include/foam_rig.xml" pass_all_args="true"/>

  <component name="motion" type="foam_motion" after="observer">
    <param name="mode" value="handover"/>
    <param name="calibration_time" value="$(arg calibration_time)"/>
    <param name="start_delay" value="0.5"/>
    <param name="return_time" value="2"/>
    <port name="arm_state" topic="arm/state" qos="sensor"/>
    <port name="ee_cmd_vel" topic="arm/ee_cmd_vel" qos="sensor"/>
    <port name="hand_command" topic="hand/command" qos="reliable"/>
  </component>

  <include file="$(dirname)/include/foam_estimator.xml" pass_all_args="true"/>

  <component name="servo" type="pose_servo" after="fem">
    <param name="wait_for_pose" value="true"/>
    <param name="target_offset_mm" value="$(arg target)"/>
    <param name="gain" value="$(arg gain)"/>
    <param name="max_linear" value="$(arg max_linear)"/>
    <param name="lag_window_samples" value="$(arg ft_window)" if="$(arg lag_compensation)"/>
    <param name="force_rate" value="500"/>
    <param name="max_acceleration" value="$(arg max_acceleration)"/>
    <param name="settle_time" value="$(arg settle_time)"/>
    <param name="stop_position" value="$(arg stop_position)"/>
    <param name="resume_position" value="$(arg resume_position)"/>
    <param name="base_R_object" value="0.7071067811865476 0 0 0.7071067811865476"/>
    <port name="pose" topic="foam/pose" qos="sensor"/>
    <port name="estimator" topic="foam/mesh" qos="sensor"/>
    <port name="target" topic="foam/target" qos="latched" external="true"/>
    <port name="ee_cmd_vel" topic="arm/ee_cmd_vel" qos="sensor"/>
  </component>

  <component name="metrics" type="foam_pose_metrics" after="bench">
    <param name="target_mm" value="$(arg target)"/>
    <param name="duration" value="$(arg duration)"/>
    <param name="trace_file" value="$(arg trace_file)"/>
    <port name="truth_mesh" topic="truth/foam/mesh" qos="sensor"/>
    <port name="arm_state" topic="arm/state" qos="sensor"/>
    <port name="pose" topic="foam/pose" qos="sensor"/>
  </component>
</deployment>
