<?xml version="1.0" encoding="UTF-8"?>
<!--
  b and c of tests/integration/clock_test.xml, declared once: clock_test.xml includes this file
  inside a <container> (container:=true, one process for both) or not (a process each).
-->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="../../deployments/deployment.xsd"
            name="clock_test_bc">
  <arg name="b_rate" default="1" doc="b's (idle) timer, Hz"/>
  <arg name="c_rate" default="20" doc="c's timer, Hz"/>
  <arg name="expect" default="200" doc="inputs c takes before it reports"/>
  <arg name="trace_c" default="" doc="c's trace file"/>
  <arg name="b_busy_at" default="0" doc="b's first timer run at or after this sim time waits b_busy_wall_s wall first (0: never)"/>
  <arg name="b_busy_wall_s" default="0" doc="that wait, wall s"/>
  <arg name="b_busy_marker" default="" doc="file b creates when the wait begins"/>
  <arg name="b_busy_declared_s" default="0" doc="&gt; 0: b's timer activity is declared long-running for this long, s"/>
  <arg name="b_respawn" default="false" doc="the launcher respawns b when it dies (a process of its own only)"/>
  <arg name="b_respawn_delay" default="0.2" doc="b_respawn: the launcher's wait before it starts b again, s"/>
  <component name="b" type="clock_test_node" unless="$(arg b_respawn)">
    <param name="rate" value="$(arg b_rate)"/>
    <param name="timer" value="false"/>
    <param name="relay" value="true"/>
    <param name="gain" value="1.5"/>
    <param name="busy_at" value="$(arg b_busy_at)"/>
    <param name="busy_wall_s" value="$(arg b_busy_wall_s)"/>
    <param name="busy_marker" value="$(arg b_busy_marker)"/>
    <param name="busy_declared_s" value="$(arg b_busy_declared_s)"/>
    <port name="in" topic="clock_test/a_to_b"/>
    <port name="out" topic="clock_test/b_to_c"/>
  </component>
  <!-- b respawned when it dies (clock_test.cpp ClockLockstep.KilledFollowerRejoinsAtTheRunsTime): a
       container's components take the container's policy, so the attribute cannot be on the
       declaration above. -->
  <component name="b" type="clock_test_node" if="$(arg b_respawn)" respawn="true" respawn_delay="$(arg b_respawn_delay)" max_retries="3">
    <param name="rate" value="$(arg b_rate)"/>
    <!-- Its input matches and receives a's samples before it is active. -->
    <param name="configure_wall_s" value="1.0"/>
    <param name="timer" value="false"/>
    <param name="relay" value="true"/>
    <param name="gain" value="1.5"/>
    <port name="in" topic="clock_test/a_to_b"/>
    <port name="out" topic="clock_test/b_to_c"/>
  </component>
  <component name="c" type="clock_test_node">
    <param name="rate" value="$(arg c_rate)"/>
    <param name="gain" value="0.5"/>
    <param name="expect" value="$(arg expect)"/>
    <param name="trace_file" value="$(arg trace_c)"/>
    <port name="in" topic="clock_test/b_to_c"/>
    <port name="out" topic="clock_test/c_to_a"/>
  </component>
</deployment>
