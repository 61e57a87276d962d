// The `fixture_localizer` executable and container module (the component:
// fixture_localizer_component.cpp). PLIANT_REGISTER_COMPONENT's two entry points, built on the
// factory the in-process test uses.
#include "pliant/runtime/main.hpp"
#include "sensing/fixture_localizer/fixture_localizer_component.hpp"

namespace {
constexpr const char* kType = "fixture_localizer";
constexpr const char* kDescription =
    "Pins, cable and cable-pin contacts (bench m) from the routing bench's camera (seed 001 §6.8)";
}  // namespace

int main(int argc, char** argv) {
  return pliant::runtime::run_component(argc, argv, kType, kDescription,
                                        [] { return pliant::sensing::make_fixture_localizer(); });
}

extern "C" const ::pliant::runtime::ComponentModule* pliant_component_module() {
  static const ::pliant::runtime::ComponentModule module{
      ::pliant::runtime::kComponentModuleAbi, kType, kDescription,
      [](int argc, char** argv, ::pliant::runtime::ContainedRun* run) {
        return ::pliant::runtime::run_contained_component(
            argc, argv, kType, kDescription, [] { return pliant::sensing::make_fixture_localizer(); }, *run);
      }};
  return &module;
}
