<?xml version="1.0" encoding="UTF-8"?>
<!--
  The cable shape-servoing chain (seed 001 ch. 4-5), shared by dlo_shape_servo.xml (Fourier
  features by default) and dlo_shape_servo_learned.xml (learned features). Every arg comes
  from the including file; see those for their meaning. Wiring contract: docs/dlo_shape_servo.md.

    cable_bench (elastica + camera + grippers; clock master)
      -> camera_contours -> shape_features -> interaction_matrix -> shape_servo -> grippers;
    dlo_metrics scores the true projected centreline against the target.
-->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="../deployment.xsd"
            name="dlo_shape_servo_chain">
  <arg name="seed"/>
  <arg name="features"/>
  <arg name="order"/>
  <arg name="fourier_basis"/>
  <arg name="cable_length"/>
  <arg name="estimator"/>
  <arg name="window"/>
  <arg name="broyden_beta"/>
  <arg name="gain"/>
  <arg name="r_max"/>
  <arg name="termination"/>
  <arg name="max_iterations"/>
  <arg name="max_duration"/>
  <arg name="trace_file"/>
  <arg name="contour_file"/>
  <arg name="draw_target"/>
  <arg name="target_left"/>
  <arg name="target_right"/>
  <arg name="faults"/>
  <arg name="fault_start"/>
  <arg name="fault_duration"/>
  <arg name="pipeline_scheduling"/>

  <component name="bench" type="cable_bench">
    <param name="seed" value="$(arg seed)"/>
    <param name="cable_length" value="$(arg cable_length)"/>
    <param name="draw_target" value="$(arg draw_target)"/>
    <param name="target_left" value="$(arg target_left)"/>
    <param name="target_right" value="$(arg target_right)"/>
    <param name="faults" value="$(arg faults)"/>
    <param name="fault_start" value="$(arg fault_start)"/>
    <param name="fault_duration" value="$(arg fault_duration)"/>
    <port name="command" topic="dlo/command" qos="reliable"/>
    <port name="state" topic="dlo/gripper_state" qos="reliable"/>
    <port name="image" topic="camera/image" qos="large"/>
    <port name="target_contour" topic="dlo/target_contour" qos="latched"/>
    <port name="truth_contour" topic="truth/dlo/contour_px" qos="reliable"/>
  </component>

  <component name="contours" type="camera_contours" after="bench" scheduling="$(arg pipeline_scheduling)">
    <port name="image" topic="camera/image" qos="large"/>
    <port name="reference" topic="dlo/target_contour" qos="latched"/>
    <port name="contour" topic="dlo/contour" qos="reliable"/>
  </component>

  <component name="features" type="shape_features" after="bench" scheduling="$(arg pipeline_scheduling)">
    <param name="kind" value="$(arg features)"/>
    <param name="order" value="$(arg order)"/>
    <param name="fourier_basis" value="$(arg fourier_basis)"/>
    <param name="length_scale" value="$(arg cable_length)"/>
    <port name="contour" topic="dlo/contour" qos="reliable"/>
    <port name="target_contour" topic="dlo/target_contour" qos="latched"/>
    <port name="gripper_state" topic="dlo/gripper_state" qos="reliable"/>
    <port name="features" topic="dlo/features" qos="reliable"/>
    <port name="target_features" topic="dlo/target_features" qos="latched"/>
  </component>

  <component name="jacobian" type="interaction_matrix" after="bench">
    <param name="method" value="$(arg estimator)"/>
    <param name="window" value="$(arg window)"/>
    <param name="broyden_beta" value="$(arg broyden_beta)"/>
    <param name="length_scale" value="$(arg cable_length)"/>
    <port name="features" topic="dlo/features" qos="reliable"/>
    <port name="gripper_state" topic="dlo/gripper_state" qos="reliable"/>
    <port name="matrix" topic="dlo/interaction_matrix" qos="reliable"/>
  </component>

  <!-- Starts last: the whole chain is active before the first command goes out. -->
  <component name="servo" type="shape_servo" after="contours features jacobian metrics"
             scheduling="$(arg pipeline_scheduling)">
    <param name="gain" value="$(arg gain)"/>
    <param name="r_max" value="$(arg r_max)"/>
    <param name="termination" value="$(arg termination)"/>
    <param name="max_iterations" value="$(arg max_iterations)"/>
    <param name="length_scale" value="$(arg cable_length)"/>
    <param name="max_gripper_distance" value="$(arg cable_length)"/>
    <param name="seed" value="$(arg seed)"/>
    <port name="features" topic="dlo/features" qos="reliable"/>
    <port name="target_features" topic="dlo/target_features" qos="latched"/>
    <port name="matrix" topic="dlo/interaction_matrix" qos="reliable"/>
    <port name="gripper_state" topic="dlo/gripper_state" qos="reliable"/>
    <port name="command" topic="dlo/command" qos="reliable"/>
    <port name="status" topic="dlo/servo_status" qos="reliable"/>
  </component>

  <component name="metrics" type="dlo_metrics" after="bench">
    <param name="max_duration" value="$(arg max_duration)"/>
    <param name="trace_file" value="$(arg trace_file)"/>
    <param name="contour_file" value="$(arg contour_file)"/>
    <port name="truth_contour" topic="truth/dlo/contour_px" qos="reliable"/>
    <port name="target_contour" topic="dlo/target_contour" qos="latched"/>
    <port name="status" topic="dlo/servo_status" qos="reliable"/>
  </component>
</deployment>
