// The `fixture_localizer` executable and container module (the component:
// fixture_localizer_component.cpp), built on the factory the in-process test uses.
#include "pliant/runtime/main.hpp"
#include "sensing/fixture_localizer/fixture_localizer_component.hpp"

PLIANT_REGISTER_COMPONENT_FACTORY(
    "fixture_localizer",
    "Pins, cable and cable-pin contacts (bench m) from the routing bench's camera (seed 001 §6.8)",
    [] { return pliant::sensing::make_fixture_localizer(); })
