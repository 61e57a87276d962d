<?xml version="1.0" encoding="UTF-8"?>
<!-- Cable routing scenario 4 (two contacts on the same side: over pin 1 and on round pin 2, a hook down and back). Layout, task and start: docs/cable_routing.md "Scenarios".
     Pins 'x y r' (m, bench frame; numbered by increasing x from 1). M grasps the cable at the length contact 1 needs (seed
     Fig. 6.10: the initial pose follows from the contacts); the rest is let out through F by the pulls. -->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="../deployment.xsd"
            name="routing_scenario_4">
  <arg name="pins" default="-0.12 -0.04 0.015  -0.07 -0.16 0.02" doc="bench: the pins 'x y r' (m)"/>
  <arg name="expected_pins" default="2" doc="localizer: the pins the user placed"/>
  <arg name="contacts" default="1:cw:40 2:cw:100" doc="the task"/>
  <arg name="cable_length" default="0.235" doc="bench: the active length at the start (M's grasp), m"/>
  <arg name="right_start" default="-0.020 0.0 0.0" doc="bench: M's start pose"/>
  <include file="routing_chain.xml" pass_all_args="true"/>
</deployment>
