<?xml version="1.0" encoding="UTF-8"?>
<!--
  Sim-clock tests (integration/clock_test.cpp, tests/bench/clock_bench.cpp): a feedback loop
  a -> b -> c -> a of clock_test_node processes. a (the clock master) writes on its timer with
  c's last value fed back, b relays at once, c writes its own timer samples back to a and
  reports after `expect` inputs. Every value depends on when each sample reached its callback.
  container:=true runs b and c in one container process (its clock hub answers for both).
-->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="../../deployments/deployment.xsd"
            name="clock_test" domain="$(arg domain)" clock="sim" real_time_factor="$(arg rtf)" sim_step="0.005"
            clock_mode="$(arg mode)" clock_master="a" qos_file="$(dirname)/../../deployments/profiles/pliant_qos.xml">
  <arg name="domain" default="1" doc="DDS domain"/>
  <arg name="mode" default="lockstep" doc="clock_mode: lockstep, free or ticks"/>
  <arg name="rtf" default="20" doc="real-time factor"/>
  <arg name="expect" default="200" doc="inputs c takes before it reports"/>
  <arg name="a_rate" default="50" doc="a's timer, Hz"/>
  <arg name="b_rate" default="1" doc="b's (idle) timer, Hz"/>
  <arg name="c_rate" default="20" doc="c's timer, Hz"/>
  <arg name="trace_a" default="" doc="a's trace file"/>
  <arg name="trace_c" default="" doc="c's trace file"/>
  <arg name="container" default="false" doc="true: b and c in one container process (bc)"/>
  <arg name="b_busy_at" default="0" doc="b's first timer run at or after this sim time waits b_busy_wall_s wall first (0: never)"/>
  <arg name="b_busy_wall_s" default="0" doc="that wait, wall s"/>
  <arg name="b_busy_marker" default="" doc="file b creates when the wait begins"/>
  <arg name="b_busy_declared_s" default="0" doc="&gt; 0: b's timer activity is declared long-running for this long, s"/>
  <arg name="b_respawn" default="false" doc="the launcher respawns b when it dies (container:=false only)"/>
  <arg name="b_respawn_delay" default="0.2" doc="b_respawn: the launcher's wait before it starts b again, s"/>
  <component name="a" type="clock_test_node" respawn="true" respawn_delay="0.2" max_retries="3">
    <param name="rate" value="$(arg a_rate)"/>
    <param name="gain" value="0.5"/>
    <param name="trace_file" value="$(arg trace_a)"/>
    <port name="in" topic="clock_test/c_to_a"/>
    <port name="out" topic="clock_test/a_to_b"/>
  </component>
  <!-- b and c (clock_test_bc.xml): one container process (container:=true) or a process each. -->
  <container name="bc" if="$(arg container)">
    <include file="$(dirname)/clock_test_bc.xml">
      <arg name="b_rate" value="$(arg b_rate)"/>
      <arg name="c_rate" value="$(arg c_rate)"/>
      <arg name="expect" value="$(arg expect)"/>
      <arg name="trace_c" value="$(arg trace_c)"/>
      <arg name="b_busy_at" value="$(arg b_busy_at)"/>
      <arg name="b_busy_wall_s" value="$(arg b_busy_wall_s)"/>
      <arg name="b_busy_marker" value="$(arg b_busy_marker)"/>
      <arg name="b_busy_declared_s" value="$(arg b_busy_declared_s)"/>
    </include>
  </container>
  <include file="$(dirname)/clock_test_bc.xml" unless="$(arg container)">
    <arg name="b_respawn" value="$(arg b_respawn)"/>
    <arg name="b_respawn_delay" value="$(arg b_respawn_delay)"/>
    <arg name="b_rate" value="$(arg b_rate)"/>
    <arg name="c_rate" value="$(arg c_rate)"/>
    <arg name="expect" value="$(arg expect)"/>
    <arg name="trace_c" value="$(arg trace_c)"/>
    <arg name="b_busy_at" value="$(arg b_busy_at)"/>
    <arg name="b_busy_wall_s" value="$(arg b_busy_wall_s)"/>
    <arg name="b_busy_marker" value="$(arg b_busy_marker)"/>
    <arg name="b_busy_declared_s" value="$(arg b_busy_declared_s)"/>
  </include>
</deployment>
