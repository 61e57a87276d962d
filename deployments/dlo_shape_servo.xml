<?xml version="1.0" encoding="UTF-8"?>
<!--
  Dual-arm cable shape servoing (seed 001 ch. 4; learned features of ch. 5 with
  features:=learned or dlo_shape_servo_learned.xml). The bench draws a random reachable target
  from `seed` (each gripper within +-15 % of the length and +-30 deg of its start) and
  publishes a photograph of it, from which a second camera_contours extracts the target
  contour; the servo initialises the interaction matrix by 10 small random motions and
  servoes until the average shape error is <= termination px.
  Wiring contract and measured figures: docs/dlo_shape_servo.md.

  pliant launch deployments/dlo_shape_servo.xml seed:=3 features:=fourier rtf:=1
  The result line carries shape_error_px (true centreline vs true target), measured_shape_error_px
  (the thesis's metric: extracted contour vs the contour extracted from the photograph),
  iterations, initialisation_motions, duration_s (sim time).
-->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="deployment.xsd"
            name="dlo_shape_servo" domain="$(arg domain)" clock="sim" real_time_factor="$(arg rtf)"
            sim_step="0.005" clock_mode="$(arg clock_mode)" clock_master="bench" qos_file="$(dirname)/profiles/pliant_qos.xml">
  <arg name="domain" default="$(env PLIANT_DOMAIN 0)" doc="DDS domain: $PLIANT_DOMAIN, else 0"/>
  <arg name="rtf" default="1" doc="real-time factor of the sim clock (the camera pipeline bounds it: 1 on this 2-core machine); on lockstep a ceiling (the run goes as fast as the chain computes, up to it)"/>
  <arg name="clock_mode" default="ticks" doc="sim clock (clock.hpp): ticks (default for now: the suite's wall time; lockstep's rounds cost more than the chain's work on 2 cores, README Known issues), lockstep (every frame reaches the servo before the next instant, rtf a ceiling; deterministic but about 1.3x the wall time of ticks in CI) or free"/>

  <!-- Every other arg (seed, features, gain, ...) is declared, with its default, by the chain. -->
  <include file="$(dirname)/include/dlo_shape_servo_chain.xml" pass_all_args="true"/>
</deployment>
