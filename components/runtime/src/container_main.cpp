// pliant_container: several components in one process, one DDS participant (container.hpp).
//
//   pliant_container --container NAME --domain N [--qos-file F] [--module-dir DIR]...
//                    --component TYPE COUNT ARG... [--component TYPE COUNT ARG...]...
//
// Each --component is followed by its type and the number of arguments that follow, which are
// the component executable's own command line (--name, --param, --remap, ... as `pliant launch`
// passes them to `<type>`). Modules are looked up as DIR/<type>.component.so in the --module-dir
// directories in order, then beside this executable and in ../lib/pliant/components from it.
//
// Exit: 0 when every component exited with 0; else the first non-zero code of a component (the
// container stops the others as soon as one exits with an error: a supervisor restarts the
// whole container); 2 for a bad command line or a module that cannot be loaded.
// SIGINT/SIGTERM stop every component (5 s bound, as a component process; a second signal
// ends the process at once).
//
// Sim clock: the container follows the clock once for all its members (clock_hub.hpp): one
// pliant/clock reader, one pliant/clock_done reply per lockstep round, named after the
// container. PLIANT_CONTAINER_CLOCK=members: each member follows on its own (as before).

#include <dlfcn.h>
#include <fmt/format.h>
#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "clock_hub.hpp"
#include "dds_env.hpp"
#include "pliant/runtime/build_id.hpp"
#include "pliant/runtime/container.hpp"
#include "pliant/runtime/dds.hpp"

namespace {

namespace fs = std::filesystem;
using pliant::runtime::ComponentModule;
using pliant::runtime::ContainedRun;

constexpr int kShutdownBoundSeconds = 5;

struct Member {
  std::string type;
  std::vector<std::string> args;  // argv[1..]
  std::string name;               // --name, for messages
  const ComponentModule* module = nullptr;
  ContainedRun run;
  std::thread thread;
  std::atomic<int> exit_code{-1};
};

struct Options {
  std::string container;
  int domain = -1;
  std::string qos_file;
  std::vector<std::string> module_dirs;
  std::vector<std::unique_ptr<Member>> members;
};

void usage() {
  std::fprintf(stderr,
               "usage: pliant_container --container NAME --domain N [--qos-file F] [--module-dir DIR]...\n"
               "                        --component TYPE COUNT ARG... [--component TYPE COUNT ARG...]...\n");
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(arg + " needs a value");
      return argv[++i];
    };
    if (arg == "--container") o.container = value();
    else if (arg == "--domain") {
      const std::string v = value();
      char* end = nullptr;
      const long d = std::strtol(v.c_str(), &end, 10);
      if (v.empty() || *end || d < 0 || d > 232) throw std::invalid_argument("--domain '" + v + "': expected 0..232");
      o.domain = static_cast<int>(d);
    } else if (arg == "--qos-file") o.qos_file = value();
    else if (arg == "--module-dir") o.module_dirs.push_back(value());
    else if (arg == "--component") {
      auto m = std::make_unique<Member>();
      m->type = value();
      const std::string count_text = value();
      char* end = nullptr;
      const long count = std::strtol(count_text.c_str(), &end, 10);
      if (count_text.empty() || *end || count < 0 || count > argc - i - 1) {
        throw std::invalid_argument(fmt::format("--component {} {}: expected the number of arguments that follow",
                                                m->type, count_text));
      }
      for (long k = 0; k < count; ++k) m->args.push_back(argv[++i]);
      for (std::size_t k = 0; k + 1 < m->args.size(); ++k)
        if (m->args[k] == "--name") m->name = m->args[k + 1];
      if (m->name.empty()) m->name = m->type;
      o.members.push_back(std::move(m));
    } else if (arg == "--help" || arg == "-h") {
      usage();
      std::exit(0);
    } else {
      throw std::invalid_argument("unknown option '" + arg + "'");
    }
  }
  if (o.container.empty()) throw std::invalid_argument("--container NAME is required");
  if (o.domain < 0) throw std::invalid_argument("--domain N is required");
  if (o.members.empty()) throw std::invalid_argument("no --component given");
  return o;
}

