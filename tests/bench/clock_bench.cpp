// The sim clock's cost and what it buys, in one run, against the legacy per-step protocol
// (components/runtime/include/pliant/runtime/clock.hpp). Not part of the pass/fail suite.
//
// (a) Traffic: tests/integration/clock_test.xml (a -> b -> c -> a, a the master; a at 50 Hz,
//     c at 20 Hz) at the same rtf in each mode for a fixed wall window: clock samples each
//     follower received per wall second (its runner's count, logged at shutdown) and the CPU
//     of each follower process (/proc utime + stime over the window).
// (b) The needle insertion (deployments/needle_insertion.xml, unedited: args only) at rtf 20
//     with the tracker at its 40 Hz, `--runs` insertions per mode: achieved rtf (the master's
//     sim time over its wall time, logged at shutdown), tip error and sensor tip error (the
//     launcher's `result:` line), CPU per follower process and clock samples per follower.
//
// (c) Containers in lockstep: the same deployment with b and c as two processes, in one
//     container whose members each follow the clock (PLIANT_CONTAINER_CLOCK=members, before
//     the clock hub) and in one container whose clock hub follows it for both (the default):
//     clock samples taken from DDS and replies sent per follower process per wall second, both
//     summed over the follower processes per grant, the master's rounds per grant and the
//     participants it waits for, CPU per follower process.
//
//   build/bench/clock_bench [--runs N] [--modes ticks,free,lockstep] [--needle-rtf R]
//                           [--traffic-rtf R] [--window S] [--domain D] [--skip-needle]
//                           [--skip-traffic] [--skip-container] [--log DIR] [--registration FILE]
//   The chain's tracker registration comes from FILE (default
//   /tmp/clock_bench_registration.txt); without one the bench first runs
//   deployments/needle_registration.xml to write it.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "tools/cli/arg_reader.hpp"
#include "tools/pliant/launch/deployment_process.hpp"

namespace {

namespace fs = std::filesystem;
using pliant::launch::DeploymentProcess;
using pliant::launch::clean_shared_memory;

std::string fmt_double(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}
using Steady = std::chrono::steady_clock;

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, sep))
    if (!item.empty()) out.push_back(item);
  return out;
}

/// utime + stime of a process, s; NaN when it is gone.
double cpu_seconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto close = text.rfind(')');
  if (close == std::string::npos) return NAN;
  std::istringstream fields(text.substr(close + 2));
  std::string f;
  std::vector<std::string> v;
  while (fields >> f) v.push_back(f);
  if (v.size() < 13) return NAN;
  // Fields after the command: state(3) ... utime(14) stime(15), i.e. indexes 11 and 12 here.
  return (std::stod(v[11]) + std::stod(v[12])) / static_cast<double>(::sysconf(_SC_CLK_TCK));
}

/// "started <name> (pid N)" lines of a launcher log: name -> newest pid.
std::map<std::string, pid_t> started_pids(const std::string& log) {
  std::map<std::string, pid_t> out;
  for (const auto& s : pliant::launch::parse_started_lines(log)) out[s.instance] = static_cast<pid_t>(s.pid);
  return out;
}

