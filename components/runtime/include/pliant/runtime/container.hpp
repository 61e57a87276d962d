#pragma once
// Component containers: several components in one process (`pliant_container`), one DDS
// participant shared by all of them, so that samples between them take Fast DDS's
// intra-process path. The component code is the same as in its own executable.
//
// How a container gets its component types: pliant_add_component (cmake/pliant.cmake) builds
// the component's objects once and links them twice, into the executable `<type>` and into a
// loadable module `<type>.component.so` (in the build tree under build/lib/pliant/components,
// installed to <prefix>/lib/pliant/components). PLIANT_REGISTER_COMPONENT (main.hpp) defines
// main() for the executable and pliant_component_module() for the module. pliant_container
// dlopen()s the module of each type it is asked to run (RTLD_LOCAL; one handle per type, shared
// by every instance of it), looks the entry up and runs each instance on its own threads.
//
// A module carries its own copy of the runtime's static library (its symbols are hidden:
// -Wl,--exclude-libs,ALL), so nothing of two modules' runtimes interposes; what they share is
// the process's Fast DDS (a shared library) and the participant the container hands them here
// (a DdsContext created by the container before any component starts: every type object is
// registered when the modules load, before a participant exists, as Fast DDS requires).
//
// ABI: ComponentModule and ContainedRun are plain structs passed between the container and
// modules built from the same pliant headers; kComponentModuleAbi changes with them and a
// module of another ABI is refused by name.

#include <atomic>
#include <mutex>

namespace pliant::runtime {

class DdsContext;

inline constexpr int kComponentModuleAbi = 2;

/// What a container passes to a component it runs; outlives the run.
struct ContainedRun {
  /// The container's participant (shared by every component of the container). Not owned.
  DdsContext* dds = nullptr;
  /// The calling thread's slot for the runtime's chain of component calls (runner.cpp,
  /// ReentryScope), one thread_local of the container shared by all its modules. Not null.
  void** (*thread_slot)() = nullptr;
  /// Stop handshake: the component registers how to stop it (under `mutex`), the container
  /// calls it on SIGINT/SIGTERM; a stop asked before the component registered is kept in
  /// `stop_signal` and honoured at registration.
  std::mutex mutex;
  void* runner = nullptr;
  void (*stop)(void* runner, int signo) = nullptr;
  int stop_signal = -1;  ///< -1: no stop asked

  /// Container side: stops the component now or as soon as it registers; signo 0: because
  /// another component of the container exited with an error.
  void request_stop(int signo) {
    std::lock_guard<std::mutex> lock(mutex);
    stop_signal = signo;
    if (runner && stop) stop(runner, signo);
  }
};

/// The entry a component module exports as `extern "C" pliant_component_module()`.
struct ComponentModule {
  int abi = 0;  ///< kComponentModuleAbi of the headers the module was built with
  const char* type = nullptr;
  const char* description = nullptr;
  /// Runs one instance with the component executable's command line (argv[0] is the type;
  /// --describe is not for containers); returns its exit code like the executable would.
  int (*run)(int argc, char** argv, ContainedRun* run) = nullptr;
  /// kRuntimeBuildId (build_id.hpp) of the runtime the module was built with: the container
  /// shares process-wide runtime objects with its modules, so it refuses another runtime's.
  const char* runtime_build_id = nullptr;
};

}  // namespace pliant::runtime

extern "C" {
/// Exported by every component module (PLIANT_REGISTER_COMPONENT).
using pliant_component_module_fn = const pliant::runtime::ComponentModule* (*)();
}
