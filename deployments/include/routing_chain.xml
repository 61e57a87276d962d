<?xml version="1.0" encoding="UTF-8"?>
<!--
  The cable-routing chain (seed 001 ch. 6), included by the scenario files
  (routing_scenario_<N>.xml, routing_scenario_random.xml), which set the pins and the task and
  pass every arg on. Wiring contract and figures: docs/cable_routing.md.

    cable_bench (elastica with pins + F's sliding jaw, camera with pins and ArUco plate; clock master)
      -> fixture_localizer (routing/view) -> cable_routing (routing/plan) -> routing_executor
      -> dlo/command + routing/jaw -> bench;  routing_executor -> routing/replan -> cable_routing;
    routing_metrics scores truth/routing/state against the task (contacts, task_seed).
-->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="../deployment.xsd"
            name="cable_routing_chain">
  <arg name="seed" default="1" doc="bench texture and sensor noise; scenario:=random also the pins and the task"/>
  <arg name="pins" default="" doc="bench: flat list 'x y r' per pin (m), set by the scenario; the chain never sees it"/>
  <arg name="random_pins" default="false" doc="bench: draw 1-3 pins at reachable positions from seed instead of pins"/>
  <arg name="expected_pins" default="0" doc="localizer: how many pins the user placed (fewer seen: PIN_OCCLUDED); -1: any number >= 1"/>
  <arg name="contacts" default="" doc="the task: 'pin:side:wrap_deg ...' in order (pins numbered by increasing x from 1; side ccw|cw), or random"/>
  <arg name="task_seed" default="$(arg seed)" doc="contacts:=random: the task's seed"/>
  <arg name="cable_length" default="0.43" doc="bench: the TRUE active cable length between F and M at the start, m (the chain never sees it)"/>
  <arg name="cable_total_length" default="0.75" doc="bench: the TRUE whole cable, m (what F can let out)"/>
  <arg name="cable_length_estimate" default="0.8" doc="planner: the user's estimate of the whole cable, m"/>
  <arg name="left_start" default="-0.25 0.0 0.0" doc="bench: F's pose 'x y theta' (m m rad)"/>
  <arg name="right_start" default="0.175 0.0 0.0" doc="bench: M's start pose 'x y theta'"/>
  <arg name="bending_stiffness" default="1e-5" doc="bench: the routing cable's EI, N m^2 (a soft braided cable: its bending length sqrt(EI/T) = 3.2 mm at the pull's 1 N is ~1/5 of the pins' 15.8-23.8 mm contact radius, so it conforms to a pin and its contact arc is the turn the planner plans; the shape-servo cable's 2e-3 has 0.1 m at 0.2 N and wrapped a 15 mm pin with a point contact)"/>
  <arg name="jaw_friction" default="1.0" doc="bench: friction force of F's open jaw, N: the tension a release+pull leaves in the cable"/>
  <arg name="pin_friction" default="0.0" doc="bench: Coulomb coefficient at the pins (0: frictionless)"/>
  <arg name="physics_rate" default="25" doc="bench: physics steps per second (quasi-static elastica with pins, one warm-started solve per step; 25 Hz: M moves at most 2 mm per step, and the contact solve keeps up with rtf ~1 on the loaded 2-core machine where 100 Hz ran at rtf 0.04 with solver failures)"/>
  <arg name="frame_rate" default="10" doc="bench: camera frame rate, Hz (the executor verifies on frames; 10 Hz keeps rtf 2 on 2 cores)"/>
  <arg name="max_replans" default="2" doc="executor: re-plans per contact before FAILED"/>
  <arg name="wrap_tolerance_deg" default="15" doc="executor (verification) and scorer (success): |wrap - nominal| <= this"/>
  <arg name="time_budget" default="1.0" doc="planner: OMPL time budget per contact, s wall"/>
  <arg name="max_duration" default="120" doc="routing_metrics: score as failed after this long (sim s; one contact's four primitives ran in ~10 s)"/>
  <arg name="scene_file" default="" doc="routing_metrics: CSV of pins, true cable before/after and planned paths (routing_eval figures); empty: none"/>
  <arg name="pin_height" default="0.012" doc="bench and localizer: the pins' height above the table, m (the fixtures' specification, like the plate's): 12 mm, 1.5 cable diameters; 30 mm pins hid the cable wrapped on their far side from the camera (docs/cable_routing.md)"/>
  <arg name="faults" default="" doc="bench: garbage frames (black, blank, no_cable, two_cables, crossing_cable); empty: none"/>
  <arg name="fault_start" default="5" doc="bench: first fault window, s after activation"/>
  <arg name="fault_duration" default="0.5" doc="bench: length of each fault window, s"/>

  <component name="bench" type="cable_bench">
    <param name="seed" value="$(arg seed)"/>
    <param name="draw_target" value="false"/>
    <param name="cable_length" value="$(arg cable_length)"/>
    <param name="cable_total_length" value="$(arg cable_total_length)"/>
    <param name="left_start" value="$(arg left_start)"/>
    <param name="right_start" value="$(arg right_start)"/>
    <param name="pins" value="$(arg pins)"/>
    <param name="pin_height" value="$(arg pin_height)"/>
    <param name="random_pins" value="$(arg random_pins)"/>
    <param name="bending_stiffness" value="$(arg bending_stiffness)"/>
    <param name="jaw_friction" value="$(arg jaw_friction)"/>
    <param name="pin_friction" value="$(arg pin_friction)"/>
    <param name="physics_rate" value="$(arg physics_rate)"/>
    <param name="frame_rate" value="$(arg frame_rate)"/>
    <param name="faults" value="$(arg faults)"/>
    <param name="fault_start" value="$(arg fault_start)"/>
    <param name="fault_duration" value="$(arg fault_duration)"/>
    <port name="command" topic="dlo/command" qos="reliable"/>
    <port name="jaw" topic="routing/jaw" qos="reliable"/>
    <port name="state" topic="dlo/gripper_state" qos="reliable"/>
    <port name="image" topic="camera/image" qos="large"/>
    <port name="truth_routing" topic="truth/routing/state" qos="reliable"/>
  </component>

  <component name="localizer" type="fixture_localizer" after="bench">
    <param name="expected_pins" value="$(arg expected_pins)"/>
    <param name="pin_height" value="$(arg pin_height)"/>
    <port name="image" topic="camera/image" qos="large"/>
    <port name="gripper_state" topic="dlo/gripper_state" qos="reliable"/>
    <port name="view" topic="routing/view" qos="reliable"/>
  </component>

  <component name="planner" type="cable_routing" after="bench">
    <param name="contacts" value="$(arg contacts)"/>
    <param name="task_seed" value="$(arg task_seed)"/>
    <param name="cable_length_estimate" value="$(arg cable_length_estimate)"/>
    <param name="planning_time_budget" value="$(arg time_budget)"/>
    <port name="view" topic="routing/view" qos="reliable"/>
    <port name="gripper_state" topic="dlo/gripper_state" qos="reliable"/>
    <port name="replan" topic="routing/replan" qos="reliable"/>
    <port name="plan" topic="routing/plan" qos="latched"/>
  </component>

  <component name="metrics" type="routing_metrics" after="bench">
    <param name="contacts" value="$(arg contacts)"/>
    <param name="task_seed" value="$(arg task_seed)"/>
    <param name="wrap_tolerance_deg" value="$(arg wrap_tolerance_deg)"/>
    <param name="max_duration" value="$(arg max_duration)"/>
    <param name="scene_file" value="$(arg scene_file)"/>
    <port name="truth" topic="truth/routing/state" qos="reliable"/>
    <port name="status" topic="routing/status" qos="reliable"/>
    <port name="plan" topic="routing/plan" qos="latched"/>
  </component>

  <!-- Starts last: the chain (and the scorer) is active before the first command goes out. -->
  <component name="executor" type="routing_executor" after="localizer planner metrics">
    <param name="contacts" value="$(arg contacts)"/>
    <param name="task_seed" value="$(arg task_seed)"/>
    <param name="max_replans" value="$(arg max_replans)"/>
    <param name="wrap_tolerance_deg" value="$(arg wrap_tolerance_deg)"/>
    <port name="plan" topic="routing/plan" qos="latched"/>
    <port name="view" topic="routing/view" qos="reliable"/>
    <port name="gripper_state" topic="dlo/gripper_state" qos="reliable"/>
    <port name="command" topic="dlo/command" qos="reliable"/>
    <port name="jaw" topic="routing/jaw" qos="reliable"/>
    <port name="status" topic="routing/status" qos="reliable"/>
    <port name="replan" topic="routing/replan" qos="reliable"/>
  </component>
</deployment>
