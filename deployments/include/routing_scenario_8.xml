<?xml version="1.0" encoding="UTF-8"?>
<!-- Cable routing scenario 8 (three contacts: two pins above, rising, then a larger one far below). Layout and task: docs/cable_routing.md "Scenarios".
     Pins 'x y r' (m, bench frame; numbered by increasing x from 1). -->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="../deployment.xsd"
            name="routing_scenario_8">
  <arg name="pins" default="-0.10 0.05 0.015  0.03 0.11 0.015  0.13 -0.12 0.02" doc="bench: the pins 'x y r' (m)"/>
  <arg name="expected_pins" default="3" doc="localizer: the pins the user placed"/>
  <arg name="contacts" default="1:ccw:30 2:cw:45 3:cw:90" doc="the task"/>
  <include file="routing_chain.xml" pass_all_args="true"/>
</deployment>
