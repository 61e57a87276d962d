// Launch speed of `pliant launch`: wall time from spawning the launcher to its
// "all <N> components active" line, for N = 8 and 40 component processes (talker/listener
// pairs from one <repeat>, tests/bench/launch_pairs.xml), against the baseline of spawning the
// same count of bare `sleep` processes (fork + exec, until every exec has happened) in the
// same run. Targets (issue 13): 8 components <= 1.5 s, 40 components <= 3 s.
//
// Each count is one series of --runs launches, one after the other (each launch is stopped
// with SIGINT and reaped before the next starts). Per series it prints the first run apart
// (the first launch of a series was the slow one: 11-16 s), the median and p90, and the
// median of each phase as the launcher's own lines show it:
//   setup      launcher start -> its "launch ..." line: parse, `--describe` of every type,
//              joining DDS, waiting for other launches' announcements;
//   spawned    -> the last "started <name>" line;
//   configured -> the last "configured <name>" (every process up, discovered, configured);
//   active     -> "all N components active".
//
// It also prints the CPU seconds the component processes have used by the all-active line
// (from /proc): what tells a CPU-bound start (discovery) from one that waits on something.
//
// Measured 2026-12-20 on the 2-core machine while other engineers built and ran suites (load
// average 2-30, so absolute figures swing; before/after series were interleaved):
//   8 components, HEAD launcher (1 s announcement wait): median 2.39 s and 2.41 s (setup
//     1.26-1.29 s of it); with the early end of the wait and resend-on-match (launcher.cpp):
//     2.11 s and 1.47 s (setup 0.47-0.48 s); 1.29 s (p90 1.48 s) and 1.81 s at load ~2.
//     Baseline: 8 sleeps 0.006-0.015 s. Target 1.5 s: met on a quiet machine only.
//   40 components: 18.9 s before, 16.0 s after (15.9-23.1 s); 40 sleeps 0.05-0.12 s. Not the
//     launcher: the components have used 18-22 CPU s by then, 0.46 s each, against 0.075 s
//     each with 2 components and 0.105 s with 8, i.e. ~10 ms CPU per component per peer
//     participant (discovery is O(N^2)); `perf` shows it flat in Fast DDS endpoint matching
//     (>= 12 % in TypeObject/TypeIdentifier code), UDP/SHM sends and receives (24 % kernel) and
//     locks. initialAnnouncements 10 -> 2 and PLIANT_TRANSPORT=udp|shm change nothing
//     measurable. 40 processes in 3 s needs fewer participants (containers, issue 13 §2) or
//     cheaper discovery per pair in the runtime (fewer builtin endpoints per component).
//   The 11-16 s first run of a series was not reproduced: first runs here were 0.3-1.2 s
//     slower than the median at 8 components, not at 40; stale shared-memory files of a
//     SIGKILLed launch on the same domain were tried as a cause and gave no clear effect
//     under this load.
//
// Measured 2026-12-21 (issue 13 §3, where the time goes; the machine shared with other builds
// and tests at load 7-45, so wall times swing 2-3x between runs: the CPU the components have
// used by all-active is the figure that does not):
//   - CPU per component process by all-active, N components: 0.082 s (2), 0.111 s (8),
//     0.174 s (20), 0.27-0.32 s (40): ~0.075 s fixed + ~6 ms per peer participant. 40 x 0.3 s
//     = 12 CPU s on 2 cores is 6 s of wall time before anything else: the launch is CPU-bound.
//   - Fixed part (perf, one process alone: 117 ms CPU): 46 % is Fast DDS's SharedMemTransport::
//     init zeroing the whole 32 MiB segment of the shipped profile (page faults on /dev/shm),
//     13 % the registration of every IDL type object, 9 % the payload pools of the writers,
//     ~10 % dynamic linking. A 2 MiB segment (PLIANT_QOS_FILE with segment_size 2097152, not
//     shipped: camera frames need the 32 MiB) cut 40 processes from 13.1-13.7 to 10.2-11.3 CPU s.
//   - Per-peer part (perf -a over a 40-process launch): receive path (processCDRMsg 23 %: SPDP
//     6 %, SEDP readers 6 %), timers (announcements, heartbeats 7 %), SHM sends 6 %, UDP sends and
//     the loopback stack ~8 % kernel, and Fast DDS building a DynamicType from every TypeObject
//     every peer announces (PDP::check_and_notify_type_discovery). The last is gone for the six
//     system endpoints of each component: they announce no TypeObject (dds.cpp,
//     pliant.system_type_objects): 40 processes 16.1-16.9 CPU s (HEAD before) -> 10.4-11.0 CPU s
//     at load 10-40 (13.6 with the property set to announce in the same build), but only
//     10.26 -> 9.66 CPU s at load ~5: the saving shrinks on a quiet machine.
//   Before/after in one series each (old build's launcher + components vs this one, 2 runs per
//   count, interleaved): load ~5: 8 processes 2.115 -> 1.545 s median (sleeps 0.007 s: 317x ->
//   214x), 40 processes 8.29 -> 8.97 s (6.69-11.25 s; sleeps 0.034-0.056 s: 245x -> 159x);
//   load ~30: 8 processes 4.17 -> 5.54 s, 40 processes 26.7 -> 27.0 s. The 3 s for 40 processes
//   is not met: it needs the fixed part per process halved (a segment sized for what the
//   process writes) and the per-peer part cut (fewer system endpoints, one participant per
//   container).
//   - initialAnnouncements 10 x 50 ms -> 3 x 100 ms, and the writer liveliness protocol off:
//     no change beyond the run-to-run spread (12.5-14.7 and 11.2 CPU s).
//   - The launcher's own steps: it waited for each child's exec before forking the next, so
//     40 spawns took 3.4 s (idle) to 27 s (load 50) while the first children already competed
//     for the CPU; it now forks them all and learns each exec's outcome later (process.hpp,
//     wait_for_exec): 40 "started" lines within 2.1-2.7 s at load ~10, the rest of that spread
//     is the launcher waiting for the CPU. Configure is sent on each component's first status
//     and every component is activated in the same pass once all are configured: no serial step
//     and no polling interval left (the supervisor sleeps in poll(), woken by DDS callbacks).
//
// Measured 2026-12-21 09:11-09:16 (the per-process shared-memory segment, runtime::DdsOptions::
// shm_segment_size; A/B in one build with PLIANT_SHM_SEGMENT_SIZE=profile as the before, load
// 3-29): components' CPU by all-active 8 processes 0.92 / 1.04 -> 0.56 / 0.59 s (0.069 s each),
// 40 processes 10.97 / 11.73 -> 10.34 / 9.44 s; the fixed part per process is ~45 ms smaller,
// the per-peer part (~4.3 ms CPU per peer) is what is left at 40 (docs/performance.md, "Launch").
// leaseAnnouncement 3 s + initialAnnouncements 5 (PLIANT_QOS_FILE): no change.
//
// Measured 2026-12-21 15:15-16:25 (load 3-66 from other sessions; A/B with PLIANT_QOS_FILE on the
// same binaries, alternated, one run of each per round): the histories of the system endpoints
// preallocated Fast DDS's default 100 payloads of their unbounded types' maximum size, ~34 MB
// zeroed per process; the shipped profile's allocated_samples (latched 1, reliable 4) cut the
// components' CPU by all-active 12.86 -> 11.42 s (mean of 3) and 14.06 -> 12.55 s at 40
// processes, 1.23 -> 0.92 s at 8. Per-thread CPU (/proc/<pid>/task) puts the per-peer part in
// the receive threads and the event thread; callgrind of one listener: SEDP (half of it building
// a DynamicType from every peer's TypeObject), SPDP (each DATA(p) arrives twice over UDP, once
// over SHM, and every participant resends its own to all peers whenever it discovers one),
// Fast DDS's timer sort, and gmtime_r in the SHM port listener's timed waits. Not settable in
// Fast DDS 2.9's XML; measured as runtime prototypes: SPDP listened for on SHM only -4..-6 %, no
// TypeObjects -7 % (docs/performance.md, "Launch"). Writer liveliness off, initialAnnouncements 2:
// no change.
//
// Containers mode (issue 13 §2, --mode containers|both): the same counts in --containers K
// pliant_container processes (tests/bench/launch_containers.xml: K containers from a <repeat>,
// n/(2K) pairs in each, every component of a container on its one participant), on domain
// D + 21, in the same run; the target for 40 components is the same 3 s. Measured 2026-12-20
// (3 runs each, load 4-9): 40 components in 4 containers 2.70 s median (2.11-3.29 s; setup
// 0.64 s, configured 2.67 s; 1.6 CPU s in the containers, 0.04 s per component) against 25.8 s
// as 40 processes (17.2-35.0 s, 20 CPU s) in the same run; 8 components in 4 containers 2.24 s
// against 1.97 s as processes (4 participants either way, plus the container's module loads).
//
// Discovery (--discovery simple|server|both): "server" launches with `pliant launch
// --discovery-server=127.0.0.1:<11900 + domain>` (README, "Discovery server"): the components
// are clients of the launcher's server and their CPU no longer grows with their count
// (2026-12-21 18:45, load 7-35, alternated: 40 processes 3.9-4.0 CPU s against 10.4 with simple
// discovery; docs/performance.md, "Discovery server mode"). "both" runs the two in turn in
// every run, so that they see the same load.
//
//   build/bench/launch_bench [--runs N] [--counts 8,40] [--domain D] [--transport shm+udp|shm|udp]
//                            [--mode processes|containers|both] [--containers K]
//                            [--discovery simple|server|both]  (server: `pliant launch
//                                --discovery-server=127.0.0.1:<11900 + domain>`; both: alternated per run)
//                            [--log DIR]   (keeps each launcher's output, lines stamped with s since spawn)
//                            [--pliant PATH] (another launcher binary, e.g. an older build, for before/after)
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

