<?xml version="1.0" encoding="UTF-8"?>
<!--
  Dual-arm cable shape servoing with LEARNED features (seed 001 ch. 5, reconstructed: a PCA
  subspace of the stacked contour learned online from the rest contours of the same motions
  that feed the interaction matrix; README of components/estimation/shape_features). Same
  chain and args as dlo_shape_servo.xml, features:=learned by default.

  pliant launch deployments/dlo_shape_servo_learned.xml seed:=3 rtf:=1
-->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="deployment.xsd"
            name="dlo_shape_servo_learned" domain="$(arg domain)" clock="sim" real_time_factor="$(arg rtf)"
            sim_step="0.005" clock_mode="$(arg clock_mode)" clock_master="bench" qos_file="$(dirname)/profiles/pliant_qos.xml">
  <arg name="domain" default="$(env PLIANT_DOMAIN 0)" doc="DDS domain: $PLIANT_DOMAIN, else 0"/>
  <arg name="rtf" default="1" doc="real-time factor of the sim clock; on lockstep (the default) a ceiling: the run goes as fast as the chain computes, up to it (the tests pass 4)"/>
  <arg name="clock_mode" default="lockstep" doc="sim clock (clock.hpp): lockstep (default: every frame's contour, features, matrix and command are through before the next instant, the same run on any load; rtf a ceiling: with rtf:=4 it goes as fast as the chain computes, ~1.2x real time at load 6 on 2 cores, docs/dlo_shape_servo.md §4), free (rtf a target, nobody waits) or ticks (legacy: a clock sample per sim_step to every process; dlo_latency's default, for comparable figures)"/>
  <arg name="features" default="learned" doc="learned (ch. 5 PCA subspace; this file's default) or fourier"/>

  <!-- Every other arg is the chain's, with the defaults of dlo_shape_servo.xml. -->
  <include file="$(dirname)/include/dlo_shape_servo_chain.xml" pass_all_args="true"/>
</deployment>
