<?xml version="1.0" encoding="UTF-8"?>
<!--
  dough_pick_place.xml shape_control:=off: no shape controllers; the fingers carry only the
  gripper's closing force (the bench's grip_force). docs/dough.md.
-->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="../deployment.xsd"
            name="dough_pick_place_shape_off">
  <arg name="robust" default="on" doc="unused without shape control"/>
  <arg name="max_age" default="0.2" doc="unused without shape control"/>
</deployment>