struct Stats {
  double first = NAN, median = NAN, p90 = NAN, min = NAN, max = NAN;
};

Stats stats(std::vector<double> v) {
  Stats s;
  if (v.empty()) return s;
  s.first = v.front();
  std::sort(v.begin(), v.end());
  s.median = v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  // Nearest rank: the smallest value with at least 90 % of the runs at or below it.
  s.p90 = v[static_cast<std::size_t>(std::ceil(0.9 * static_cast<double>(v.size()))) - 1];
  s.min = v.front();
  s.max = v.back();
  return s;
}

/// Spawns `n` bare `sleep` processes and returns the s until every one of them has exec'd:
/// each child holds the write end of a close-on-exec pipe, so EOF on it means its exec is done.
double spawn_sleeps(int n) {
  std::vector<pid_t> pids;
  std::vector<int> fds;
  const auto t0 = Clock::now();
  for (int i = 0; i < n; ++i) {
    int p[2];
    if (::pipe2(p, O_CLOEXEC) != 0) std::abort();
    const pid_t pid = ::fork();
    if (pid == 0) {
      ::close(p[0]);
      ::execlp("sleep", "sleep", "60", static_cast<char*>(nullptr));
      ::_exit(127);
    }
    ::close(p[1]);
    pids.push_back(pid);
    fds.push_back(p[0]);
  }
  for (int fd : fds) {
    char c;
    while (::read(fd, &c, 1) > 0) {
    }
    ::close(fd);
  }
  const double t = since(t0);
  for (pid_t pid : pids) ::kill(pid, SIGKILL);
  for (pid_t pid : pids) ::waitpid(pid, nullptr, 0);
  return t;
}

