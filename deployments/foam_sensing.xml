<?xml version="1.0" encoding="UTF-8"?>
<!--
  Blind FEM sensing (seed 002 §4.1), first wiring: the bench's grasped foam is moved by a known
  displacement and held; the force observer's contact wrench drives the estimator's FEM; the
  scorer compares the estimator's extracted pose with the truth mesh's grasp centroid.

    foam_bench -> force_observer -> fem_deformation -> foam_sensing_metrics (truth/foam/mesh)
    foam_motion: no-contact calibration swing, grasp, step to `offset` (base frame), hold.

  pliant launch deployments/foam_sensing.xml object:=bar material:=soft offset:="0 0.03 0.03"
  pliant launch deployments/foam_sensing.xml object:=block material:=hard pose:=2
  pose:=K is the seed's sensing pose K (bars 1..6 in XZ, blocks 1..3 along Z; the table in
  components/models/fem/seed_protocol.hpp, docs/blind_fem.md); it replaces offset.
  The object frame is yawed 90 deg on the rig: base +y is the object's +x (along the bar),
  base +z its +z, so a base y/z offset is a pose in the seed's XZ plane. The estimator uses
  the calibration's record (run deployments/foam_calibration.xml with the same object and
  material first), or Table 2's E with material_file:=''.
  Result: error_x_mm, error_y_mm, error_z_mm (mean absolute per axis over the last `window`
  s), displacement_mm, samples.
-->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="deployment.xsd"
            name="foam_sensing" domain="$(arg domain)" clock="sim" real_time_factor="$(arg rtf)"
            clock_mode="lockstep" clock_master="bench" qos_file="$(dirname)/profiles/pliant_qos.xml">
  <arg name="domain" default="$(env PLIANT_DOMAIN 0)" doc="DDS domain: $PLIANT_DOMAIN, else 0"/>
  <arg name="object" default="bar" doc="seed Table 1 object: bar | block"/>
  <arg name="material" default="soft" doc="seed Table 2 foam: soft | hard"/>
  <arg name="material_dir" default="$(env PLIANT_FOAM_MATERIAL_DIR /tmp)" doc="calibration records ($PLIANT_FOAM_MATERIAL_DIR, else /tmp)"/>
  <arg name="material_file" default="$(arg material_dir)/pliant-foam-material-$(arg object)-$(arg material).txt"
       doc="the estimator's material: foam_calibration.xml's record; empty: youngs_modulus / density"/>
  <arg name="youngs_modulus" default="9000" doc="estimator E with material_file:='' only, Pa (Table 2: soft 9000, hard 18500)"/>
  <arg name="density" default="26" doc="estimator density with material_file:='' only, kg/m^3 (Table 2: soft 26, hard 45)"/>
  <arg name="seed" default="1" doc="bench randomness"/>
  <arg name="rtf" default="10" doc="real-time factor target"/>
  <arg name="grasp" default="rigid" doc="fem_deformation: rigid (the hand's pad translates, docs/blind_fem.md) | force (the seed's free grasp nodes)"/>
  <arg name="gravity" default="0 0 -9.81" doc="fem_deformation: gravity in the object frame, m/s^2 (grasp rigid only)"/>
  <arg name="torque_weight" default="10" doc="fem_deformation: weight of the measured moment about the pad beside the force, 1/m^2 (10: the soft bar's axial pushes, poses 4 and 6, are resolved; docs/blind_fem.md); 0: the force alone, needed with grasp:=force"/>
  <arg name="ft_window" default="500" doc="force_observer: moving-average window, samples (seed: 50)"/>
  <arg name="still_hold" default="1.5" doc="force_observer: hold the wrench once the arm is still this long (drift re-tared), s; 0: off"/>
  <arg name="offset" default="0 0.03 0.03" doc="grasp displacement, base frame, m (pose:=0 only)"/>
  <arg name="pose" default="0" doc="the seed's sensing pose K (bar 1..6, block 1..3: models/fem/seed_protocol.hpp), replaces offset; 0: offset"/>
  <arg name="move_time" default="8" doc="step ramp (half) + hold, s"/>
  <arg name="duration" default="24" doc="result at this sim time, s"/>
  <arg name="netft_port" default="49152" doc="Net F/T RDT UDP port"/>
  <arg name="netft_tcp_port" default="49151" doc="Net F/T calibration TCP port"/>

  <include file="$(dirname)/include/foam_rig.xml" pass_all_args="true"/>
  <include file="$(dirname)/include/foam_estimator.xml" pass_all_args="true"/>

  <component name="motion" type="foam_motion" after="observer">
    <param name="mode" value="step"/>
    <param name="offset" value="$(arg offset)"/>
    <param name="pose" value="$(arg pose)"/>
    <param name="object" value="$(arg object)"/>
    <param name="calibration_time" value="6"/>
    <param name="excite_time" value="$(arg move_time)"/>
    <param name="start_delay" value="0.5"/>
    <param name="return_time" value="2"/>
    <param name="settle" value="0.5"/>
    <port name="arm_state" topic="arm/state" qos="sensor"/>
    <port name="ee_cmd_vel" topic="arm/ee_cmd_vel" qos="sensor"/>
    <port name="hand_command" topic="hand/command" qos="reliable"/>
  </component>

  <component name="metrics" type="foam_sensing_metrics" after="bench">
    <param name="object" value="$(arg object)"/>
    <param name="duration" value="$(arg duration)"/>
    <port name="mesh" topic="foam/mesh" qos="sensor"/>
    <port name="pose" topic="foam/pose" qos="sensor"/>
    <port name="truth_mesh" topic="truth/foam/mesh" qos="sensor"/>
  </component>
</deployment>
