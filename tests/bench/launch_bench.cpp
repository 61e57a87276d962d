// Time from `pliant launch` to all components active, for the 8-component deployment
// launch8.xml (target <= 1.5 s), observed independently of the launcher on pliant/status.
//
//   build/bench/launch_bench [--runs N] [--domain D]
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "pliant/idl/pliant_idl_traits.hpp"
#include "pliant/runtime/clock.hpp"
#include "pliant/runtime/dds.hpp"
#include "pliant/runtime/system_topics.hpp"

namespace fdds = eprosima::fastdds::dds;
using pliant::runtime::Clock;

int main(int argc, char** argv) {
  int runs = 5, domain = 185;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--runs") runs = std::stoi(argv[i + 1]);
    else if (a == "--domain") domain = std::stoi(argv[i + 1]);
  }
  namespace fs = std::filesystem;
  const fs::path build = fs::read_symlink("/proc/self/exe").parent_path().parent_path();
  const fs::path source = fs::path(__FILE__).parent_path().parent_path().parent_path();
  const std::string pliant = (build / "bin" / "pliant").string();
  const std::string file = (source / "tests" / "bench" / "launch8.xml").string();

  pliant::runtime::DdsOptions o;
  o.domain = domain;
  o.participant_name = "launch_bench";
  pliant::runtime::DdsContext ctx(o);
  auto* reader = ctx.create_reader(ctx.topic<pliant::system::ComponentStatus>(pliant::runtime::topics::kStatus), "latched");

  std::vector<double> times;
  for (int run = 0; run < runs; ++run) {
    const std::int64_t t0 = Clock::steady_ns();
    const pid_t pid = fork();
    if (pid == 0) {
      freopen("/dev/null", "w", stdout);
      freopen("/dev/null", "w", stderr);
      execl(pliant.c_str(), pliant.c_str(), "launch", file.c_str(), ("domain:=" + std::to_string(domain)).c_str(),
            "--duration", "30", nullptr);
      _exit(127);
    }
    std::set<std::string> active;
    double elapsed = -1;
    while (Clock::steady_ns() - t0 < 20'000'000'000LL) {
      pliant::system::ComponentStatus s;
      fdds::SampleInfo info;
      while (reader->take_next_sample(&s, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        if (s.state() == pliant::system::LifecycleState::ACTIVE && s.wall_ns() > 0) active.insert(s.name());
      }
      if (active.size() >= 8) {
        elapsed = static_cast<double>(Clock::steady_ns() - t0) * 1e-9;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    kill(pid, SIGINT);
    int status = 0;
    waitpid(pid, &status, 0);
    std::printf("run %d: %s\n", run + 1, elapsed < 0 ? "timeout" : (std::to_string(elapsed) + " s").c_str());
    if (elapsed > 0) times.push_back(elapsed);
    std::this_thread::sleep_for(std::chrono::milliseconds(500));  // let latched status of the old run expire
    // Drop statuses of the finished run.
    pliant::system::ComponentStatus s;
    fdds::SampleInfo info;
    while (reader->take_next_sample(&s, &info) == ReturnCode_t::RETCODE_OK) {
    }
  }
  if (times.empty()) return 1;
  std::sort(times.begin(), times.end());
  std::printf("launch to all 8 active: median %.3f s, min %.3f s, max %.3f s (target <= 1.5 s)\n",
              times[times.size() / 2], times.front(), times.back());
  return 0;
}
