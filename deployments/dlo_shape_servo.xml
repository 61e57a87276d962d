<?xml version="1.0" encoding="UTF-8"?>
<!--
  Dual-arm cable shape servoing (seed 001 ch. 4; learned features of ch. 5 with
  features:=learned or dlo_shape_servo_learned.xml). The bench draws a random reachable target
  from `seed` (each gripper within +-15 % of the length and +-30 deg of its start), renders it
  as the target contour; the servo initialises the interaction matrix by 10 small random
  motions and servoes until the average shape error is <= termination px.
  Wiring contract and measured figures: docs/dlo_shape_servo.md.

  pliant launch deployments/dlo_shape_servo.xml seed:=3 features:=fourier rtf:=1
  The result line carries shape_error_px (true centreline vs target), measured_shape_error_px,
  iterations, initialisation_motions, duration_s (sim time).
-->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="deployment.xsd"
            name="dlo_shape_servo" domain="$(arg domain)" clock="sim" real_time_factor="$(arg rtf)"
            sim_step="0.005" clock_master="bench" qos_file="$(dirname)/profiles/pliant_qos.xml">
  <arg name="domain" default="75" doc="DDS domain"/>
  <arg name="seed" default="1" doc="bench: target draw (and the servo's initialisation motions)"/>
  <arg name="features" default="fourier" doc="fourier (eqs. 4.2-4.7) or learned (ch. 5 PCA subspace)"/>
  <arg name="order" default="4" doc="Fourier order N (4N+2 features)"/>
  <arg name="fourier_basis" default="orthonormal" doc="orthonormal (default) or coefficients (eq. 4.3 as printed)"/>
  <arg name="cable_length" default="0.5" doc="cable length, m (bench) = the servo's length scale"/>
  <arg name="estimator" default="receding_window" doc="interaction matrix: receding_window or broyden"/>
  <arg name="window" default="10" doc="receding window M, pairs"/>
  <arg name="broyden_beta" default="0.5" doc="Broyden gain (estimator:=broyden)"/>
  <arg name="gain" default="1.0" doc="servo gain lambda"/>
  <arg name="r_max" default="0.05" doc="max scaled increment per iteration (translations / length, rad)"/>
  <arg name="termination" default="0.8" doc="servo stops at measured average shape error <= this, px (0.8: margin for the ~0.1-0.2 px extraction error against the 1 px true-error target)"/>
  <arg name="max_iterations" default="150" doc="servo iterations before FAILED"/>
  <arg name="rtf" default="1" doc="real-time factor of the sim clock (the camera pipeline bounds it)"/>
  <arg name="max_duration" default="600" doc="dlo_metrics: give up after this long (sim s)"/>
  <arg name="trace_file" default="" doc="dlo_metrics CSV trace (t, phase, iterations, true ASE); empty: none"/>
  <arg name="contour_file" default="" doc="dlo_metrics CSV of target/initial/per-iteration/final true contours"/>
  <arg name="target_left" default="" doc="bench: target from given poses, left gripper 'x y theta' (m m rad), with target_right; empty: drawn from seed"/>
  <arg name="target_right" default="" doc="bench: target from given poses, right gripper 'x y theta'"/>
  <arg name="faults" default="" doc="bench: garbage frames to inject, one window each (black, blank, no_cable, two_cables, crossing_cable); empty: none"/>
  <arg name="fault_start" default="5" doc="bench: first fault window, s after activation"/>
  <arg name="fault_duration" default="0.5" doc="bench: length of each fault window, s"/>
  <arg name="pipeline_scheduling" default="fifo:10" doc="CPU scheduling of the frame-to-command pipeline (contours, features, servo): fifo:P, rr:P, nice:N or inherit; real-time needs CAP_SYS_NICE (else refused, logged, default policy)"/>

  <include file="$(dirname)/include/dlo_shape_servo_chain.xml">
    <arg name="seed" value="$(arg seed)"/>
    <arg name="features" value="$(arg features)"/>
    <arg name="order" value="$(arg order)"/>
    <arg name="fourier_basis" value="$(arg fourier_basis)"/>
    <arg name="cable_length" value="$(arg cable_length)"/>
    <arg name="estimator" value="$(arg estimator)"/>
    <arg name="window" value="$(arg window)"/>
    <arg name="broyden_beta" value="$(arg broyden_beta)"/>
    <arg name="gain" value="$(arg gain)"/>
    <arg name="r_max" value="$(arg r_max)"/>
    <arg name="termination" value="$(arg termination)"/>
    <arg name="max_iterations" value="$(arg max_iterations)"/>
    <arg name="max_duration" value="$(arg max_duration)"/>
    <arg name="trace_file" value="$(arg trace_file)"/>
    <arg name="contour_file" value="$(arg contour_file)"/>
    <arg name="draw_target" value="true"/>
    <arg name="target_left" value="$(arg target_left)"/>
    <arg name="target_right" value="$(arg target_right)"/>
    <arg name="faults" value="$(arg faults)"/>
    <arg name="fault_start" value="$(arg fault_start)"/>
    <arg name="fault_duration" value="$(arg fault_duration)"/>
    <arg name="pipeline_scheduling" value="$(arg pipeline_scheduling)"/>
  </include>
</deployment>
