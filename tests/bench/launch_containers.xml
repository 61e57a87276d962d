<?xml version="1.0"?>
<!-- Benchmark deployment (tests/bench/launch_bench.cpp, containers mode): `containers`
     pliant_container processes, each with `pairs` talker/listener pairs (2 * pairs components
     on one participant), on wall time, each pair on its own topic. The listeners never finish:
     the bench stops the launch once it reports every component active. -->
<deployment name="launch_containers" domain="$(arg domain)">
  <arg name="domain" default="41" doc="DDS domain"/>
  <arg name="containers" default="4" doc="containers"/>
  <arg name="pairs" default="5" doc="talker/listener pairs per container"/>
  <repeat count="$(arg containers)" index="k">
    <container name="box_$(index k)">
      <repeat count="$(arg pairs)" index="i">
        <component name="talker_$(index k)_$(index i)" type="test_talker">
          <port name="out" topic="bench/c$(index k)_$(index i)"/>
        </component>
        <component name="listener_$(index k)_$(index i)" type="test_listener">
          <param name="expect" value="100000000"/>
          <param name="timeout" value="100000"/>
          <port name="in" topic="bench/c$(index k)_$(index i)"/>
        </component>
      </repeat>
    </container>
  </repeat>
</deployment>
