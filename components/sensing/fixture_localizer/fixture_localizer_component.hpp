#pragma once
// The `fixture_localizer` component (fixture_localizer_component.cpp; README.md). A factory so
// the executable and the in-process test construct the same class.
#include <memory>

#include "pliant/runtime/component.hpp"

namespace pliant::sensing {

std::unique_ptr<runtime::Component> make_fixture_localizer();

}  // namespace pliant::sensing