struct FollowerClock {
  double samples = NAN, wall_s = NAN, per_s = NAN;
};
/// The runners' shutdown lines: "<name> | ... clock follower (<mode>): received N clock samples over W s wall (X/s)".
std::map<std::string, FollowerClock> follower_clock(const std::string& log) {
  std::map<std::string, FollowerClock> out;
  const std::regex re(R"(([^\s|]+) \| .*clock follower \(\w+\): received ([0-9]+) clock samples over ([0-9.]+) s wall \(([0-9.]+)/s\))");
  for (std::sregex_iterator it(log.begin(), log.end(), re), end; it != end; ++it)
    out[(*it)[1].str()] = {std::stod((*it)[2].str()), std::stod((*it)[3].str()), std::stod((*it)[4].str())};
  return out;
}
/// The container hub's shutdown line (runtime/src/container_clock_hub.cpp), per container.
struct HubClock {
  double received = NAN, wall_s = NAN, sent = NAN;
};
std::map<std::string, HubClock> hub_clock(const std::string& log) {
  std::map<std::string, HubClock> out;
  const std::regex re(R"(\[([^\]]+)\] clock hub: received ([0-9]+) clock samples over ([0-9.]+) s wall \([0-9.]+/s\), sent ([0-9]+) replies)");
  for (std::sregex_iterator it(log.begin(), log.end(), re), end; it != end; ++it)
    out[(*it)[1].str()] = {std::stod((*it)[2].str()), std::stod((*it)[3].str()), std::stod((*it)[4].str())};
  return out;
}
/// Every follower's shutdown line, by instance ("<process> | [<member>] ..." in a container):
/// clock samples it counted, over how long, and the replies it sent.
struct FollowerLine {
  double samples = NAN, wall_s = NAN, replies = NAN;
};
std::map<std::string, FollowerLine> follower_lines(const std::string& log) {
  std::map<std::string, FollowerLine> out;
  const std::regex re(R"(^(\S+) +\| (?:\[([^\]]+)\] )?.*clock follower \(\w+\): received ([0-9]+) clock samples over ([0-9.]+) s wall \([0-9.]+/s\), sent ([0-9]+) replies)");
  std::istringstream in(log);
  std::string line;
  std::smatch m;
  while (std::getline(in, line)) {
    if (!std::regex_search(line, m, re)) continue;
    out[m[2].matched ? m[2].str() : m[1].str()] = {std::stod(m[3].str()), std::stod(m[4].str()), std::stod(m[5].str())};
  }
  return out;
}
/// The master's "G grants in R rounds, ...; lockstep participants: P".
std::tuple<double, double, double> master_rounds(const std::string& log) {
  const std::regex re(R"(clock master \(\w+\): .* ([0-9]+) grants in ([0-9]+) rounds.*lockstep participants: ([0-9]+))");
  std::tuple<double, double, double> v{NAN, NAN, NAN};
  for (std::sregex_iterator it(log.begin(), log.end(), re), end; it != end; ++it)
    v = {std::stod((*it)[1].str()), std::stod((*it)[2].str()), std::stod((*it)[3].str())};
  return v;
}
double master_achieved_rtf(const std::string& log) {
  const std::regex re(R"(clock master \(\w+\): .*achieved rtf ([0-9.]+))");
  double v = NAN;
  for (std::sregex_iterator it(log.begin(), log.end(), re), end; it != end; ++it) v = std::stod((*it)[1].str());
  return v;
}

