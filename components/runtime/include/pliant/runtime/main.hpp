#pragma once
// Component executables: PLIANT_REGISTER_COMPONENT(Class, "type", "description") defines
// main(), which parses the runtime's command line and runs the lifecycle:
//
//   <type> --describe                      print ports, parameters, activities as JSON
//   <type> --name N [--deployment D] [--domain 0..232] [--clock wall|sim]
//          [--clock-mode lockstep|free|ticks] [--clock-master --real-time-factor R --sim-step S]
//          [--param name=value]... [--remap port=topic]... [--qos port=profile]...
//          [--qos-file profiles.xml] [--host H] [--run-id R] [--log-level debug|info|warn|error]
//          [--autostart]                   configure and activate without a launcher
//
// The process stops cleanly on SIGINT/SIGTERM within a bounded time (a second signal, or
// 5 s without completing, ends it at once).
//
// --run-id R names the launch the process belongs to (`pliant launch` passes its own): the
// status and task results carry it, and lifecycle commands and stops naming another run are
// ignored. A stop with shutdown=true addressed to this deployment ("" = any) and run ("" =
// any), published after this process started, finalizes the component and exits 0.
//
// In a container (container.hpp) the same objects run as a module: one process, one
// participant for all the container's components, status and lifecycle per component as here.
//
// Fault injection (tests of the launcher's "result lost" report): with
// PLIANT_INJECT_RESULT_WRITE_FAILURES=N the first N task-result writes count as refused by DDS;
// N >= 5 loses the result (the status message then starts with "result lost:").

#include <functional>
#include <memory>
#include <string>

#include "pliant/runtime/build_id.hpp"
#include "pliant/runtime/component.hpp"
#include "pliant/runtime/container.hpp"

namespace pliant::runtime {

using ComponentFactory = std::function<std::unique_ptr<Component>()>;

/// Runs a component process; returns the exit code (0 clean, 1 failed, 2 bad command line).
int run_component(int argc, char** argv, const std::string& type, const std::string& description,
                  const ComponentFactory& factory);

/// Runs one component inside pliant_container (container.hpp) on the container's participant:
/// the same command line, lifecycle and status as run_component, without the process-wide
/// signal handling (the container forwards its signals through `run`).
int run_contained_component(int argc, char** argv, const std::string& type, const std::string& description,
                            const ComponentFactory& factory, ContainedRun& run);

}  // namespace pliant::runtime

// main() of the executable, and the entry of the same objects linked as a container module
// (`pliant_component_module`, which pliant_container looks up): every component executable
// registers through one of these two macros, or it cannot run in a container.
//
//   PLIANT_REGISTER_COMPONENT(Class, "type", "description")        a default-constructible class
//   PLIANT_REGISTER_COMPONENT_FACTORY("type", "description", f)    f() returns the component (a
//       std::unique_ptr to it), e.g. the make_...() an in-process test constructs it with
#define PLIANT_REGISTER_COMPONENT_FACTORY(type_name, description, ...)                              \
  int main(int argc, char** argv) {                                                                \
    return ::pliant::runtime::run_component(argc, argv, type_name, description, __VA_ARGS__);      \
  }                                                                                                \
  extern "C" const ::pliant::runtime::ComponentModule* pliant_component_module() {                 \
    static const ::pliant::runtime::ComponentModule module{                                        \
        ::pliant::runtime::kComponentModuleAbi, type_name, description,                            \
        [](int argc, char** argv, ::pliant::runtime::ContainedRun* run) {                          \
          return ::pliant::runtime::run_contained_component(argc, argv, type_name, description,    \
                                                            __VA_ARGS__, *run);                    \
        },                                                                                         \
        ::pliant::runtime::kRuntimeBuildId};                                                       \
    return &module;                                                                                \
  }

#define PLIANT_REGISTER_COMPONENT(ComponentClass, type_name, description)                          \
  PLIANT_REGISTER_COMPONENT_FACTORY(type_name, description,                                        \
                                    [] { return std::make_unique<ComponentClass>(); })
