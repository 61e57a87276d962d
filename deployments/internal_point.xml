<?xml version="1.0" encoding="UTF-8"?>
<!--
  Internal target point positioning with three push-only fingers (seed 000 ch. V, tasks 2-4):
  the target inside a soft object moves from (0, 0) to `goal` (default (5, 5) mm) along a
  smooth straight line. Wiring contract and measured figures: docs/internal_point.md.

    soft_object_bench (object on a table, fingers, noisy target camera; clock master)
      -> finger_control (per-finger PI + passivity observer / controller) -> fingers;
    finger_contacts (optimal contacts from its own coarse model) -> finger_control;
    soft_object_metrics scores the true target against the goal.

  Task 2: pliant launch deployments/internal_point.xml contacts:=fixed passivity:=off
  Task 3: pliant launch deployments/internal_point.xml contacts:=optimal passivity:=off
  Task 4: pliant launch deployments/internal_point.xml contacts:=optimal passivity:=on
  The result line carries target_error_mm, min_observer_energy_J, peak_force_N, rms_force_N,
  max_tracking_error_mm, max_cross_track_error_mm, max_plant_pc_force_N,
  max_trajectory_pc_force_N. The object is the dissertation's ellipse (shape:=circle: a 4 cm
  disc; why: docs/internal_point.md, "Modelling decisions").
-->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="deployment.xsd"
            name="internal_point" domain="$(arg domain)" clock="sim" real_time_factor="$(arg rtf)"
            sim_step="0.005" clock_mode="lockstep" clock_master="bench" qos_file="$(dirname)/profiles/pliant_qos.xml">
  <arg name="domain" default="$(env PLIANT_DOMAIN 0)" doc="DDS domain: $PLIANT_DOMAIN, else 0"/>
  <arg name="contacts" default="optimal" doc="finger contacts: optimal (finger_contacts' plan) or fixed (0/120/240 deg)"/>
  <arg name="passivity" default="on" doc="passivity controller: on or off (the observer always runs)"/>
  <arg name="energy_reserve" default="0" doc="J, the plant-side PC keeps every observer energy above this (0: the chapter's form, which keeps it >= 0 by itself)"/>
  <arg name="anti_windup" default="none" doc="finger PI integral while a push is clamped: none (the chapter's law) or conditional"/>
  <arg name="shape" default="ellipse" doc="object boundary: ellipse (the dissertation's, ch. III: 5 x 3.2 cm semi-axes) or circle (4 cm radius)"/>
  <arg name="goal" default="0.005 0.005" doc="where the target goes, object frame, m (chapter: (5, 5) mm)"/>
  <arg name="duration" default="8" doc="reference travel time, s (starts 1 s after the control engages)"/>
  <arg name="score_after" default="12" doc="soft_object_metrics scores this long after activation, s"/>
  <arg name="seed" default="1" doc="bench randomness: parameter scatter (seed), imaging noise (seed + 1)"/>
  <arg name="noise_sd" default="2e-5" doc="bench: imaging noise SD per coordinate, m"/>
  <arg name="scatter" default="0.1" doc="bench: relative SD of the element k and c (heterogeneity)"/>
  <arg name="kp" default="1000" doc="finger PI K_P, N/m (chapter: 1000)"/>
  <arg name="ki" default="1000" doc="finger PI K_I, N/(m s) (chapter: 1000)"/>
  <arg name="rtf" default="2" doc="real-time factor of the sim clock"/>
  <arg name="trace_file" default="" doc="soft_object_metrics CSV trace (target, reference, forces, energies); empty: none"/>

  <component name="bench" type="soft_object_bench">
    <param name="shape" value="$(arg shape)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="noise_sd" value="$(arg noise_sd)"/>
    <param name="parameter_scatter" value="$(arg scatter)"/>
    <port name="command" topic="soft_object/finger_command" qos="reliable"/>
    <port name="finger_state" topic="soft_object/finger_state" qos="reliable"/>
    <port name="observation" topic="soft_object/target" qos="sensor"/>
    <port name="truth_target" topic="truth/soft_object/target" qos="sensor"/>
  </component>

  <!-- The planner's own model: coarser mesh (6/12/18 rings vs the bench's 8/16/24/32), the
       drawing's size and the nominal material and table values (finger_contacts' defaults);
       the bench scatters its truth around them (docs/internal_point.md, "Benches and truth").
       It plans once, at configure. -->
  <component name="contacts" type="finger_contacts">
    <param name="shape" value="$(arg shape)"/>
    <param name="goal" value="$(arg goal)"/>
    <param name="rings" value="6 12 18"/>
    <port name="plan" topic="soft_object/contact_plan" qos="latched"/>
  </component>

  <component name="control" type="finger_control" after="bench contacts">
    <param name="shape" value="$(arg shape)"/>
    <param name="contacts" value="$(arg contacts)"/>
    <param name="passivity" value="$(arg passivity)"/>
    <param name="energy_reserve" value="$(arg energy_reserve)"/>
    <param name="anti_windup" value="$(arg anti_windup)"/>
    <param name="goal" value="$(arg goal)"/>
    <param name="duration" value="$(arg duration)"/>
    <param name="kp" value="$(arg kp)"/>
    <param name="ki" value="$(arg ki)"/>
    <port name="observation" topic="soft_object/target" qos="sensor"/>
    <port name="finger_state" topic="soft_object/finger_state" qos="reliable"/>
    <port name="plan" topic="soft_object/contact_plan" qos="latched"/>
    <port name="command" topic="soft_object/finger_command" qos="reliable"/>
    <port name="passivity" topic="soft_object/passivity" qos="reliable"/>
    <port name="reference" topic="soft_object/reference" qos="reliable"/>
  </component>

  <component name="metrics" type="soft_object_metrics" after="bench">
    <param name="goal" value="$(arg goal)"/>
    <param name="duration" value="$(arg score_after)"/>
    <param name="trace_file" value="$(arg trace_file)"/>
    <port name="truth_target" topic="truth/soft_object/target" qos="sensor"/>
    <port name="reference" topic="soft_object/reference" qos="reliable"/>
    <port name="finger_state" topic="soft_object/finger_state" qos="reliable"/>
    <port name="passivity" topic="soft_object/passivity" qos="reliable"/>
  </component>
</deployment>
