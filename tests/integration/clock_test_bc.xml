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
  <component name="b" type="clock_test_node">
    <param name="rate" value="$(arg b_rate)"/>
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
