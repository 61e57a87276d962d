// The `pose_servo` executable and container module (the component: pose_servo_component.cpp).
#include "actuation/pose_servo/pose_servo_component.hpp"
#include "pliant/runtime/main.hpp"

PLIANT_REGISTER_COMPONENT_FACTORY(
    "pose_servo",
    "Servo of one mesh pose (seed 002 eqs. 10-11): diagonal gain, limits, stop at 5 mm / 1 deg",
    [] { return pliant::pose_servo::make_pose_servo(); })
