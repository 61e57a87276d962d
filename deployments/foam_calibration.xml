<?xml version="1.0" encoding="UTF-8"?>
<!--
  Foam calibration (issue 15; the seed hand-tuned E after a press test, §4): identifies the
  estimator's material from force sensing, the record foam_sensing.xml and foam_pose_control.xml
  use by default.

    foam_bench -> force_observer (payload identified during the no-contact swing)
               -> material_fit (probes: still windows of grasp displacement vs contact force;
                  Ceres fit of E through the estimator's co-rotational FEM, quasi-static, hand pad
                  moved rigidly) -> foam/material (latched) + material_file (record)
    foam_motion: swing (hand open), grasp, hold at rest, then each probe offset in turn, held.
    foam_calibration_metrics (scorer): the fit against the bench's drawn modulus.

  pliant launch deployments/foam_calibration.xml object:=bar material:=soft seed:=1

  Probe offsets are in the base frame: the rig yaws the object 90 deg, so base +y is the
  object's +x (along the bar / across the block), base +z its +z, base -x its +y. The defaults
  pull the bar 8 mm along its axis, lift it 15 mm and push it 8 mm sideways (a block: across
  its thickness, up, along its width). `probes` must equal the number of offsets.
  Two fits of the same probes: the material's modulus through the physical model (the estimator's
  element law on a 3x finer mesh, with gravity: the sag pre-stresses the object) is E_fit_Pa, the
  goal's figure; the estimator's effective E on its own mesh with the gravity it runs with
  (`estimator_gravity`: what makes fem_deformation reproduce the observed forces) is E_model_Pa
  and goes into the record.
  Result: E_fit_Pa, E_se_Pa, nu_fit, residual_N, probes, E_model_Pa, E_true_small_strain_Pa (the
  scorer's, from truth/foam/material), E_error_pct, E_error_se, E_model_error_pct. Success iff
  |E_error_pct| <= tolerance_pct. The refined model's fit: 5 responses of (probes + 1) static solves
  (docs/blind_fem.md: 1.5 min for the block's r2 model at load 14).
-->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="deployment.xsd"
            name="foam_calibration" domain="$(arg domain)" clock="sim" real_time_factor="$(arg rtf)"
            clock_mode="lockstep" clock_master="bench" qos_file="$(dirname)/profiles/pliant_qos.xml">
  <arg name="domain" default="$(env PLIANT_DOMAIN 0)" doc="DDS domain: $PLIANT_DOMAIN, else 0"/>
  <arg name="object" default="bar" doc="seed Table 1 object: bar | block"/>
  <arg name="material" default="soft" doc="seed Table 2 foam: soft (Bultex 26) | hard (HR 45)"/>
  <arg name="seed" default="1" doc="bench randomness: E draw, sensor offsets and noise"/>
  <arg name="rtf" default="10" doc="real-time factor target (lockstep: as fast as the bench's FEM allows)"/>
  <arg name="netft_port" default="49152" doc="Net F/T RDT UDP port"/>
  <arg name="netft_tcp_port" default="49151" doc="Net F/T calibration TCP port"/>
  <arg name="calibration_time" default="6" doc="no-contact payload swing, s"/>
  <arg name="probe_offsets" default="0 0.008 0  0 0 0.015  -0.008 0 0" doc="grasp displacements from rest, base frame, m (3 per probe)"/>
  <arg name="probes" default="3" doc="number of probe offsets (the fit runs after this many)"/>
  <arg name="probe_move" default="1.5" doc="ramp between probes, s"/>
  <arg name="probe_hold" default="3.5" doc="still hold per probe, s (>= settle + window + 0.3)"/>
  <arg name="settle" default="2.0" doc="material_fit: still this long before averaging, s (foam creeps: relaxation times of ~0.5 s are typical)"/>
  <arg name="window" default="1.0" doc="material_fit: averaging window per probe, s"/>
  <arg name="model_refine" default="3" doc="material_fit: the material model's mesh, the estimator's refined this many times (3: finer than the bench's; 1: the estimator's own, fast)"/>
  <arg name="model_max_nodes" default="4000" doc="material_fit: the finest refinement up to model_refine with at most this many nodes (the fit's work: bar r3 3283 nodes, block r2 2185, block r3 6664 would be 3x the unknowns); 0: no cap"/>
  <arg name="gravity" default="0 0 -9.81" doc="material_fit: gravity in the object frame (the rig holds it z up), m/s^2; '0 0 0': none"/>
  <arg name="estimator_gravity" default="0 0 -9.81" doc="material_fit: the gravity the estimator runs with (foam_sensing / foam_pose_control default: '0 0 -9.81', grasp rigid); its effective E is fitted on its mesh with it; '0 0 0' for the seed's gravity-free chain (grasp:=force)"/>
  <arg name="correction_step" default="0.01" doc="material_fit: the pad force correction's secant half-range, m (the record's pad_force_correction: the physical model's compliance per direction on the estimator's mesh); 0: none"/>
  <arg name="correction_coupling" default="true" doc="material_fit: keep the correction's off-diagonal terms (true: X 30 4.20 / 4.06 mm, XZ 2.21 / 2.61, Z 4 of 5 draws within 5 mm; diagonal only: X 3.09 / 3.38, XZ 5.19 on draw 2: docs/blind_fem.md)"/>
  <arg name="fit_poisson" default="false" doc="material_fit: fit nu too"/>
  <arg name="material_dir" default="$(env PLIANT_FOAM_MATERIAL_DIR /tmp)" doc="where the record goes ($PLIANT_FOAM_MATERIAL_DIR, else /tmp)"/>
  <arg name="material_file" default="$(arg material_dir)/pliant-foam-material-$(arg object)-$(arg material).txt"
       doc="the record written (foam_sensing / foam_pose_control read the same name)"/>
  <arg name="tolerance_pct" default="10" doc="scorer: success iff |E error| is within, % (issue 15 goal)"/>
  <arg name="duration" default="120" doc="scorer: no fit by this sim time is a failure, s"/>

  <include file="$(dirname)/include/foam_rig.xml" pass_all_args="true"/>

  <component name="motion" type="foam_motion" after="observer">
    <param name="mode" value="probe"/>
    <param name="calibration_time" value="$(arg calibration_time)"/>
    <param name="probe_offsets" value="$(arg probe_offsets)"/>
    <param name="probe_move" value="$(arg probe_move)"/>
    <param name="probe_hold" value="$(arg probe_hold)"/>
    <param name="start_delay" value="0.5"/>
    <param name="return_time" value="2"/>
    <param name="settle" value="0.5"/>
    <port name="arm_state" topic="arm/state" qos="sensor"/>
    <port name="ee_cmd_vel" topic="arm/ee_cmd_vel" qos="sensor"/>
    <port name="hand_command" topic="hand/command" qos="reliable"/>
  </component>

  <component name="fit" type="material_fit" after="observer">
    <param name="object" value="$(arg object)"/>
    <param name="foam" value="$(arg material)"/>
    <param name="probes" value="$(arg probes)"/>
    <param name="settle" value="$(arg settle)"/>
    <param name="window" value="$(arg window)"/>
    <param name="model_refine" value="$(arg model_refine)"/>
    <param name="correction_step" value="$(arg correction_step)"/>
    <param name="correction_coupling" value="$(arg correction_coupling)"/>
    <param name="model_max_nodes" value="$(arg model_max_nodes)"/>
    <param name="gravity" value="$(arg gravity)"/>
    <param name="estimator_gravity" value="$(arg estimator_gravity)"/>
    <param name="fit_poisson" value="$(arg fit_poisson)"/>
    <param name="result_file" value="$(arg material_file)"/>
    <param name="report_result" value="false"/>
    <port name="contact_wrench" topic="foam/contact_wrench" qos="sensor"/>
    <port name="grasp_pose" topic="foam/grasp_pose" qos="sensor"/>
    <port name="material" topic="foam/material" qos="latched"/>
    <port name="identified" topic="foam/material_identified" qos="latched"/>
  </component>

  <component name="metrics" type="foam_calibration_metrics" after="bench">
    <param name="tolerance_pct" value="$(arg tolerance_pct)"/>
    <param name="duration" value="$(arg duration)"/>
    <port name="identified" topic="foam/material_identified" qos="latched"/>
    <port name="material" topic="foam/material" qos="latched"/>
    <port name="truth_material" topic="truth/foam/material" qos="latched"/>
  </component>
</deployment>
