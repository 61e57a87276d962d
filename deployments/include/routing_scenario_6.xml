<?xml version="1.0" encoding="UTF-8"?>
<!-- Cable routing scenario 6 (three contacts: a zig-zag above, below, above). Layout and task: docs/cable_routing.md "Scenarios".
     Pins 'x y r' (m, bench frame; numbered by increasing x from 1). -->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="../deployment.xsd"
            name="routing_scenario_6">
  <arg name="pins" default="-0.12 0.05 0.015  0.00 -0.05 0.015  0.12 0.05 0.015" doc="bench: the pins 'x y r' (m)"/>
  <arg name="expected_pins" default="3" doc="localizer: the pins the user placed"/>
  <arg name="contacts" default="1:ccw:45 2:cw:60 3:ccw:90" doc="the task"/>
  <include file="routing_chain.xml" pass_all_args="true"/>
</deployment>