std::vector<std::string> default_module_dirs() {
  std::vector<std::string> dirs;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    dirs.push_back(exe.parent_path().string());
    dirs.push_back((exe.parent_path().parent_path() / "lib" / "pliant" / "components").string());
  }
  return dirs;
}

/// dlopen()s `<dir>/<type>.component.so` from the first directory holding it.
const ComponentModule* load_module(const std::string& type, const std::vector<std::string>& dirs) {
  std::string tried;
  for (const auto& dir : dirs) {
    const fs::path p = fs::path(dir) / (type + ".component.so");
    std::error_code ec;
    if (!fs::is_regular_file(p, ec)) {
      tried += (tried.empty() ? "" : ", ") + dir;
      continue;
    }
    void* handle = ::dlopen(p.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) throw std::runtime_error(fmt::format("cannot load module {}: {}", p.string(), ::dlerror()));
    auto entry = reinterpret_cast<pliant_component_module_fn>(::dlsym(handle, "pliant_component_module"));
    if (!entry) {
      throw std::runtime_error(fmt::format("{} exports no pliant_component_module (not built with "
                                           "PLIANT_REGISTER_COMPONENT?)", p.string()));
    }
    const ComponentModule* m = entry();
    if (!m || m->abi != pliant::runtime::kComponentModuleAbi) {
      throw std::runtime_error(fmt::format("{}: module ABI {} , this container runs ABI {} (rebuild the component)",
                                           p.string(), m ? m->abi : -1, pliant::runtime::kComponentModuleAbi));
    }
    if (!m->runtime_build_id || std::string_view(m->runtime_build_id) != pliant::runtime::kRuntimeBuildId) {
      throw std::runtime_error(fmt::format("{}: built with pliant runtime {}, this container is runtime {} (rebuild "
                                           "the component against the same pliant)",
                                           p.string(), m->runtime_build_id ? m->runtime_build_id : "?",
                                           pliant::runtime::kRuntimeBuildId));
    }
    if (!m->type || type != m->type) {
      throw std::runtime_error(fmt::format("{} is component type '{}', not '{}'", p.string(), m->type ? m->type : "",
                                           type));
    }
    return m;
  }
  throw std::runtime_error(fmt::format("no container module '{}.component.so' in {}", type, tried));
}

void** thread_slot() {
  static thread_local void* slot = nullptr;
  return &slot;
}

std::atomic<pliant::runtime::hub::ClockHub*> g_clock_hub{nullptr};

/// The value after `flag` in a member's command line; "" if absent.
std::string arg_value(const Member& m, const std::string& flag) {
  for (std::size_t k = 0; k + 1 < m.args.size(); ++k)
    if (m.args[k] == flag) return m.args[k + 1];
  return "";
}

/// A member that follows a sim clock (not its master): the hub serves it.
bool sim_follower(const Member& m) {
  return arg_value(m, "--clock") == "sim" &&
         std::find(m.args.begin(), m.args.end(), "--clock-master") == m.args.end();
}

}  // namespace

// Looked up by the members' runners (dlsym, clock_hub.hpp); exported from this executable only.
extern "C" __attribute__((visibility("default"))) pliant::runtime::hub::ClockHub* pliant_container_clock_hub_v1() {
  return g_clock_hub.load();
}

