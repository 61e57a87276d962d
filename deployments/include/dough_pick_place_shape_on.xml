<?xml version="1.0" encoding="UTF-8"?>
<!--
  dough_pick_place.xml shape_control:=on: the three fingers' shape controllers (PD + Delta v,
  holding sigma_i on the initial circle), one container. docs/dough.md.
-->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="../deployment.xsd"
            name="dough_pick_place_shape_on">
  <arg name="robust" default="on" doc="robust term Delta v: on or off"/>
  <arg name="max_age" default="0.2" doc="encoder frames older than this (sim s) are stale"/>
  <arg name="g_observer" default="0" doc="controllers' G^ observer bandwidth, 1/s (0: off, dough_pick_place.xml)"/>
  <container name="controllers" respawn="true" respawn_delay="0.5" max_retries="3">
    <include file="$(dirname)/dough_controllers.xml">
      <arg name="contacts" value="3"/>
      <arg name="robust" value="$(arg robust)"/>
      <arg name="max_age" value="$(arg max_age)"/>
      <arg name="g_observer" value="$(arg g_observer)"/>
    </include>
  </container>
</deployment>
