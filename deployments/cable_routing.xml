<?xml version="1.0" encoding="UTF-8"?>
<!--
  Cable routing around pins (seed 001 ch. 6; Zhu et al., RA-L 2020): the cable bench with pins
  and a calibration plate -> fixture_localizer (pins, cable, contacts from the camera only) ->
  cable_routing (OMPL, the primitives per contact) -> routing_executor (M follows the paths, F
  fixed; each contact verified in the view, re-planned at most max_replans times) -> grippers;
  routing_metrics scores the bench's TRUE contacts and wraps against the task.

  pliant launch deployments/cable_routing.xml scenario:=3          (1..8: docs/cable_routing.md)
  pliant launch deployments/cable_routing.xml scenario:=random seed:=7
  The result line carries success, contacts_made / contacts, per contact k wrap_angle_deg_k,
  wrap_error_deg_k, side_ok_k, acmi_nominal_k, acmi_after_k, manipulation_time_s (sim),
  planning_ms (wall, OMPL), replans, held_frames. Design and figures: docs/cable_routing.md.
-->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="deployment.xsd"
            name="cable_routing" domain="$(arg domain)" clock="sim" real_time_factor="$(arg rtf)"
            sim_step="0.005" clock_mode="$(arg clock_mode)" clock_master="bench" qos_file="$(dirname)/profiles/pliant_qos.xml">
  <arg name="domain" default="$(env PLIANT_DOMAIN 0)" doc="DDS domain: $PLIANT_DOMAIN, else 0"/>
  <arg name="rtf" default="2" doc="real-time factor of the sim clock; on lockstep (the default) a ceiling: the run goes as fast as the chain computes, up to it (the tests pass 4)"/>
  <arg name="clock_mode" default="lockstep" doc="sim clock (clock.hpp): lockstep (default: every frame reaches the localizer and every command the bench before the next instant; scenario 3 at rtf:=4: 14.9 s wall against 15.7 s on ticks at rtf:=2, docs/cable_bench.md), free or ticks (legacy)"/>
  <arg name="scenario" default="1" doc="1..8 (the seed's eight: 1-2 one contact, 3-5 two, 6-8 three) or random (with seed)"/>

  <!-- The scenario (pins, task) includes the chain; every other arg is declared there. -->
  <include file="$(dirname)/include/routing_scenario_$(arg scenario).xml" pass_all_args="true"/>
</deployment>
