<?xml version="1.0"?>
<!-- Benchmark deployment (tests/bench/launch_bench.cpp): `pairs` talker/listener pairs, 2 * pairs
     component processes on wall time, each pair on its own topic. The listeners never finish
     (expect, timeout): the bench stops the launch once it reports every component active. -->
<deployment name="launch_pairs" domain="$(arg domain)">
  <arg name="domain" default="20" doc="DDS domain"/>
  <arg name="pairs" default="4" doc="talker/listener pairs (components = 2 * pairs)"/>
  <repeat count="$(arg pairs)" index="i">
    <component name="talker_$(index i)" type="test_talker">
      <port name="out" topic="bench/c$(index i)"/>
    </component>
    <component name="listener_$(index i)" type="test_listener">
      <param name="expect" value="100000000"/>
      <param name="timeout" value="100000"/>
      <port name="in" topic="bench/c$(index i)"/>
    </component>
  </repeat>
</deployment>
