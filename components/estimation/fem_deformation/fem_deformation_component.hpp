#pragma once
// The `fem_deformation` component (fem_deformation_component.cpp; ports and parameters:
// docs/blind_fem.md). A factory so the executable and in-process tests construct the same class.
#include <memory>

#include "pliant/runtime/component.hpp"

namespace pliant::fem {

std::unique_ptr<runtime::Component> make_fem_deformation();

}  // namespace pliant::fem
