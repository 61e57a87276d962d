<?xml version="1.0" encoding="UTF-8"?>
<!--
  Needle tracker registration (issue 14): the tracker-to-entry transform is measured, not
  copied from the bench. A fixture coil on the insertion unit's rotation stage (Aurora port 2,
  handle 0B; its mount from the unit's drawing, `fixture_mount`) is carried through the
  stations depths x angles by the insertion_sequencer (mode registration); a magnetic_tracker
  on handle 0B reports it in the raw tracker frame; needle_registration cuts the streams into
  stations, fits T_tracker<-task with Ceres (robust loss, centre and axis residuals) and
  writes the record that the calibration and insertion deployments' tracker reads
  (`registration_file`). No component of the chain reads the bench's placement.

    needle_bench (fixture coil) -> magnetic_tracker (handle 0B) -> needle_registration
    insertion_sequencer (registration tour) -> insertion unit

  pliant launch deployments/needle_registration.xml
  The result line carries position_rms_mm, axis_rms_deg, the fitted pose and its standard errors.
-->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="deployment.xsd"
            name="needle_registration" domain="$(arg domain)" clock="sim" real_time_factor="$(arg rtf)"
            sim_step="0.005" clock_master="bench" qos_file="$(dirname)/profiles/pliant_qos.xml">
  <arg name="domain" default="$(env PLIANT_DOMAIN 0)" doc="DDS domain: $PLIANT_DOMAIN, else 0 (also names the tracker pty)"/>
  <arg name="seed" default="1" doc="bench randomness: needle draw (seed), tracker noise (seed + 1)"/>
  <arg name="noise" default="spec" doc="bench: tracker noise it injects, spec (1 mm / 0.5 deg) or paper (3 mm / 1.5 deg)"/>
  <arg name="rtf" default="5" doc="real-time factor of the sim clock"/>
  <arg name="entry_in_tracker" default="0 0 -150 180 0 0"
       doc="bench only: where the phantom's entry frame really is in the tracker frame (x y z mm, roll pitch yaw deg); the procedure measures it"/>
  <arg name="fixture_mount" default="0 40 -80 30 0 0"
       doc="the fixture coil on the rotation stage at depth 0, angle 0, task frame: x y z mm, roll pitch yaw deg (the unit's drawing: 40 mm off axis, 80 mm behind the entry, axis tilted 30 deg)"/>
  <arg name="depths" default="0 0.03 0.06" doc="carriage depths of the stations, m (non-decreasing: the unit does not retract)"/>
  <arg name="angles" default="0 60 120 180 240 300" doc="shaft angles visited at each depth, deg"/>
  <arg name="dwell" default="1.5" doc="rest at each station, s (settle 0.3 s + 40 frames at 40 Hz)"/>
  <arg name="max_position_rms" default="0.003" doc="success iff the stations' position residual RMS is within this, m"/>
  <arg name="registration_file" default="$(env PLIANT_NEEDLE_REGISTRATION /tmp/pliant-needle-registration.txt)"
       doc="the record written after the fit; needle_calibration.xml and needle_insertion.xml read it (their registration_file)"/>

  <component name="bench" type="needle_bench">
    <param name="seed" value="$(arg seed)"/>
    <param name="noise_profile" value="$(arg noise)"/>
    <param name="entry_in_tracker" value="$(arg entry_in_tracker)"/>
    <param name="fixture_mount" value="$(arg fixture_mount)"/>
    <param name="tracker_device" value="/tmp/pliant-aurora-$(arg domain)"/>
    <port name="command" topic="needle/command" qos="reliable"/>
    <port name="unit_state" topic="needle/unit_state" qos="reliable"/>
    <port name="truth_state" topic="truth/needle/state" qos="sensor"/>
    <port name="truth_curvature" topic="truth/needle/curvature" qos="latched"/>
  </component>

  <!-- The fixture's handle only, in the raw tracker frame (no registration yet), coil centre. -->
  <component name="tracker" type="magnetic_tracker" after="bench"
             respawn="true" respawn_delay="0.5" max_retries="3">
    <param name="device" value="/tmp/pliant-aurora-$(arg domain)"/>
    <param name="tool_handle" value="0B"/>
    <param name="tip_offset" value="0"/>
    <port name="measurement" topic="tracker/fixture" qos="reliable"/>
  </component>

  <component name="registration" type="needle_registration" after="bench">
    <param name="fixture_mount" value="$(arg fixture_mount)"/>
    <param name="depths" value="$(arg depths)"/>
    <param name="angles" value="$(arg angles)"/>
    <param name="max_position_rms" value="$(arg max_position_rms)"/>
    <param name="registration_file" value="$(arg registration_file)"/>
    <port name="measurement" topic="tracker/fixture" qos="reliable"/>
    <port name="unit_state" topic="needle/unit_state" qos="reliable"/>
  </component>

  <!-- Starts once the driver and the fit are up, so the first station is not lost. -->
  <component name="sequencer" type="insertion_sequencer" after="tracker registration">
    <param name="mode" value="registration"/>
    <param name="depths" value="$(arg depths)"/>
    <param name="angles" value="$(arg angles)"/>
    <param name="dwell" value="$(arg dwell)"/>
    <param name="speed" value="0.005"/>
    <port name="unit_state" topic="needle/unit_state" qos="reliable"/>
    <port name="command" topic="needle/command" qos="reliable"/>
  </component>
</deployment>
