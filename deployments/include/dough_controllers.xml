<?xml version="1.0" encoding="UTF-8"?>
<!--
  The n replicated shape controllers of deployments/dough_shape_control.xml, declared once; the
  deployment includes this file either inside a <container> (one process for all of them) or
  not (one process each). docs/dough.md.
-->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="../deployment.xsd"
            name="dough_controllers">
  <arg name="contacts" default="12" doc="number of arms"/>
  <arg name="robust" default="off" doc="robust term Delta v: on or off"/>
  <arg name="planner" default="optimisation" doc="optimisation or estimation"/>
  <arg name="target" default="ellipse" doc="target curve (planner = estimation)"/>
  <arg name="target_file" default="" doc="target = file: the contour"/>
  <arg name="max_age" default="0.2" doc="encoder frames older than this (sim s) are stale"/>
  <arg name="g_observer" default="0.5" doc="bandwidth of each controller's G^ momentum observer, 1/s; 0: G^ = 0 (the pick-and-place: it would cancel the gripper's closing force, docs/dough.md)"/>
  <arg name="own_process" default="false" doc="true: each controller is its own process, respawned when it dies (0.5 s, 3 retries); false: they run in the includer's container, whose policy applies"/>
  <!-- Two declarations of the same controller: a container member may not carry a respawn
       policy (the container's applies), a process of its own should. Keep them identical
       but for respawn. -->
  <repeat count="$(arg contacts)" index="i">
    <group ns="arm$(index i)">
      <component name="controller" type="shape_controller" after="/bench" unless="$(arg own_process)">
        <param name="index" value="$(index i)"/>
        <param name="arms" value="$(arg contacts)"/>
        <param name="robust" value="$(arg robust)"/>
        <param name="planner" value="$(arg planner)"/>
        <param name="max_age" value="$(arg max_age)"/>
        <param name="g_observer" value="$(arg g_observer)"/>
        <param name="target" value="$(arg target)"/>
        <param name="target_file" value="$(arg target_file)"/>
        <port name="encoders" topic="/dough/encoders" qos="sensor"/>
        <port name="targets" topic="/dough/contact_targets" qos="latched"/>
        <port name="torque" topic="/dough/torque" qos="command_stream"/>
      </component>
      <component name="controller" type="shape_controller" after="/bench" if="$(arg own_process)"
                 respawn="true" respawn_delay="0.5" max_retries="3">
        <param name="index" value="$(index i)"/>
        <param name="arms" value="$(arg contacts)"/>
        <param name="robust" value="$(arg robust)"/>
        <param name="planner" value="$(arg planner)"/>
        <param name="max_age" value="$(arg max_age)"/>
        <param name="g_observer" value="$(arg g_observer)"/>
        <param name="target" value="$(arg target)"/>
        <param name="target_file" value="$(arg target_file)"/>
        <port name="encoders" topic="/dough/encoders" qos="sensor"/>
        <port name="targets" topic="/dough/contact_targets" qos="latched"/>
        <port name="torque" topic="/dough/torque" qos="command_stream"/>
      </component>
    </group>
  </repeat>
</deployment>
