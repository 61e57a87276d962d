<?xml version="1.0" encoding="UTF-8"?>
<!--
  Pick-and-place of the dough disc by a three-fingered gripper (seed 000 ch. III, simulation
  set 2): three fingers 120 deg apart (the bench's arms at 0, 120, 240 deg), each squeezing with
  the gripper's closing force f_n = M g / (3 mu) = 0.87 * 9.81 / (3 * 1.6) = 1.78 N, for the
  10 s of the task; the same dough as set 1.
    shape_control:=off  the fingers carry only the closing force: the dough creeps under it;
    shape_control:=on   the three shape controllers (PD + Delta v) hold their contacts on the
                        initial circle (sigma_i: the planner's foot points on it) against it.
  dough_metrics scores the distortion: shape_error_mm (RMS over the boundary nodes of their
  distance to the initial boundary after the best rigid alignment) at the end, and its maximum
  max_shape_error_mm; also rms_contact_error_mm (the seed's e) and grip_force_N (the smallest
  inward normal force of a finger at the end). Transport loads are not modelled (docs/dough.md).

  pliant launch deployments/dough_pick_place.xml shape_control:=on
-->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="deployment.xsd"
            name="dough_pick_place" domain="$(arg domain)" clock="sim" real_time_factor="$(arg rtf)"
            clock_master="bench" clock_mode="lockstep" qos_file="$(dirname)/profiles/pliant_qos.xml">
  <arg name="domain" default="$(env PLIANT_DOMAIN 0)" doc="DDS domain: $PLIANT_DOMAIN, else 0"/>
  <arg name="shape_control" default="on" doc="on: the fingers' shape controllers hold the initial shape; off: the closing force alone"/>
  <arg name="grip_force" default="1.78" doc="closing force per finger, N (set 2: M g / (3 mu), M 0.87 kg, mu 1.6)"/>
  <arg name="robust" default="on" doc="shape control with the robust term Delta v (eq. 3.25): on or off"/>
  <arg name="plant" default="nominal" doc="dough: nominal or perturbed"/>
  <arg name="seed" default="1" doc="bench randomness: the arms' true link masses"/>
  <arg name="duration" default="10" doc="sim time of the task, s (set 2: 10 s)"/>
  <arg name="rtf" default="10" doc="real-time factor of the sim clock"/>

  <component name="bench" type="dough_bench">
    <param name="arms" value="3"/>
    <param name="plant" value="$(arg plant)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="grip_force" value="$(arg grip_force)"/>
    <param name="camera_rate" value="0.2"/>
    <!-- external: shape_control:=off has no controller writing it -->
    <port name="torque" topic="dough/torque" qos="command_stream" external="true"/>
    <port name="encoders" topic="dough/encoders" qos="sensor"/>
    <port name="truth_shape" topic="truth/dough/shape" qos="sensor"/>
    <port name="drive_status" topic="dough/drive_status" qos="sensor"/>
    <port name="image" topic="dough/image" qos="large"/>
  </component>

  <!-- Target: the initial circle (the shape to keep); sigma_i are the contacts' own. -->
  <component name="planner" type="contact_planner" after="bench">
    <param name="arms" value="3"/>
    <param name="target" value="ellipse"/>
    <param name="semi_axes" value="0.04, 0.04"/>
    <port name="encoders" topic="dough/encoders" qos="sensor"/>
    <port name="targets" topic="dough/contact_targets" qos="latched"/>
  </component>

  <include file="$(dirname)/include/dough_pick_place_shape_$(arg shape_control).xml">
    <arg name="robust" value="$(arg robust)"/>
  </include>

  <component name="metrics" type="dough_metrics" after="bench">
    <param name="target" value="ellipse"/>
    <param name="semi_axes" value="0.04, 0.04"/>
    <param name="duration" value="$(arg duration)"/>
    <param name="success_tolerance_mm" value="1000"/>
    <param name="shape_reference" value="initial"/>
    <port name="truth_shape" topic="truth/dough/shape" qos="sensor"/>
    <port name="targets" topic="dough/contact_targets" qos="latched"/>
    <port name="drive_status" topic="dough/drive_status" qos="sensor"/>
    <port name="observed" topic="dough/observed_dissimilarity" qos="sensor" external="true"/>
  </component>
</deployment>