/// CPU seconds (user + system) a live process has used so far; NaN when it is gone.
double cpu_s(pid_t pid) {
  FILE* f = std::fopen(("/proc/" + std::to_string(pid) + "/stat").c_str(), "r");
  if (!f) return NAN;
  char buf[2048];
  const size_t n = std::fread(buf, 1, sizeof buf - 1, f);
  std::fclose(f);
  buf[n] = 0;
  // Fields after the command name (which may contain spaces) start after the last ')'.
  const char* p = std::strrchr(buf, ')');
  if (!p) return NAN;
  unsigned long utime = 0, stime = 0;
  if (std::sscanf(p + 2, "%*c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u %lu %lu", &utime, &stime) != 2) return NAN;
  return static_cast<double>(utime + stime) / static_cast<double>(::sysconf(_SC_CLK_TCK));
}

struct LaunchRun {
  std::optional<double> all_active;  ///< s from spawning the launcher to "all N components active"
  double setup = NAN, spawned = NAN, configured = NAN;
  /// CPU s used by then: the sum over the component processes, and the launcher's own.
  double components_cpu = NAN, launcher_cpu = NAN;
  double stop = NAN;  ///< s from SIGINT to the launcher's exit
  std::string failure;
};

bool starts_with(const std::string& s, const char* prefix) { return s.rfind(prefix, 0) == 0; }

