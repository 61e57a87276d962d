<?xml version="1.0" encoding="UTF-8"?>
<!-- Cable routing scenario 4 (two contacts on the same side: both pins below, the cable hooked under the second). Layout and task: docs/cable_routing.md "Scenarios".
     Pins 'x y r' (m, bench frame; numbered by increasing x from 1). -->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="../deployment.xsd"
            name="routing_scenario_4">
  <arg name="pins" default="-0.10 -0.05 0.015  0.08 -0.05 0.02" doc="bench: the pins 'x y r' (m)"/>
  <arg name="expected_pins" default="2" doc="localizer: the pins the user placed"/>
  <arg name="contacts" default="1:cw:45 2:cw:120" doc="the task"/>
  <include file="routing_chain.xml" pass_all_args="true"/>
</deployment>
