<?xml version="1.0" encoding="UTF-8"?>
<!-- Cable routing scenario 7 (three contacts: the mirror zig-zag, over pin 1, under pin 2, over pin 3, a wide last wrap). Layout, task and start: docs/cable_routing.md "Scenarios".
     Pins 'x y r' (m, bench frame; numbered by increasing x from 1). M grasps the cable at the length contact 1 needs (seed
     Fig. 6.10: the initial pose follows from the contacts); the rest is let out through F by the pulls. -->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="../deployment.xsd"
            name="routing_scenario_7">
  <arg name="pins" default="-0.14 -0.05 0.015  -0.02 -0.13 0.015  0.11 -0.06 0.015" doc="bench: the pins 'x y r' (m)"/>
  <arg name="expected_pins" default="3" doc="localizer: the pins the user placed"/>
  <arg name="contacts" default="1:cw:54 2:ccw:112 3:cw:120" doc="the task"/>
  <arg name="cable_length" default="0.215" doc="bench: the active length at the start (M's grasp), m"/>
  <arg name="right_start" default="-0.040 0.0 0.0" doc="bench: M's start pose"/>
  <include file="routing_chain.xml" pass_all_args="true"/>
</deployment>
