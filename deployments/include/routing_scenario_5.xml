<?xml version="1.0" encoding="UTF-8"?>
<!-- Cable routing scenario 5 (two contacts: both pins above, the cable turning up at the first and back down over the second). Layout and task: docs/cable_routing.md "Scenarios".
     Pins 'x y r' (m, bench frame; numbered by increasing x from 1). -->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="../deployment.xsd"
            name="routing_scenario_5">
  <arg name="pins" default="-0.10 0.05 0.012  0.06 0.08 0.018" doc="bench: the pins 'x y r' (m)"/>
  <arg name="expected_pins" default="2" doc="localizer: the pins the user placed"/>
  <arg name="contacts" default="1:ccw:45 2:cw:60" doc="the task"/>
  <include file="routing_chain.xml" pass_all_args="true"/>
</deployment>