LaunchRun launch_once(const std::string& pliant, const std::string& file, int components, int domain,
                      const std::string& transport, const std::string& log_path, int containers,
                      const std::string& discovery_server) {
  LaunchRun r;
  int out[2];
  if (::pipe(out) != 0) std::abort();
  const std::string pairs = "pairs:=" + std::to_string(containers > 0 ? components / 2 / containers : components / 2);
  const std::string boxes = "containers:=" + std::to_string(containers);
  const std::string dom = "domain:=" + std::to_string(domain);
  const auto t0 = Clock::now();
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(out[1], 1);
    ::dup2(out[1], 2);
    ::close(out[0]);
    ::close(out[1]);
    if (!transport.empty()) ::setenv("PLIANT_TRANSPORT", transport.c_str(), 1);
    std::vector<std::string> args{pliant, "launch", file, pairs, dom, "--duration", "120", "--ready-timeout", "60"};
    if (containers > 0) args.push_back(boxes);
    if (!discovery_server.empty()) args.push_back("--discovery-server=" + discovery_server);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(pliant.c_str(), argv.data());
    ::_exit(127);
  }
  ::close(out[1]);
  FILE* in = ::fdopen(out[0], "r");
  FILE* log = log_path.empty() ? nullptr : std::fopen(log_path.c_str(), "w");
  const std::string all = "all " + std::to_string(components) + " components active";
  char buf[8192];
  std::string last_line;
  int configured = 0;
  std::set<pid_t> children;  // a container's members share its pid
  while (std::fgets(buf, sizeof buf, in)) {
    const double t = since(t0);
    std::string line(buf);
    if (log) std::fprintf(log, "%8.3f %s", t, line.c_str());
    if (starts_with(line, "launch ")) r.setup = t;
    if (starts_with(line, "started ")) {
      r.spawned = t;
      if (const auto at = line.find("(pid "); at != std::string::npos) children.insert(std::atoi(line.c_str() + at + 5));
    }
    if (starts_with(line, "configured ") && ++configured == components) r.configured = t;
    if (line.find(all) != std::string::npos) {
      r.all_active = t;
      r.components_cpu = 0;
      for (pid_t c : children) r.components_cpu += cpu_s(c);
      r.launcher_cpu = cpu_s(pid);
      break;
    }
    last_line = line;
  }
  if (!r.all_active) r.failure = last_line.empty() ? "no output" : last_line;
  const auto stop0 = Clock::now();
  ::kill(pid, SIGINT);
  while (std::fgets(buf, sizeof buf, in)) {
    if (log) std::fprintf(log, "%8.3f %s", since(t0), buf);
  }
  std::fclose(in);
  int status = 0;
  ::waitpid(pid, &status, 0);
  r.stop = since(stop0);
  if (log) std::fclose(log);
  return r;
}

