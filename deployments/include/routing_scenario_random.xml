<?xml version="1.0" encoding="UTF-8"?>
<!-- Cable routing, random scenario: the bench draws 1-3 pins at reachable positions from `seed`
     (random_pins) and the task is the planner library's shared random draw from the same seed
     (draw_random_task(task_seed, pin count); the planner, the executor and the scorer each draw
     it from the pins they know). The localizer is not told how many pins there are
     (expected_pins -1: it finds any number, at least 1, and then expects that count). -->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="../deployment.xsd"
            name="routing_scenario_random">
  <arg name="random_pins" default="true" doc="bench: draw the pins from seed"/>
  <arg name="expected_pins" default="-1" doc="localizer: any number of pins (the first search's count is then expected)"/>
  <arg name="contacts" default="random" doc="the task: drawn from task_seed (= seed)"/>
  <include file="routing_chain.xml" pass_all_args="true"/>
</deployment>
