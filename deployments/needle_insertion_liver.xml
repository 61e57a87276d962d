<?xml version="1.0" encoding="UTF-8"?>
<!--
  Needle insertion in bovine liver (seed 000 ch. VI, Table 6.2): the phantom chain of
  needle_insertion.xml in a softer, layered medium. The bench's curvature is weaker and
  depth-varying (radius 320 mm in the first 40 mm, 250 mm to 80 mm, 200 mm deeper; each layer
  scaled by the per-trial draw), while the controller and the filter keep one curvature,
  identified by a calibration run in the same medium (needle_calibration.xml, its header
  says how; the record is curvature_file): the model mismatch the liver trials suffered.

    needle_bench (physics truth, insertion unit, Aurora on a pty; clock master)
      -> magnetic_tracker (Aurora driver, task frame) -> needle_ekf -> needle_steering
      -> insertion unit;   needle_metrics scores the true tip against the target.

  pliant launch deployments/needle_insertion_liver.xml target:="10.3 -6.1 83.8" rtf:=40
  The result line carries tip_error_mm, estimated_error_mm, depth_mm, duration_s.
-->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="deployment.xsd"
            name="needle_insertion_liver" domain="$(arg domain)" clock="sim" real_time_factor="$(arg rtf)"
            sim_step="0.005" clock_master="bench" qos_file="$(dirname)/profiles/pliant_qos.xml">
  <arg name="domain" default="$(env PLIANT_DOMAIN 0)" doc="DDS domain: $PLIANT_DOMAIN, else 0 (also names the tracker pty)"/>
  <arg name="target" default="11.6 -6.7 95.0" doc="target tip position, task frame, mm (Table 6.2 trial 1)"/>
  <arg name="seed" default="1" doc="bench randomness: needle curvature draw (seed), tracker noise (seed + 1)"/>
  <arg name="noise" default="spec" doc="bench: tracker noise it injects, spec (1 mm / 0.5 deg) or paper (3 mm / 1.5 deg)"/>
  <arg name="ekf_noise" default="spec" doc="EKF R from a device specification: spec (Aurora 5-DOF) or paper, never from what the bench injects"/>
  <arg name="curvature_file" default="$(env PLIANT_NEEDLE_LIVER_CALIBRATION /tmp/pliant-needle-liver-calibration.txt)"
       doc="controller's and filter's curvature: the record of a calibration in the liver medium ($PLIANT_NEEDLE_LIVER_CALIBRATION, else /tmp/pliant-needle-liver-calibration.txt; needle_calibration.xml's header gives the command); empty: use curvature"/>
  <arg name="curvature" default="8.264462809917354" doc="nominal curvature, 1/m, used only with curvature_file:='' (1/0.121 m: the dissertation publishes no liver calibration, only the phantom's)"/>
  <arg name="radius_mean" default="0.25" doc="bench: mean true radius of curvature, m"/>
  <arg name="radius_sd" default="0.015" doc="bench: trial-to-trial SD of the true radius, m"/>
  <arg name="curvature_profile" default="0 0.32 0.04 0.25 0.08 0.20" doc="bench: depth-varying medium, pairs 'depth_m radius_m' (empty: uniform)"/>
  <arg name="variant" default="nominal" doc="steering law: nominal or robust"/>
  <arg name="poles" default="80 40 0.5" doc="steering poles c w0 zeta (1/m, 1/m, 1): -c and w0 at damping zeta"/>
  <arg name="stop_window" default="3" doc="steering: consecutive steps a stop condition must hold (noisy estimate)"/>
  <arg name="stop_hysteresis" default="0.002"
       doc="steering: stop when the estimated error exceeds its minimum by this, m (above the estimate's noise)"/>
  <arg name="rtf" default="5" doc="real-time factor of the sim clock"/>
  <arg name="speed" default="0.001" doc="insertion speed, m/s (paper: 1 mm/s)"/>
  <arg name="process_noise" default="1e-10 1e-10 1e-10 1e-6 1e-6 3e-6"
       doc="EKF Q diagonal (m^2/s, rad^2/s), sized for 1 mm/s; the angle terms scale with the speed"/>
  <arg name="ekf_curvature_state" default="false" doc="EKF: estimate the relative curvature error as a 7th state (consistent NEES in tools/needle_mc with process_noise:='1e-13 1e-13 1e-13 1e-10 1e-10 1e-9'; the 6-state default is the robust choice in the deployment, needle_ekf README)"/>
  <arg name="coil_offset" default="0.005" doc="5-DOF coil centre behind the tip, m: bench geometry, tracker tip offset and EKF sensor model"/>
  <arg name="entry_angles" default="3 5 5" doc="bench: needle orientation at the entry, alpha beta gamma, deg (paper ~3 5 5)"/>
  <arg name="entry_in_tracker" default="0 0 -150 180 0 0"
       doc="bench only: where the entry (task) frame really is in the tracker frame, x y z mm, roll pitch yaw deg (the chain measures it: registration_file)"/>
  <arg name="registration_file" default="$(env PLIANT_NEEDLE_REGISTRATION /tmp/pliant-needle-registration.txt)"
       doc="tracker registration: the record needle_registration.xml wrote ($PLIANT_NEEDLE_REGISTRATION, else /tmp/pliant-needle-registration.txt)"/>
  <arg name="trace_file" default="" doc="needle_metrics CSV trace (t, true/estimated tip, target, errors); empty: none"/>
  <arg name="max_duration" default="600" doc="needle_metrics: give up after this long (sim s)"/>

  <!-- Every arg above goes to the chain (it declares the ones it uses). -->
  <include file="$(dirname)/include/needle_insertion_chain.xml" pass_all_args="true"/>
</deployment>
