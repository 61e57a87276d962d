// The `fem_deformation` executable and container module (the component: fem_deformation_component.cpp).
#include "estimation/fem_deformation/fem_deformation_component.hpp"
#include "pliant/runtime/main.hpp"

PLIANT_REGISTER_COMPONENT_FACTORY(
    "fem_deformation",
    "Co-rotational FEM estimate of the grasped foam's shape and pose from the contact wrench",
    [] { return pliant::fem::make_fem_deformation(); })