bool wait_for_line(const DeploymentProcess& p, const std::string& text, double timeout_s) {
  const auto deadline = Steady::now() + std::chrono::duration<double>(timeout_s);
  while (Steady::now() < deadline) {
    if (p.log().find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

struct Sample {
  std::map<std::string, double> cpu_pct;  // follower -> % of one core
  std::map<std::string, FollowerClock> clock;
  std::string log;
  double achieved_rtf = NAN;
  std::map<std::string, double> figures;
  bool ok = false;
  std::string why;
};

double mean_of(const std::map<std::string, double>& m) {
  double s = 0;
  int n = 0;
  for (const auto& [k, v] : m)
    if (std::isfinite(v)) s += v, ++n;
  return n ? s / n : NAN;
}
double mean_rate(const std::map<std::string, FollowerClock>& m) {
  double s = 0;
  int n = 0;
  for (const auto& [k, v] : m)
    if (std::isfinite(v.per_s)) s += v.per_s, ++n;
  return n ? s / n : NAN;
}

std::vector<std::string> g_launcher;
std::string g_log_dir = "/tmp";

// One launch: CPU of every process but the master from `all ... active` (+ settle) until
// `until` (a result line, or the window), then the launcher's own shutdown.
Sample run_once(const std::string& file, std::vector<std::string> args, const std::string& mode, const std::string& master,
                double window_s, double duration_s, const std::string& tag) {
  Sample s;
  std::vector<std::string> argv = g_launcher;
  argv.push_back(file);
  argv.insert(argv.end(), args.begin(), args.end());
  argv.insert(argv.end(), {"--clock-mode", mode, "--duration", fmt_double(duration_s)});
  pliant::launch::clean_shared_memory();
  const std::string log = g_log_dir + "/clock_bench_" + tag + ".log";
  DeploymentProcess p(argv, log);
  if (!wait_for_line(p, "components active", 60.0)) {
    s.why = "never active";
    p.stop();
    return s;
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  auto pids = started_pids(p.log());
  pids.erase(master);
  std::map<std::string, double> cpu0;
  for (const auto& [n, pid] : pids) cpu0[n] = cpu_seconds(pid);
  const auto t0 = Steady::now();
  // Until the window is over or the task reports ("task result from ...": the processes are
  // still up then; the launcher's `result:` line comes after it has stopped them).
  while (std::chrono::duration<double>(Steady::now() - t0).count() < window_s &&
         p.log().find("task result from") == std::string::npos && !p.poll())
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const double dt = std::chrono::duration<double>(Steady::now() - t0).count();
  for (const auto& [n, pid] : pids) s.cpu_pct[n] = 100.0 * (cpu_seconds(pid) - cpu0[n]) / dt;
  p.wait(duration_s + 30.0);
  const std::string text = p.log();
  s.clock = follower_clock(text);
  s.log = text;
  s.achieved_rtf = master_achieved_rtf(text);
  const auto r = p.result();
  s.figures = r.figures;
  s.ok = true;
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  int runs = 3, domain = 10;
  double needle_rtf = 20, traffic_rtf = 5, window_s = 6;
  bool needle = true, traffic = true, container = true;
  std::string registration = "/tmp/clock_bench_registration.txt";
  std::vector<std::string> modes{"ticks", "free", "lockstep"};
  pliant::cli::ArgReader args(argc, argv, "clock_bench",
                              "usage: clock_bench [--runs N] [--modes ticks,free,lockstep] [--needle-rtf R] "
                              "[--traffic-rtf R] [--window S] [--domain D] [--skip-needle] [--skip-traffic] [--skip-container] [--log DIR] "
                              "[--registration FILE]");
  while (args.next()) {
    if (args.is("--runs")) runs = static_cast<int>(args.integer(1, 1000));
    else if (args.is("--modes")) modes = split(args.value(), ',');
    else if (args.is("--needle-rtf")) needle_rtf = args.number(0.01, 1000);
    else if (args.is("--traffic-rtf")) traffic_rtf = args.number(0.01, 1000);
    else if (args.is("--window")) window_s = args.number(0.1, 3600);
    else if (args.is("--domain")) domain = static_cast<int>(args.integer(0, 230));
    else if (args.is("--skip-needle")) needle = false;
    else if (args.is("--skip-traffic")) traffic = false;
    else if (args.is("--skip-container")) container = false;
    else if (args.is("--log")) g_log_dir = args.value();
    else if (args.is("--registration")) registration = args.value();
    else args.unknown();
  }
  const fs::path exe = fs::canonical("/proc/self/exe");
  // build/bench/clock_bench -> the launcher is build/bin/pliant; the sources are the repo.
  g_launcher = {(exe.parent_path().parent_path() / "bin" / "pliant").string(), "launch"};
  const fs::path src = fs::path(PLIANT_SOURCE_DIR);

  if (traffic) {
    std::printf("(a) clock traffic: tests/integration/clock_test.xml at rtf %g, %g s window, domain %d\n", traffic_rtf,
                window_s, domain);
    std::printf("%-9s %14s %14s %s\n", "mode", "samples/s", "CPU % / proc", "(per follower)");
    std::map<std::string, std::pair<double, double>> by_mode;
    for (const auto& m : modes) {
      const Sample s = run_once((src / "tests/integration/clock_test.xml").string(),
                                {"domain:=" + std::to_string(domain), "mode:=" + m, "rtf:=" + fmt_double(traffic_rtf),
                                 "expect:=100000000"},
                                m, "a", window_s, window_s + 3.0, "traffic_" + m);
      if (!s.ok) {
        std::printf("%-9s failed: %s\n", m.c_str(), s.why.c_str());
        continue;
      }
      by_mode[m] = {mean_rate(s.clock), mean_of(s.cpu_pct)};
      std::string detail;
      for (const auto& [n, c] : s.clock) detail += fmt_double(c.per_s) + "/s " + n + ", ";
      for (const auto& [n, c] : s.cpu_pct) detail += n + " " + fmt_double(std::round(c * 10) / 10) + " %, ";
      std::printf("%-9s %14.1f %14.1f (%s)\n", m.c_str(), by_mode[m].first, by_mode[m].second, detail.c_str());
    }
    if (by_mode.count("ticks")) {
      for (const auto& [m, v] : by_mode) {
        if (m == "ticks") continue;
        std::printf("  %s vs ticks: %.1fx fewer clock samples, %.2fx the CPU per follower\n", m.c_str(),
                    by_mode["ticks"].first / v.first, v.second / by_mode["ticks"].second);
      }
    }
  }

  if (container) {
    std::printf("\n(c) lockstep, b and c as processes or in one container (clock_test.xml container:=...), rtf %g, "
                "%g s window, domain %d\n", traffic_rtf, window_s, domain);
    std::printf("%-22s %16s %14s %16s %13s %12s %9s %14s\n", "followers", "samples/s/proc", "replies/s/proc",
                "all procs/grant", "rounds/grant", "waited for", "achieved", "CPU %/proc");
    struct Variant {
      const char* name;
      const char* env;  // PLIANT_CONTAINER_CLOCK
      bool container;
    };
    for (const Variant& v : {Variant{"processes", "", false}, Variant{"container, members", "members", true},
                             Variant{"container, clock hub", "hub", true}}) {
      if (*v.env) ::setenv("PLIANT_CONTAINER_CLOCK", v.env, 1);
      else ::unsetenv("PLIANT_CONTAINER_CLOCK");
      const Sample s = run_once((src / "tests/integration/clock_test.xml").string(),
                                {"domain:=" + std::to_string(domain), "mode:=lockstep", "rtf:=" + fmt_double(traffic_rtf),
                                 "expect:=100000000", std::string("container:=") + (v.container ? "true" : "false")},
                                "lockstep", "a", window_s, window_s + 3.0,
                                std::string("container_") + (v.container ? (*v.env == 'h' ? "hub" : "members") : "processes"));
      ::unsetenv("PLIANT_CONTAINER_CLOCK");
      if (!s.ok) {
        std::printf("%-22s failed: %s\n", v.name, s.why.c_str());
        continue;
      }
      // Per follower process: its own reader's samples and replies; in a container, the hub's,
      // or (members) the sum over the members, which each read and reply on their own.
      double samples = 0, replies = 0, wall = NAN;
      const auto hubs = hub_clock(s.log);
      const int processes = v.container ? 1 : 2;
      if (!hubs.empty()) {
        for (const auto& [n, h] : hubs) samples += h.received, replies += h.sent, wall = h.wall_s;
      } else {
        for (const auto& [n, f] : follower_lines(s.log)) samples += f.samples, replies += f.replies, wall = f.wall_s;
      }
      const auto [grants, rounds, waited] = master_rounds(s.log);
      // Per grant (samples taken plus replies sent by all follower processes together) the
      // figure does not depend on how fast the run went; the master's grant count includes the
      // grants after the followers stopped, hence a lower bound.
      std::printf("%-22s %16.1f %14.1f %16.1f %13.2f %12.0f %9.2f %14.1f\n", v.name, samples / wall / processes,
                  replies / wall / processes, (samples + replies) / grants, rounds / grants, waited, s.achieved_rtf,
                  mean_of(s.cpu_pct));
      std::fflush(stdout);
    }
  }

  if (needle) {
    if (!fs::exists(registration)) {
      std::printf("\nregistering the tracker first (deployments/needle_registration.xml -> %s)\n", registration.c_str());
      std::vector<std::string> a = g_launcher;
      a.insert(a.end(), {(src / "deployments/needle_registration.xml").string(), "domain:=" + std::to_string(domain + 1),
                         "rtf:=10", "registration_file:=" + registration, "--clock-mode", "free", "--duration", "200"});
      clean_shared_memory();
      DeploymentProcess reg(a, g_log_dir + "/clock_bench_registration.log");
      reg.wait(230.0);
      if (!reg.result().success || !fs::exists(registration)) {
        std::printf("registration failed (%s): see %s\n", reg.result().line.c_str(), reg.log_path().c_str());
        return 1;
      }
    }
    std::printf("\n(b) needle insertion at rtf %g, tracker 40 Hz, %d run(s) per mode, seed 1, nominal curvature\n",
                needle_rtf, runs);
    std::printf("%-9s %4s %9s %13s %13s %11s %13s\n", "mode", "run", "achieved", "tip_err_mm", "sensor_mm",
                "samples/s", "CPU %/proc");
    for (const auto& m : modes) {
      std::vector<double> tips, rtfs;
      for (int r = 0; r < runs; ++r) {
        const Sample s = run_once((src / "deployments/needle_insertion.xml").string(),
                                  {"domain:=" + std::to_string(domain + 1), "rtf:=" + fmt_double(needle_rtf),
                                   "curvature_file:=", "seed:=1", "registration_file:=" + registration},
                                  m, "bench", 600.0, 200.0, "needle_" + m + std::to_string(r));
        const auto fig = [&](const char* k) { return s.figures.count(k) ? s.figures.at(k) : NAN; };
        std::printf("%-9s %4d %9.2f %13.3f %13.3f %11.1f %13.1f%s\n", m.c_str(), r + 1, s.achieved_rtf, fig("tip_error_mm"),
                    fig("sensor_tip_error_mm"), mean_rate(s.clock), mean_of(s.cpu_pct),
                    s.ok ? "" : (" failed: " + s.why).c_str());
        std::fflush(stdout);
        if (std::isfinite(fig("tip_error_mm"))) tips.push_back(fig("tip_error_mm"));
        if (std::isfinite(s.achieved_rtf)) rtfs.push_back(s.achieved_rtf);
      }
      if (!tips.empty()) {
        const auto [lo, hi] = std::minmax_element(tips.begin(), tips.end());
        const double mean = std::accumulate(tips.begin(), tips.end(), 0.0) / tips.size();
        std::printf("%-9s  tip error mean %.3f mm, spread %.3f..%.3f mm; achieved rtf mean %.2f\n", m.c_str(), mean, *lo,
                    *hi, rtfs.empty() ? NAN : std::accumulate(rtfs.begin(), rtfs.end(), 0.0) / rtfs.size());
      }
    }
  }
  return 0;
}
