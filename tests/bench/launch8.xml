<?xml version="1.0"?>
<!-- Benchmark deployment: 8 components (4 talker/listener pairs) on wall time. -->
<deployment name="launch8" domain="$(arg domain)">
  <arg name="domain" default="185"/>
  <component name="talker1" type="test_talker"><port name="out" topic="c1"/></component>
  <component name="talker2" type="test_talker"><port name="out" topic="c2"/></component>
  <component name="talker3" type="test_talker"><port name="out" topic="c3"/></component>
  <component name="talker4" type="test_talker"><port name="out" topic="c4"/></component>
  <component name="listener1" type="test_listener"><param name="expect" value="100000"/><port name="in" topic="c1"/></component>
  <component name="listener2" type="test_listener"><param name="expect" value="100000"/><port name="in" topic="c2"/></component>
  <component name="listener3" type="test_listener"><param name="expect" value="100000"/><port name="in" topic="c3"/></component>
  <component name="listener4" type="test_listener"><param name="expect" value="100000"/><port name="in" topic="c4"/></component>
</deployment>
