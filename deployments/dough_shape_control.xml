<?xml version="1.0" encoding="UTF-8"?>
<!--
  Shape control of a dough disc by n planar two-link arms (seed 000 ch. II-IV, simulation set 1
  and task 2). Modelling choices and measured figures: docs/dough.md.

    dough_bench (145-mass three-element disc + n arms; clock master)
      -> dough/encoders (one frame, every arm's joints)
      -> contact_planner (sigma_i: foot points of the initial contacts on the target; latched)
      -> arm<i>/controller x n (each its own arm's joints and sigma_i; no talk between them;
         one container process by default, container:=false: a process each; planner, observer
         and metrics share a second container, services)
      -> dough/torque (one sample per arm) -> dough_bench;
    dough_metrics scores the true shape (truth/dough/shape) against c(sigma_i) and counts the
    holds from the bench's drive status (dough/drive_status, 10 Hz; not the n torque streams);
    dough_bench's overhead camera -> dough/image -> shape_observer (contour, area, eq. 4.41
    through the camera's specification) -> dough/observed_dissimilarity -> dough_metrics
    (dissimilarity_mm true and measured). The controllers do not use the camera.

  pliant launch deployments/dough_shape_control.xml contacts:=36 target:=diamond
  pliant launch deployments/dough_shape_control.xml plant:=perturbed robust:=on contacts:=36
  The result line carries rms_contact_error_mm, area_error_m2, dissimilarity_mm, peak_force_N,
  duration_s, time_to_tolerance_s, held_commands, dissimilarity_measured_mm,
  image_dissimilarity_error_mm, image_area_error_m2, observed_frames.
-->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="deployment.xsd"
            name="dough_shape_control" domain="$(arg domain)" clock="sim" real_time_factor="$(arg rtf)"
            clock_master="bench" clock_mode="$(arg clock_mode)" qos_file="$(dirname)/profiles/pliant_qos.xml">
  <arg name="domain" default="$(env PLIANT_DOMAIN 0)" doc="DDS domain: $PLIANT_DOMAIN, else 0"/>
  <arg name="target" default="ellipse" doc="target curve: ellipse (a 0.05, b 0.032 m), diamond (B-spline, vertices at 0.05 m) or file"/>
  <arg name="target_file" default="" doc="target = file: closed contour, 'x y' (m) per line, last point = first"/>
  <arg name="contacts" default="12" doc="number of arms: 12, 18, 24 or 36 (cases I-IV); any divisor of 72"/>
  <arg name="planner" default="optimisation" doc="optimisation (ch. III, fixed sigma_i) or estimation (ch. IV, sigma estimator with a null-space anchor, docs/dough.md)"/>
  <arg name="robust" default="off" doc="robust term Delta v (eq. 3.25): on or off"/>
  <arg name="plant" default="nominal" doc="dough: nominal (set 1) or perturbed (task 2: m, k1, c1 +25 %, c2 = 9000 N s/m)"/>
  <arg name="seed" default="1" doc="bench randomness: the arms' true link masses around their specification"/>
  <arg name="duration" default="200" doc="sim time scored, s (ch. III: 200 s)"/>
  <arg name="tolerance_mm" default="0.1" doc="success: final RMS contact error <= this, mm"/>
  <arg name="rtf" default="5" doc="real-time factor of the sim clock"/>
  <arg name="clock_mode" default="lockstep" doc="sim clock mode: lockstep (no controller lags its frame: the loop needs it, docs/dough.md) or free"/>
  <arg name="control_rate" default="100" doc="encoder frame rate, Hz: the controllers run on each frame (Delta v is tuned for 100)"/>
  <arg name="container" default="true" doc="true: the n controllers share one process (a container); false: one process each"/>
  <arg name="max_age" default="0.2" doc="controllers: encoder frames older than this (sim s) are stale, zero torque"/>
  <arg name="g_observer" default="0.5" doc="controllers: G^ momentum observer bandwidth, 1/s; 0: G^ = 0, a controller with no model of the dough's force (task 2 as the seed states it: docs/dough.md)"/>
  <arg name="camera" default="true" doc="true: the overhead camera and the shape observer (dissimilarity_measured_mm); false: neither (the bench renders no frame without a reader)"/>
  <arg name="camera_rate" default="5" doc="overhead camera frame rate, Hz (sim)"/>
  <arg name="camera_latency" default="0.1" doc="overhead camera: exposure to delivery, s (sim), shorter than 1/camera_rate (camera_rate:=10 or more needs a shorter one, the bench refuses to configure otherwise); &gt; 0: the frame is rendered meanwhile on a thread of its own, off the lockstep rounds; 0: rendered and delivered in the exposure instant's round. The same figures either way while camera_latency + 1/20 s &lt; 1/camera_rate (observer_threaded); with observer_threaded the deployment's default since 2026-12-21 18:10 (idle: rtf 7.6-7.8 against 5.4-6.5 both off, docs/dough.md Speed)"/>
  <arg name="observer_threaded" default="true" doc="shape observer: true: each frame processed on a thread of its own, its outputs written at the next 20 Hz instant after the frame arrived (off the lockstep rounds; same figures); false: in the round that delivers the frame (docs/dough.md Speed)"/>

  <component name="bench" type="dough_bench">
    <param name="arms" value="$(arg contacts)"/>
    <param name="plant" value="$(arg plant)"/>
    <param name="encoder_rate" value="$(arg control_rate)"/>
    <param name="seed" value="$(arg seed)"/>
    <port name="torque" topic="dough/torque" qos="command_stream"/>
    <port name="encoders" topic="dough/encoders" qos="sensor"/>
    <param name="camera_rate" value="$(arg camera_rate)"/>
    <param name="camera_latency" value="$(arg camera_latency)"/>
    <port name="truth_shape" topic="truth/dough/shape" qos="sensor"/>
    <port name="drive_status" topic="dough/drive_status" qos="sensor"/>
    <port name="image" topic="dough/image" qos="large"/>
  </component>

  <!-- Observer, planner and scorer share one process (no respawn, as before): every process is
       a lockstep participant the clock master waits for in every round (3.6 rounds per 10 ms
       instant), so three processes that mostly have nothing to do cost more than their work;
       in one container the container's clock hub answers for the members that have nothing
       to do without waking them (docs/dough.md "Speed"). -->
  <container name="services"/>

  <!-- The overhead camera's frames -> the measured boundary (the camera's specification:
       1024 x 768, f 1400 px, 0.5 m above the table, straight down; the rig's own mounting is
       the bench's business). -->
  <component name="observer" type="shape_observer" after="bench" if="$(arg camera)" process="services">
    <param name="target" value="$(arg target)"/>
    <param name="target_file" value="$(arg target_file)"/>
    <param name="threaded" value="$(arg observer_threaded)"/>
    <param name="publish_rate" value="20"/>
    <port name="image" topic="dough/image" qos="large"/>
    <port name="shape" topic="dough/observed_shape" qos="sensor"/>
    <port name="dissimilarity" topic="dough/observed_dissimilarity" qos="sensor"/>
  </component>

  <component name="planner" type="contact_planner" after="bench" process="services">
    <param name="arms" value="$(arg contacts)"/>
    <param name="target" value="$(arg target)"/>
    <param name="target_file" value="$(arg target_file)"/>
    <port name="encoders" topic="dough/encoders" qos="sensor"/>
    <port name="targets" topic="dough/contact_targets" qos="latched"/>
  </component>

  <!-- The n controllers, declared once (include/dough_controllers.xml): in one container
       process (container:=true) or one process each. -->
  <container name="controllers" if="$(arg container)" respawn="true" respawn_delay="0.5" max_retries="3">
    <include file="$(dirname)/include/dough_controllers.xml">
    <arg name="contacts" value="$(arg contacts)"/>
    <arg name="robust" value="$(arg robust)"/>
    <arg name="planner" value="$(arg planner)"/>
    <arg name="target" value="$(arg target)"/>
    <arg name="target_file" value="$(arg target_file)"/>
    <arg name="max_age" value="$(arg max_age)"/>
    <arg name="g_observer" value="$(arg g_observer)"/>
    </include>
  </container>
  <include file="$(dirname)/include/dough_controllers.xml" unless="$(arg container)">
    <arg name="contacts" value="$(arg contacts)"/>
    <arg name="robust" value="$(arg robust)"/>
    <arg name="planner" value="$(arg planner)"/>
    <arg name="target" value="$(arg target)"/>
    <arg name="target_file" value="$(arg target_file)"/>
    <arg name="max_age" value="$(arg max_age)"/>
    <arg name="g_observer" value="$(arg g_observer)"/>
    <arg name="own_process" value="true"/>
  </include>

  <component name="metrics" type="dough_metrics" after="bench" process="services">
    <param name="target" value="$(arg target)"/>
    <param name="target_file" value="$(arg target_file)"/>
    <param name="duration" value="$(arg duration)"/>
    <param name="success_tolerance_mm" value="$(arg tolerance_mm)"/>
    <port name="truth_shape" topic="truth/dough/shape" qos="sensor"/>
    <port name="targets" topic="dough/contact_targets" qos="latched"/>
    <port name="drive_status" topic="dough/drive_status" qos="sensor"/>
    <!-- external: camera:=false has no observer -->
    <port name="observed" topic="dough/observed_dissimilarity" qos="sensor" external="true"/>
  </component>
</deployment>