std::string fmt_s(double v) {
  if (std::isnan(v)) return "  n/a";
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", v);
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  int runs = 7, domain = 20, containers = 4;
  std::string mode = "both";
  std::vector<int> counts = {8, 40};
  std::string transport, log_dir, pliant_override, discovery = "simple";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--runs" && has_value) {
      runs = std::atoi(argv[++i]);
    } else if (a == "--domain" && has_value) {
      domain = std::atoi(argv[++i]);
    } else if (a == "--transport" && has_value) {
      transport = argv[++i];
    } else if (a == "--log" && has_value) {
      log_dir = argv[++i];
    } else if (a == "--pliant" && has_value) {
      pliant_override = argv[++i];
    } else if (a == "--mode" && has_value) {
      mode = argv[++i];
    } else if (a == "--discovery" && has_value) {
      discovery = argv[++i];
    } else if (a == "--containers" && has_value) {
      containers = std::atoi(argv[++i]);
    } else if (a == "--counts" && has_value) {
      counts.clear();
      std::stringstream ss(argv[++i]);
      for (std::string c; std::getline(ss, c, ',');) counts.push_back(std::atoi(c.c_str()));
    } else {
      std::fprintf(stderr,
                   "usage: launch_bench [--runs N] [--counts 8,40] [--domain D] [--transport T] [--log DIR] "
                   "[--pliant PATH] [--mode processes|containers|both] [--containers K] "
                   "[--discovery simple|server|both]\n");
      return 64;
    }
  }
  for (int c : counts) {
    if (c < 2 || c % 2) {
      std::fprintf(stderr, "launch_bench: --counts: %d is not an even count >= 2 (talker/listener pairs)\n", c);
      return 64;
    }
  }
  if (runs < 1 || containers < 1 || (mode != "processes" && mode != "containers" && mode != "both")) return 64;
  if (discovery != "simple" && discovery != "server" && discovery != "both") {
    std::fprintf(stderr, "launch_bench: --discovery '%s': expected simple, server or both\n", discovery.c_str());
    return 64;
  }
  // "both": each run launches with simple discovery and then with the launcher's server, so
  // the two are alternated in the same minutes (the machine's load moves the wall time).
  std::vector<std::string> discoveries;
  if (discovery != "server") discoveries.push_back("simple");
  if (discovery != "simple") discoveries.push_back("server");
  const bool with_containers = mode != "processes";
  for (int c : counts) {
    if (with_containers && c % (2 * containers)) {
      std::fprintf(stderr, "launch_bench: --counts: %d components do not fill %d containers with pairs\n", c,
                   containers);
      return 64;
    }
  }
  const fs::path build = fs::read_symlink("/proc/self/exe").parent_path().parent_path();
  const fs::path source = fs::path(__FILE__).parent_path().parent_path().parent_path();
  const std::string pliant = pliant_override.empty() ? (build / "bin" / "pliant").string() : pliant_override;
  // Component executables and the QoS profiles of this build, wherever the launcher lives.
  ::setenv("PLIANT_COMPONENT_PATH", (build / "bin").c_str(), 0);
  ::setenv("PLIANT_SOURCE_DIR", source.c_str(), 0);
  const std::string pairs_file = (source / "tests" / "bench" / "launch_pairs.xml").string();
  const std::string containers_file = (source / "tests" / "bench" / "launch_containers.xml").string();
  if (!log_dir.empty()) fs::create_directories(log_dir);

  bool all_ok = true;
  std::vector<int> series;  // 0: processes, K: K containers
  if (mode != "containers") series.push_back(0);
  if (with_containers) series.push_back(containers);
  for (int n : counts) for (int boxes : series) {
    const double target = n <= 8 ? 1.5 : 3.0;
    const std::string file = boxes ? containers_file : pairs_file;
    const int dom = boxes ? domain + 21 : domain;
    const std::string what = boxes ? " in " + std::to_string(boxes) + " containers" : std::string(" as processes");
    struct Series {
      std::vector<double> totals, setups, spawns, configs, stops, cpus;
    };
    std::vector<Series> results(discoveries.size());
    std::vector<double> sleeps;
    // The server's UDP port follows the domain (11900 + domain: the tests' convention), so
    // benches on different domains do not collide.
    const std::string server = "127.0.0.1:" + std::to_string(11900 + dom);
    std::printf("--- %d components%s (%d pairs), %d runs, domain %d%s, discovery %s\n", n, what.c_str(), n / 2, runs,
                dom, transport.empty() ? "" : (", PLIANT_TRANSPORT=" + transport).c_str(),
                discovery == "both" ? "simple and server (alternated)" : discovery.c_str());
    for (int run = 0; run < runs; ++run) {
      sleeps.push_back(spawn_sleeps(n));
      for (std::size_t k = 0; k < discoveries.size(); ++k) {
        const bool with_server = discoveries[k] == "server";
        const std::string log =
            log_dir.empty() ? std::string()
                            : (fs::path(log_dir) / ("launch" + std::to_string(n) + (boxes ? "c" : "") +
                                                    (with_server ? "s" : "") + "_" + std::to_string(run + 1) + ".log"))
                                  .string();
        const LaunchRun r = launch_once(pliant, file, n, dom, transport, log, boxes, with_server ? server : "");
        if (!r.all_active) {
          std::printf("run %d (%s): FAILED: %s\n", run + 1, discoveries[k].c_str(), r.failure.c_str());
          all_ok = false;
          continue;
        }
        std::printf("run %2d (%s): all active %s s (setup %s, spawned %s, configured %s; stop %s s; CPU s: "
                    "components %s, launcher %s); %d sleeps %s s\n",
                    run + 1, discoveries[k].c_str(), fmt_s(*r.all_active).c_str(), fmt_s(r.setup).c_str(),
                    fmt_s(r.spawned).c_str(), fmt_s(r.configured).c_str(), fmt_s(r.stop).c_str(),
                    fmt_s(r.components_cpu).c_str(), fmt_s(r.launcher_cpu).c_str(), n, fmt_s(sleeps.back()).c_str());
        std::fflush(stdout);
        Series& x = results[k];
        x.totals.push_back(*r.all_active);
        x.setups.push_back(r.setup);
        x.spawns.push_back(r.spawned);
        x.configs.push_back(r.configured);
        x.stops.push_back(r.stop);
        x.cpus.push_back(r.components_cpu);
      }
    }
    const Stats b = stats(sleeps);
    std::printf("%d sleeps (baseline, fork+exec): median %s s, p90 %s s, first %s s\n", n, fmt_s(b.median).c_str(),
                fmt_s(b.p90).c_str(), fmt_s(b.first).c_str());
    for (std::size_t k = 0; k < discoveries.size(); ++k) {
      const Series& x = results[k];
      if (x.totals.empty()) continue;
      const Stats t = stats(x.totals);
      const bool pass = t.median <= target;
      all_ok &= pass;
      const std::string label = what + ", " + discoveries[k] + " discovery";
      std::printf("%d components%s: launch to all active: median %s s, p90 %s s, first %s s, min %s s, max %s s "
                  "(target <= %.1f s): %s; launch / baseline = %.0fx\n",
                  n, label.c_str(), fmt_s(t.median).c_str(), fmt_s(t.p90).c_str(), fmt_s(t.first).c_str(),
                  fmt_s(t.min).c_str(), fmt_s(t.max).c_str(), target, pass ? "PASS" : "FAIL", t.median / b.median);
      std::printf("%d components%s: phases (median, s from launcher spawn): setup %s, last spawned %s, last "
                  "configured %s, all active %s; stop %s s after SIGINT; CPU of the components by all active %s s "
                  "(%s s each)\n",
                  n, label.c_str(), fmt_s(stats(x.setups).median).c_str(), fmt_s(stats(x.spawns).median).c_str(),
                  fmt_s(stats(x.configs).median).c_str(), fmt_s(t.median).c_str(), fmt_s(stats(x.stops).median).c_str(),
                  fmt_s(stats(x.cpus).median).c_str(), fmt_s(stats(x.cpus).median / n).c_str());
    }
    std::fflush(stdout);
  }
  return all_ok ? 0 : 1;
}
