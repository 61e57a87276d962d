<?xml version="1.0" encoding="UTF-8"?>
<!--
  Needle curvature calibration (seed 000 ch. VI, "Curvature identification"): `trials`
  straight insertions (no rotation) at `speed` to `depth`, each with a freshly drawn needle;
  curvature_fit fits a plane and a circle to each insertion's tracked tip points and reports
  the mean radius; needle_metrics compares it with the bench's true radii.
  Paper: 10 trials, 1 mm/s, 150 mm -> mean radius 121 mm, SD 3.5 mm.

    needle_bench -> magnetic_tracker -> curvature_fit;  insertion_sequencer -> insertion unit

  pliant launch deployments/needle_calibration.xml trials:=3 speed:=0.005 rtf:=40

  In the liver medium of needle_insertion_liver.xml (its record is that deployment's
  curvature_file; 100 mm covers the depths of Table 6.2's targets):
  pliant launch deployments/needle_calibration.xml radius_mean:=0.25 radius_sd:=0.015 \
    curvature_profile:="0 0.32 0.04 0.25 0.08 0.20" depth:=0.1 \
    calibration_file:=/tmp/pliant-needle-liver-calibration.txt
  (needle_metrics scores the fitted radius against the mean of the trials' drawn radii, which
  a layered medium does not have: in the liver its radius error is not a pass/fail figure.)
  The result line carries radius_mm, radius_se_mm, radius_sd_mm, true_radius_mm, radius_error_pct.
-->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="deployment.xsd"
            name="needle_calibration" domain="$(arg domain)" clock="sim" real_time_factor="$(arg rtf)"
            sim_step="0.005" clock_master="bench" qos_file="$(dirname)/profiles/pliant_qos.xml">
  <arg name="domain" default="$(env PLIANT_DOMAIN 0)" doc="DDS domain: $PLIANT_DOMAIN, else 0 (also names the tracker pty)"/>
  <arg name="trials" default="10" doc="straight insertions (paper: 10)"/>
  <arg name="speed" default="0.001" doc="insertion speed, m/s (paper: 1 mm/s)"/>
  <arg name="depth" default="0.150" doc="insertion depth of each trial, m (paper: 150 mm)"/>
  <arg name="seed" default="1" doc="bench randomness: needle curvature draws (seed), tracker noise (seed + 1)"/>
  <arg name="noise" default="spec" doc="tracker noise: spec (1 mm / 0.5 deg) or paper (3 mm / 1.5 deg)"/>
  <arg name="radius_mean" default="0.121" doc="bench: mean true radius of curvature, m"/>
  <arg name="radius_sd" default="0.0035" doc="bench: trial-to-trial SD of the true radius, m"/>
  <arg name="curvature_profile" default="" doc="bench: depth-varying medium, pairs 'depth_m radius_m' (empty: uniform; the liver's: see needle_insertion_liver.xml)"/>
  <arg name="radius_tolerance_pct" default="1.0" doc="needle_metrics: success iff |radius error| is within this"/>
  <arg name="rtf" default="5" doc="real-time factor of the sim clock"/>
  <arg name="entry_in_tracker" default="0 0 -150 180 0 0"
       doc="bench only: where the entry (task) frame really is in the tracker frame, x y z mm, roll pitch yaw deg (the chain measures it: registration_file)"/>
  <arg name="registration_file" default="$(env PLIANT_NEEDLE_REGISTRATION /tmp/pliant-needle-registration.txt)"
       doc="tracker registration: the record needle_registration.xml wrote ($PLIANT_NEEDLE_REGISTRATION, else /tmp/pliant-needle-registration.txt)"/>
  <arg name="calibration_file" default="$(env PLIANT_NEEDLE_CALIBRATION /tmp/pliant-needle-calibration.txt)"
       doc="curvature_fit writes the identified curvature here after every result; needle_insertion.xml reads it (its curvature_file)"/>
  <arg name="trace_file" default="" doc="needle_metrics CSV trace; empty: none"/>
  <arg name="max_duration" default="3600" doc="needle_metrics: give up after this long (sim s)"/>

  <component name="bench" type="needle_bench">
    <param name="seed" value="$(arg seed)"/>
    <param name="noise_profile" value="$(arg noise)"/>
    <param name="radius_mean" value="$(arg radius_mean)"/>
    <param name="radius_sd" value="$(arg radius_sd)"/>
    <param name="curvature_profile" value="$(arg curvature_profile)"/>
    <param name="entry_in_tracker" value="$(arg entry_in_tracker)"/>
    <!-- A 150 mm straight insertion of a 121 mm radius needle drifts ~80 mm sideways: the
         calibration phantom is wider than the 10 x 10 cm medium of the insertion task. -->
    <param name="medium_size" value="0.2 0.2 0.2"/>
    <param name="tracker_device" value="/tmp/pliant-aurora-$(arg domain)"/>
    <port name="command" topic="needle/command" qos="reliable"/>
    <port name="unit_state" topic="needle/unit_state" qos="reliable"/>
    <port name="truth_state" topic="truth/needle/state" qos="sensor"/>
    <port name="truth_curvature" topic="truth/needle/curvature" qos="latched"/>
  </component>

  <component name="tracker" type="magnetic_tracker" after="bench"
             respawn="true" respawn_delay="0.5" max_retries="3">
    <param name="device" value="/tmp/pliant-aurora-$(arg domain)"/>
    <param name="tool_handle" value="0A"/>
    <param name="registration_file" value="$(arg registration_file)"/>
    <!-- every point of every insertion goes into the fit -->
    <port name="measurement" topic="tracker/measurement" qos="reliable"/>
  </component>

  <component name="fit" type="curvature_fit" after="bench">
    <param name="min_insertions" value="$(arg trials)"/>
    <param name="calibration_file" value="$(arg calibration_file)"/>
    <port name="measurement" topic="tracker/measurement" qos="reliable"/>
    <port name="unit_state" topic="needle/unit_state" qos="reliable"/>
    <port name="curvature" topic="needle/curvature" qos="latched"/>
  </component>

  <!-- Starts inserting once the driver and the fit are up, so no trial loses its first points. -->
  <component name="sequencer" type="insertion_sequencer" after="tracker fit">
    <param name="trials" value="$(arg trials)"/>
    <param name="speed" value="$(arg speed)"/>
    <param name="depth" value="$(arg depth)"/>
    <port name="unit_state" topic="needle/unit_state" qos="reliable"/>
    <port name="command" topic="needle/command" qos="reliable"/>
  </component>

  <component name="metrics" type="needle_metrics" after="bench">
    <param name="mode" value="calibration"/>
    <param name="insertions" value="$(arg trials)"/>
    <param name="radius_tolerance_pct" value="$(arg radius_tolerance_pct)"/>
    <param name="trace_file" value="$(arg trace_file)"/>
    <param name="max_duration" value="$(arg max_duration)"/>
    <port name="truth_state" topic="truth/needle/state" qos="sensor"/>
    <!-- no estimator or steering controller in this task -->
    <port name="state" topic="needle/state" qos="sensor" external="true"/>
    <port name="status" topic="needle/steering_status" qos="reliable" external="true"/>
    <port name="unit_state" topic="needle/unit_state" qos="reliable"/>
    <port name="curvature" topic="needle/curvature" qos="latched"/>
    <port name="truth_curvature" topic="truth/needle/curvature" qos="latched"/>
    <port name="measurement" topic="tracker/measurement" qos="reliable"/>
  </component>
</deployment>
