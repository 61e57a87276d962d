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
  <arg name="rtf" default="1" doc="real-time factor of the sim clock; on lockstep (the default) a ceiling: the run goes as fast as the chain computes, up to it (the tests pass 4)"/>
  <arg name="clock_mode" default="lockstep" doc="sim clock (clock.hpp): lockstep (default: every frame's contour, features, matrix and command are through before the next instant, the same run on any load; rtf a ceiling: with rtf:=4 it goes as fast as the chain computes, ~1.2x real time at load 6 on 2 cores, docs/dlo_shape_servo.md §4), free (rtf a target, nobody waits) or ticks (legacy: a clock sample per sim_step to every process; dlo_latency's default, for comparable figures)"/>

  <!-- Every other arg (seed, features, gain, ...) is declared, with its default, by the chain. -->
  <include file="$(dirname)/include/dlo_shape_servo_chain.xml" pass_all_args="true"/>
</deployment>
