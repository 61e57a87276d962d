// The `shape_controller` executable (the component: shape_controller_component.cpp).
#include "actuation/shape_controller/shape_controller_component.hpp"
#include "pliant/runtime/main.hpp"

int main(int argc, char** argv) {
  return pliant::runtime::run_component(
      argc, argv, "shape_controller",
      "One arm's decentralised shape controller: computed-torque PD (+ robust Delta v, or the ch. IV sigma estimator)",
      [] { return pliant::shape_controller::make_shape_controller(); });
}
