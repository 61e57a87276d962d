// The `fem_deformation` executable (the component: fem_deformation_component.cpp).
#include "estimation/fem_deformation/fem_deformation_component.hpp"
#include "pliant/runtime/main.hpp"

int main(int argc, char** argv) {
  return pliant::runtime::run_component(
      argc, argv, "fem_deformation",
      "Co-rotational FEM estimate of the grasped foam's shape and pose from the contact wrench",
      [] { return pliant::fem::make_fem_deformation(); });
}
