// The `shape_controller` executable and container module (the class: shape_controller_component.hpp).
#include "actuation/shape_controller/shape_controller_component.hpp"
#include "pliant/runtime/main.hpp"

PLIANT_REGISTER_COMPONENT(pliant::shape_controller::ShapeControllerComponent, "shape_controller",
                          "One arm's decentralised shape controller: computed-torque PD (+ robust Delta v, or the ch. IV sigma estimator)")
