// The `pose_servo` executable (the component: pose_servo_component.cpp).
#include "actuation/pose_servo/pose_servo_component.hpp"
#include "pliant/runtime/main.hpp"

int main(int argc, char** argv) {
  return pliant::runtime::run_component(
      argc, argv, "pose_servo",
      "Servo of one mesh pose (seed 002 eqs. 10-11): diagonal gain, limits, stop at 5 mm / 1 deg",
      [] { return pliant::pose_servo::make_pose_servo(); });
}
