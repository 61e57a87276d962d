<?xml version="1.0" encoding="UTF-8"?>
<!--
  The blind-FEM estimator of foam_sensing.xml and foam_pose_control.xml: fem_deformation on the
  shipped mesh of `object`, its material from the calibration record `material_file`
  (foam_calibration.xml) or, with material_file:='', from youngs_modulus / density (Table 2).
  Args come from the including file (pass_all_args="true"). Contracts: docs/blind_fem.md.
-->
<deployment xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="../deployment.xsd"
            name="foam_estimator">
  <arg name="object"/>
  <arg name="material_file"/>
  <arg name="youngs_modulus"/>
  <arg name="density"/>
  <arg name="load" default="seed" doc="fem_deformation: seed (force on the 3 grasp nodes) | wrench (force and torque on the hand's pad)"/>
  <arg name="grasp" default="force" doc="fem_deformation: rigid (the hand's pad translates without rotating, the force decides by how much; rigid_grasp.hpp) | force (the seed's: free grasp nodes loaded by the force, `load`)"/>
  <arg name="gravity" default="0 0 0" doc="fem_deformation: gravity in the object frame, m/s^2 (the rig holds the object z up: 0 0 -9.81); grasp rigid only"/>
  <arg name="wrench_fit" default="force" doc="fem_deformation (grasp rigid): force (the force alone decides the pad translation) | covariance (force and torque weighted by the observer's covariance, with its drift model: foam_rig.xml force_drift)"/>
  <arg name="force_correction" default="" doc="fem_deformation (grasp rigid, wrench_fit force): 3x3 row-major C, the estimator solves for C F (the calibration's pad_force_correction, docs/blind_fem.md); empty: the material_file's, if any"/>
  <arg name="torque_weight" default="0" doc="fem_deformation (grasp rigid, wrench_fit force, tare first): weight of the measured moment about the pad beside the force, 1/m^2 (it tells the bar's straight from its swayed state under an axial push, docs/blind_fem.md); 0: the force alone"/>
  <arg name="tare" default="first" doc="fem_deformation: first (the load the hand takes over from the rig at the grasp is the rest; the seed's e_zero) | none"/>

  <component name="fem" type="fem_deformation" after="bench">
    <param name="object" value="$(arg object)"/>
    <param name="material_file" value="$(arg material_file)"/>
    <param name="youngs_modulus" value="$(arg youngs_modulus)"/>
    <param name="density" value="$(arg density)"/>
    <param name="load" value="$(arg load)"/>
    <param name="tare" value="$(arg tare)"/>
    <param name="grasp" value="$(arg grasp)"/>
    <param name="gravity" value="$(arg gravity)"/>
    <param name="wrench_fit" value="$(arg wrench_fit)"/>
    <param name="force_correction" value="$(arg force_correction)"/>
    <param name="torque_weight" value="$(arg torque_weight)"/>
    <port name="contact_wrench" topic="foam/contact_wrench" qos="sensor"/>
    <port name="material" topic="foam/material" qos="latched" external="true"/>
    <port name="mesh" topic="foam/mesh" qos="sensor"/>
    <port name="pose" topic="foam/pose" qos="sensor"/>
  </component>
</deployment>
