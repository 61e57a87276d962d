<?xml version="1.0" encoding="UTF-8"?>
<!--
  Dual-arm cable shape servoing to a target shape read from a contour file (issue 4: "the
  target shape comes from a contour file or from the bench"). The same chain as
  dlo_shape_servo.xml (its args have the same meaning), but the bench draws no target: a
  contour_file instance publishes the file's contour on dlo/target_contour, which the
  contour tracker, the features, the servo and the scorer all read. On a real rig this is
  the whole target path; the bench stands in for the camera and the arms only.

  pliant launch deployments/dlo_shape_servo_target_file.xml target_file:=tests/data/dlo_target_contour.txt
  A contour file can be written from any run: dlo_metrics' contour_file holds the target and
  the true contours; tools/dlo_eval and dlo::write_contour_file write the plain format.
-->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="deployment.xsd"
            name="dlo_shape_servo_target_file" domain="$(arg domain)" clock="sim" real_time_factor="$(arg rtf)"
            sim_step="0.005" clock_mode="$(arg clock_mode)" clock_master="bench" qos_file="$(dirname)/profiles/pliant_qos.xml">
  <arg name="domain" default="$(env PLIANT_DOMAIN 0)" doc="DDS domain: $PLIANT_DOMAIN, else 0"/>
  <arg name="rtf" default="1" doc="real-time factor of the sim clock; on lockstep (the default) a ceiling: the run goes as fast as the chain computes, up to it (the tests pass 4)"/>
  <arg name="clock_mode" default="lockstep" doc="sim clock (clock.hpp): lockstep (default: every frame's contour, features, matrix and command are through before the next instant, the same run on any load; rtf a ceiling: with rtf:=4 it goes as fast as the chain computes, ~1.2x real time at load 6 on 2 cores, docs/dlo_shape_servo.md §4), free (rtf a target, nobody waits) or ticks (legacy: a clock sample per sim_step to every process; dlo_latency's default, for comparable figures)"/>
  <arg name="pipeline_scheduling" default="fifo:10" doc="as in the chain (every component; on lockstep a round waits for the slowest, so the contour_file instance too)"/>
  <arg name="target_file" doc="the target contour: one point per line, u v (px), first end first (components/sensing/contour_file)"/>

  <!-- The chain's args (seed, features, ...) as in dlo_shape_servo.xml, but the bench draws
       no target: the contour_file instance below publishes it. -->
  <include file="$(dirname)/include/dlo_shape_servo_chain.xml" pass_all_args="true">
    <arg name="draw_target" value="false"/>
    <arg name="target_left" value=""/>
    <arg name="target_right" value=""/>
  </include>

  <component name="target" type="contour_file" scheduling="$(arg pipeline_scheduling)">
    <param name="file" value="$(arg target_file)"/>
    <port name="contour" topic="dlo/target_contour" qos="latched"/>
  </component>
</deployment>