int main(int argc, char** argv) {
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  Options o;
  try {
    o = parse(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pliant_container: %s\n", e.what());
    usage();
    return 2;
  }
  const std::string tag = "[" + o.container + "]";
  std::vector<std::string> dirs = o.module_dirs;
  for (auto& d : default_module_dirs()) dirs.push_back(d);

  // Every module is loaded (and its type objects registered) before the participant exists.
  std::map<std::string, const ComponentModule*> modules;
  try {
    for (auto& m : o.members) {
      auto it = modules.find(m->type);
      if (it == modules.end()) it = modules.emplace(m->type, load_module(m->type, dirs)).first;
      m->module = it->second;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s pliant_container: %s\n", tag.c_str(), e.what());
    return 2;
  }

  std::unique_ptr<pliant::runtime::DdsContext> dds;
  try {
    pliant::runtime::DdsOptions d;
    d.domain = o.domain;
    d.profiles_file = o.qos_file;
    d.participant_name = o.container;
    // The members are loaded after the participant exists: the profile's segment, unless the
    // deployment sizes it (<env name="PLIANT_SHM_SEGMENT_SIZE"> on the container).
    d.shm_segment_size = pliant::runtime::shm_segment_size_from_env().value_or(0);
    d.env_discovery_role = "client";  // as a component process (runner.cpp)
    dds = std::make_unique<pliant::runtime::DdsContext>(d);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s pliant_container: cannot join DDS domain %d: %s\n", tag.c_str(), o.domain, e.what());
    return 2;
  }

  // One follower of the sim clock for the whole container (created before any member runs).
  std::unique_ptr<pliant::runtime::hub::ClockHub> clock_hub;
  {
    const char* mode = std::getenv("PLIANT_CONTAINER_CLOCK");
    const std::string m = mode ? mode : "";
    if (!m.empty() && m != "hub" && m != "members") {
      std::fprintf(stderr, "%s pliant_container: PLIANT_CONTAINER_CLOCK='%s': expected hub or members\n", tag.c_str(),
                   m.c_str());
      return 2;
    }
    const auto follower = std::find_if(o.members.begin(), o.members.end(), [](const auto& x) { return sim_follower(*x); });
    if (m != "members" && follower != o.members.end()) {
      try {
        clock_hub = pliant::runtime::hub::make_container_clock_hub(*dds, o.container, arg_value(**follower, "--run-id"));
      } catch (const std::exception& e) {
        std::fprintf(stderr, "%s pliant_container: cannot create the clock hub: %s\n", tag.c_str(), e.what());
        return 2;
      }
      g_clock_hub = clock_hub.get();
    }
  }

  std::atomic<bool> stopping{false};
  auto stop_all = [&](int signo) {
    for (auto& m : o.members) m->run.request_stop(signo);
  };

  std::thread signal_thread([&, signals] {
    int signo = 0;
    int count = 0;
    while (sigwait(&signals, &signo) == 0) {
      if (++count > 1) _exit(130);  // second signal: the user insists
      stopping = true;
      stop_all(signo);
      std::thread([] {
        std::this_thread::sleep_for(std::chrono::seconds(kShutdownBoundSeconds));
        std::fprintf(stderr, "shutdown did not complete within %d s; exiting\n", kShutdownBoundSeconds);
        _exit(124);
      }).detach();
    }
  });
  signal_thread.detach();

  std::mutex exit_mutex;
  int first_error = 0;
  for (auto& mp : o.members) {
    Member* m = mp.get();
    m->run.dds = dds.get();
    m->run.thread_slot = &thread_slot;
    m->thread = std::thread([&, m] {
      std::vector<std::string> args = m->args;
      args.insert(args.begin(), m->type);
      std::vector<char*> cargv;
      for (auto& a : args) cargv.push_back(a.data());
      cargv.push_back(nullptr);
      const int code = m->module->run(static_cast<int>(args.size()), cargv.data(), &m->run);
      m->exit_code = code;
      if (code != 0) {
        bool first = false;
        {
          std::lock_guard<std::mutex> lock(exit_mutex);
          if (first_error == 0) {
            first_error = code;
            first = true;
          }
        }
        if (first && !stopping.exchange(true)) {
          std::fprintf(stderr, "%s pliant_container: component '%s' exited with status %d; stopping the container\n",
                       tag.c_str(), m->name.c_str(), code);
          for (auto& other : o.members)
            if (other.get() != m) other->run.request_stop(0);
        }
      }
    });
  }
  for (auto& m : o.members) m->thread.join();
  g_clock_hub = nullptr;
  clock_hub.reset();  // every member has left it
  dds.reset();
  return first_error;
}
