<?xml version="1.0" encoding="UTF-8"?>
<!-- Cable routing scenario 2 (one contact: a larger pin below the cable, wrapped clockwise most of a half turn). Layout and task: docs/cable_routing.md "Scenarios".
     Pins 'x y r' (m, bench frame; numbered by increasing x from 1). -->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="../deployment.xsd"
            name="routing_scenario_2">
  <arg name="pins" default="0.05 -0.06 0.02" doc="bench: the pins 'x y r' (m)"/>
  <arg name="expected_pins" default="1" doc="localizer: the pins the user placed"/>
  <arg name="contacts" default="1:cw:150" doc="the task"/>
  <include file="routing_chain.xml" pass_all_args="true"/>
</deployment>
