<?xml version="1.0" encoding="UTF-8"?>
<!--
  The cable shape-servoing chain (seed 001 ch. 4-5), shared by dlo_shape_servo.xml (Fourier
  features by default), dlo_shape_servo_learned.xml (learned features) and
  dlo_shape_servo_target_file.xml. The args are declared here, with their defaults; the
  including files pass theirs on with pass_all_args="true" and change a default by declaring
  the arg themselves. Wiring contract: docs/dlo_shape_servo.md.

    cable_bench (elastica + camera + grippers; clock master; the including files run it on
    clock_mode lockstep by default, free or ticks selectable: README "The sim clock")
      -> camera_contours -> shape_features -> interaction_matrix -> shape_servo -> grippers;
    the bench's photograph of the target -> a second camera_contours -> dlo/target_contour;
    dlo_metrics scores the true projected centreline against the target.
-->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="../deployment.xsd"
            name="dlo_shape_servo_chain">
  <arg name="seed" default="1" doc="bench: target draw (and the servo's initialisation motions)"/>
  <arg name="features" default="fourier" doc="fourier (eqs. 4.2-4.7) or learned (ch. 5 PCA subspace)"/>
  <arg name="order" default="4" doc="Fourier order N (4N+2 features)"/>
  <arg name="fourier_basis" default="orthonormal" doc="orthonormal (default) or coefficients (eq. 4.3 as printed)"/>
  <arg name="cable_length" default="0.5" doc="bench: the TRUE cable length, m (the chain never sees it)"/>
  <arg name="cable_length_estimate" default="0.55" doc="the user's rough estimate of the cable length, m (default deliberately 10 % long; tested 20 % off either way): the chain's length scale and the servo's gripper-distance limit"/>
  <arg name="estimator" default="receding_window" doc="interaction matrix: receding_window or broyden"/>
  <arg name="window" default="10" doc="receding window M, pairs"/>
  <arg name="broyden_beta" default="0.5" doc="Broyden gain (estimator:=broyden)"/>
  <arg name="gain" default="1.0" doc="servo gain lambda"/>
  <arg name="r_max" default="0.05" doc="max scaled increment per iteration (translations / length, rad)"/>
  <arg name="termination" default="0.8" doc="servo stops at measured average shape error &lt;= this, px (0.8: margin for the ~0.1-0.2 px extraction error against the 1 px true-error target)"/>
  <arg name="max_iterations" default="150" doc="servo iterations before FAILED"/>
  <arg name="max_duration" default="600" doc="dlo_metrics: give up after this long (sim s)"/>
  <arg name="trace_file" default="" doc="dlo_metrics CSV trace (t, phase, iterations, true ASE); empty: none"/>
  <arg name="contour_file" default="" doc="dlo_metrics CSV of target/initial/per-iteration/final true contours"/>
  <arg name="draw_target" default="true" doc="bench: draw the target from seed (or target_left/right); false: the target comes from elsewhere (dlo/target_contour)"/>
  <arg name="target_left" default="" doc="bench: target from given poses, left gripper 'x y theta' (m m rad), with target_right; empty: drawn from seed"/>
  <arg name="target_right" default="" doc="bench: target from given poses, right gripper 'x y theta'"/>
  <arg name="faults" default="" doc="bench: garbage frames to inject, one window each (black, blank, no_cable, two_cables, crossing_cable); empty: none"/>
  <arg name="fault_start" default="5" doc="bench: first fault window, s after activation"/>
  <arg name="fault_duration" default="0.5" doc="bench: length of each fault window, s"/>
  <arg name="pipeline_scheduling" default="fifo:10" doc="CPU scheduling of every component (on the lockstep clock each one is on the frame-to-command path: a round waits for the slowest; seed 1 under a load of 12: 26 s wall with fifo:10 for all, 55 s with it for contours, features and servo only): fifo:P, rr:P, nice:N or inherit; real-time needs CAP_SYS_NICE (else refused, logged, default policy)"/>

  <component name="bench" type="cable_bench" scheduling="$(arg pipeline_scheduling)">
    <param name="seed" value="$(arg seed)"/>
    <param name="cable_length" value="$(arg cable_length)"/>
    <param name="draw_target" value="$(arg draw_target)"/>
    <param name="target_left" value="$(arg target_left)"/>
    <param name="target_right" value="$(arg target_right)"/>
    <param name="faults" value="$(arg faults)"/>
    <param name="fault_start" value="$(arg fault_start)"/>
    <param name="fault_duration" value="$(arg fault_duration)"/>
    <!-- The thesis's 30 ms frame period exactly: the runtime truncates 1e9 / rate to whole ns,
         and the bench's default 1000/30 Hz gives 29 999 999 ns, a frame 1 ns ahead of the
         100 Hz state and control instants (on the lockstep clock an instant of its own, 33
         more grants per sim second). 33.33333333333333 Hz is the double just below 100/3. -->
    <param name="frame_rate" value="33.33333333333333"/>
    <port name="command" topic="dlo/command" qos="reliable"/>
    <port name="state" topic="dlo/gripper_state" qos="reliable"/>
    <port name="image" topic="camera/image" qos="large"/>
    <port name="target_image" topic="camera/target_image" qos="latched"/>
    <port name="truth_target_contour" topic="truth/dlo/target_contour_px" qos="latched"/>
    <port name="truth_contour" topic="truth/dlo/contour_px" qos="reliable"/>
    <!-- F's jaw (the routing bundle's input, issue 16): nobody writes it here, the jaw stays closed. -->
    <port name="jaw" topic="routing/jaw" qos="reliable" external="true"/>
  </component>

  <!-- The target contour comes from the bench's photograph of the target shape, through the
       same extractor as the live frames (the thesis photographed the goal shape). Its first
       end is the image-left one (first_end left; the live contours then take the end nearest
       to the target's first point); its reference is its own output, so a re-sent
       photograph keeps the same first end. -->
  <component name="target_contours" type="camera_contours" after="bench" if="$(arg draw_target)"
             scheduling="$(arg pipeline_scheduling)">
    <!-- No video_source here (the frames come on the image port): its polling timer, 30 Hz by
         default, would only add instants the lockstep clock stops at (20 a sim second off the
         10 ms grid); 0.1 Hz puts it on the grid. -->
    <param name="video_rate" value="0.1"/>
    <port name="image" topic="camera/target_image" qos="latched"/>
    <port name="reference" topic="dlo/target_contour" qos="latched"/>
    <port name="contour" topic="dlo/target_contour" qos="latched"/>
  </component>

  <component name="contours" type="camera_contours" after="bench" scheduling="$(arg pipeline_scheduling)">
    <param name="video_rate" value="0.1"/>  <!-- no video_source: see target_contours -->
    <port name="image" topic="camera/image" qos="large"/>
    <port name="reference" topic="dlo/target_contour" qos="latched"/>
    <port name="contour" topic="dlo/contour" qos="reliable"/>
  </component>

  <component name="features" type="shape_features" after="bench" scheduling="$(arg pipeline_scheduling)">
    <param name="kind" value="$(arg features)"/>
    <param name="order" value="$(arg order)"/>
    <param name="fourier_basis" value="$(arg fourier_basis)"/>
    <param name="length_scale" value="$(arg cable_length_estimate)"/>
    <port name="contour" topic="dlo/contour" qos="reliable"/>
    <port name="target_contour" topic="dlo/target_contour" qos="latched"/>
    <port name="gripper_state" topic="dlo/gripper_state" qos="reliable"/>
    <port name="features" topic="dlo/features" qos="reliable"/>
    <port name="target_features" topic="dlo/target_features" qos="latched"/>
  </component>

  <component name="jacobian" type="interaction_matrix" after="bench" scheduling="$(arg pipeline_scheduling)">
    <param name="method" value="$(arg estimator)"/>
    <param name="window" value="$(arg window)"/>
    <param name="broyden_beta" value="$(arg broyden_beta)"/>
    <param name="length_scale" value="$(arg cable_length_estimate)"/>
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
    <param name="length_scale" value="$(arg cable_length_estimate)"/>
    <param name="max_gripper_distance" value="$(arg cable_length_estimate)"/>
    <param name="seed" value="$(arg seed)"/>
    <port name="features" topic="dlo/features" qos="reliable"/>
    <port name="target_features" topic="dlo/target_features" qos="latched"/>
    <port name="matrix" topic="dlo/interaction_matrix" qos="reliable"/>
    <port name="gripper_state" topic="dlo/gripper_state" qos="reliable"/>
    <port name="command" topic="dlo/command" qos="reliable"/>
    <port name="status" topic="dlo/servo_status" qos="reliable"/>
  </component>

  <component name="metrics" type="dlo_metrics" after="bench" scheduling="$(arg pipeline_scheduling)">
    <param name="max_duration" value="$(arg max_duration)"/>
    <param name="trace_file" value="$(arg trace_file)"/>
    <param name="contour_file" value="$(arg contour_file)"/>
    <port name="truth_contour" topic="truth/dlo/contour_px" qos="reliable"/>
    <port name="truth_target_contour" topic="truth/dlo/target_contour_px" qos="latched"/>
    <port name="target_contour" topic="dlo/target_contour" qos="latched"/>
    <port name="status" topic="dlo/servo_status" qos="reliable"/>
  </component>
</deployment>
