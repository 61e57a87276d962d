// The `shape_servo` executable and container module (the component: shape_servo_component.cpp).
#include "actuation/shape_servo/shape_servo_component.hpp"
#include "pliant/runtime/main.hpp"

PLIANT_REGISTER_COMPONENT_FACTORY(
    "shape_servo",
    "Dual-arm cable shape servo: delta_r = lambda L^+ (s* - s), saturated (eqs. 4.12-4.13)",
    [] { return pliant::actuation::make_shape_servo(); })
