<?xml version="1.0" encoding="UTF-8"?>
<!--
  The needle insertion chain, shared by needle_insertion.xml (PVC phantom, Table 6.1) and
  needle_insertion_liver.xml (bovine liver, Table 6.2). Every arg comes from the including
  file (pass_all_args="true"); see those for their meaning. Wiring contract: docs/needle_insertion.md.
-->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="../deployment.xsd"
            name="needle_insertion_chain">
  <arg name="domain"/>
  <arg name="target"/>
  <arg name="seed"/>
  <arg name="noise"/>
  <arg name="ekf_noise"/>
  <arg name="curvature_file"/>
  <arg name="curvature"/>
  <arg name="radius_mean"/>
  <arg name="radius_sd"/>
  <arg name="curvature_profile"/>
  <arg name="variant"/>
  <arg name="poles"/>
  <arg name="stop_window"/>
  <arg name="stop_hysteresis"/>
  <arg name="speed"/>
  <arg name="process_noise"/>
  <arg name="coil_offset"/>
  <arg name="ekf_curvature_state"/>
  <arg name="entry_angles"/>
  <arg name="entry_in_tracker"/>
  <arg name="registration_file"/>
  <arg name="trace_file"/>
  <arg name="max_duration"/>

  <component name="bench" type="needle_bench">
    <param name="seed" value="$(arg seed)"/>
    <param name="noise_profile" value="$(arg noise)"/>
    <param name="radius_mean" value="$(arg radius_mean)"/>
    <param name="radius_sd" value="$(arg radius_sd)"/>
    <param name="curvature_profile" value="$(arg curvature_profile)"/>
    <param name="coil_offset" value="$(arg coil_offset)"/>
    <param name="entry_angles" value="$(arg entry_angles)"/>
    <param name="entry_in_tracker" value="$(arg entry_in_tracker)"/>
    <param name="tracker_device" value="/tmp/pliant-aurora-$(arg domain)"/>
    <port name="command" topic="needle/command" qos="reliable"/>
    <port name="unit_state" topic="needle/unit_state" qos="reliable"/>
    <port name="truth_state" topic="truth/needle/state" qos="sensor"/>
    <port name="truth_curvature" topic="truth/needle/curvature" qos="latched"/>
  </component>

  <!-- The bench creates the pty: start the driver once the bench is active. A crashed driver
       is restarted (the emulator accepts a new INIT session). -->
  <component name="tracker" type="magnetic_tracker" after="bench"
             respawn="true" respawn_delay="0.5" max_retries="3">
    <param name="device" value="/tmp/pliant-aurora-$(arg domain)"/>
    <param name="tool_handle" value="0A"/>
    <param name="registration_file" value="$(arg registration_file)"/>
    <param name="tip_offset" value="$(arg coil_offset)"/>
    <port name="measurement" topic="tracker/measurement" qos="sensor"/>
  </component>

  <component name="ekf" type="needle_ekf" after="bench">
    <param name="curvature" value="$(arg curvature)"/>
    <param name="curvature_file" value="$(arg curvature_file)"/>
    <param name="noise_profile" value="$(arg ekf_noise)"/>
    <param name="process_noise" value="$(arg process_noise)"/>
    <param name="coil_offset" value="$(arg coil_offset)"/>
    <param name="curvature_state" value="$(arg ekf_curvature_state)"/>
    <port name="measurement" topic="tracker/measurement" qos="sensor"/>
    <port name="unit_state" topic="needle/unit_state" qos="reliable"/>
    <port name="state" topic="needle/state" qos="sensor"/>
  </component>

  <component name="steering" type="needle_steering" after="ekf tracker">
    <param name="target" value="$(arg target)"/>
    <param name="curvature" value="$(arg curvature)"/>
    <param name="curvature_file" value="$(arg curvature_file)"/>
    <param name="variant" value="$(arg variant)"/>
    <param name="poles" value="$(arg poles)"/>
    <param name="stop_window" value="$(arg stop_window)"/>
    <param name="stop_hysteresis" value="$(arg stop_hysteresis)"/>
    <param name="insertion_speed" value="$(arg speed)"/>
    <param name="max_insertion_speed" value="0.01"/>
    <port name="state" topic="needle/state" qos="sensor"/>
    <port name="unit_state" topic="needle/unit_state" qos="reliable"/>
    <port name="command" topic="needle/command" qos="reliable"/>
    <port name="status" topic="needle/steering_status" qos="reliable"/>
  </component>

  <component name="metrics" type="needle_metrics" after="bench">
    <param name="mode" value="insertion"/>
    <param name="target" value="$(arg target)"/>
    <param name="trace_file" value="$(arg trace_file)"/>
    <param name="max_duration" value="$(arg max_duration)"/>
    <port name="truth_state" topic="truth/needle/state" qos="sensor"/>
    <port name="state" topic="needle/state" qos="sensor"/>
    <port name="status" topic="needle/steering_status" qos="reliable"/>
    <port name="unit_state" topic="needle/unit_state" qos="reliable"/>
    <!-- no curvature_fit in this task: the identified curvature comes from a calibration run -->
    <port name="curvature" topic="needle/curvature" qos="latched" external="true"/>
    <port name="truth_curvature" topic="truth/needle/curvature" qos="latched"/>
    <port name="measurement" topic="tracker/measurement" qos="sensor"/>
  </component>
</deployment>
