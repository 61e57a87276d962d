// A container module that claims another runtime build (build_id.hpp): what a component built
// against an older pliant looks like to pliant_container, which must refuse it with an error
// naming both ids instead of sharing its process-wide objects with it.
#include "pliant/runtime/container.hpp"

extern "C" const ::pliant::runtime::ComponentModule* pliant_component_module() {
  static const ::pliant::runtime::ComponentModule module{
      ::pliant::runtime::kComponentModuleAbi, "stale_runtime_module", "built against another runtime",
      [](int, char**, ::pliant::runtime::ContainedRun*) { return 0; }, "0000000000000000"};
  return &module;
}
