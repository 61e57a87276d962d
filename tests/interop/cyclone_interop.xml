<?xml version="1.0" encoding="UTF-8"?>
<!--
  The deployment tests/interop/cyclone_interop_test.cpp checks with a Cyclone DDS program
  (cyclone_peer.c): sim time with the talker as clock master (pliant/clock, a small struct),
  the talker's counter on interop/chatter (VectorStamped: a nested Header and a sequence), both
  components' pliant/status (keyed, latched, sequences), and a listener whose only writer is
  the Cyclone program (interop/from_cyclone, external): its task result (latched, a sequence of
  figures) says how many samples it counted. The QoS profiles are the shipped ones.
-->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
            xsi:noNamespaceSchemaLocation="../../deployments/deployment.xsd"
            name="$(arg name)" domain="$(arg domain)" clock="sim" clock_master="talker"
            real_time_factor="$(arg rtf)" qos_file="$(dirname)/../../deployments/profiles/pliant_qos.xml">
  <arg name="domain" default="180" doc="DDS domain (tests/interop: 180-189)"/>
  <arg name="name" default="cyclone_interop" doc="deployment name, as pliant/status carries it"/>
  <arg name="rtf" default="1" doc="real-time factor of the sim clock"/>
  <arg name="expect" default="10" doc="samples the listener counts from the Cyclone writer"/>
  <component name="talker" type="test_talker">
    <param name="rate" value="20"/>
    <port name="out" topic="interop/chatter" qos="reliable"/>
  </component>
  <component name="listener" type="test_listener">
    <param name="expect" value="$(arg expect)"/>
    <param name="timeout" value="60"/>
    <port name="in" topic="interop/from_cyclone" qos="reliable" external="true"/>
  </component>
</deployment>
