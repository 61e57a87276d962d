<?xml version="1.0" encoding="UTF-8"?>
<!-- Cable routing scenario 7 (three contacts: the mirror zig-zag, ending with a wide wrap). Layout and task: docs/cable_routing.md "Scenarios".
     Pins 'x y r' (m, bench frame; numbered by increasing x from 1). -->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="../deployment.xsd"
            name="routing_scenario_7">
  <arg name="pins" default="-0.12 -0.05 0.015  0.00 0.06 0.015  0.13 -0.04 0.015" doc="bench: the pins 'x y r' (m)"/>
  <arg name="expected_pins" default="3" doc="localizer: the pins the user placed"/>
  <arg name="contacts" default="1:cw:45 2:ccw:60 3:cw:120" doc="the task"/>
  <include file="routing_chain.xml" pass_all_args="true"/>
</deployment>
