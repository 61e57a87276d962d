// CPU of a one-host deployment per transport mode (issue 13 §4, the same-host double send):
// `pliant launch deployments/needle_insertion.xml` for --duration seconds of wall time in
//   shm      PLIANT_TRANSPORT=shm (user data over shared memory only; the baseline),
//   old      PLIANT_TRANSPORT=shm+udp, PLIANT_SAME_HOST_USER_DATA=shm+udp (Fast DDS 2.9's own:
//            every same-host sample over shared memory and UDP),
//   default  PLIANT_TRANSPORT=shm+udp (same-host user data over shared memory only, UDP for
//            UDP-only participants and other hosts; runtime::DdsOptions::same_host_user_data),
// interleaved (shm, old, default, shm, ...) so that a load change on the machine hits every mode.
// CPU is user + system time of the launcher and every process it started and reaped
// (wait4's rusage of the launcher includes its reaped children), i.e. the whole deployment.
// Prints each run, then per mode the median CPU seconds, % of one core, and the ratio to shm.
//
//   build/bench/transport_cpu_bench [--runs N] [--duration S] [--domain D] [--rtf R]
//                                   [--modes shm,old,default]
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "tools/cli/arg_reader.hpp"

namespace {

namespace fs = std::filesystem;

struct Mode {
  std::string name;
  std::string transport;
  std::string same_host_user_data;  // empty: unset (the runtime's default)
};

struct Run {
  double cpu_s = 0;
  double wall_s = 0;
  int exit_code = 0;
};

Run launch(const std::string& pliant, const std::string& deployment, const Mode& mode, int domain, double rtf,
           double duration) {
  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    ::setenv("PLIANT_TRANSPORT", mode.transport.c_str(), 1);
    if (mode.same_host_user_data.empty()) ::unsetenv("PLIANT_SAME_HOST_USER_DATA");
    else ::setenv("PLIANT_SAME_HOST_USER_DATA", mode.same_host_user_data.c_str(), 1);
    if (!std::getenv("BENCH_VERBOSE")) {
      const int devnull = ::open("/dev/null", O_WRONLY);
      if (devnull >= 0) {
        ::dup2(devnull, 1);
        ::dup2(devnull, 2);
      }
    }
    char rtf_arg[64], dur_arg[64];
    std::snprintf(rtf_arg, sizeof rtf_arg, "rtf:=%g", rtf);
    std::snprintf(dur_arg, sizeof dur_arg, "%g", duration);
    const std::string domain_arg = "domain:=" + std::to_string(domain);
    // The nominal curvature: no calibration record needed, every mode does the same work.
    ::execl(pliant.c_str(), pliant.c_str(), "launch", deployment.c_str(), domain_arg.c_str(), rtf_arg,
            "curvature_file:=", "--duration", dur_arg, static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  struct rusage ru {};
  if (::wait4(pid, &status, 0, &ru) != pid) throw std::runtime_error("wait4 failed");
  Run r;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.cpu_s = static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
            static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec) * 1e-6;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

int main(int argc, char** argv) {
  int runs = 3, domain = 52;
  double duration = 20, rtf = 5;
  std::string modes_arg = "shm,old,default";
  pliant::cli::ArgReader args(argc, argv, "transport_cpu_bench",
                              "usage: transport_cpu_bench [--runs N] [--duration S] [--domain D] [--rtf R] "
                              "[--modes shm,old,default]");
  while (args.next()) {
    if (args.is("--runs")) runs = static_cast<int>(args.integer(1, 1000));
    else if (args.is("--duration")) duration = args.number(1, 3600);
    else if (args.is("--domain")) domain = static_cast<int>(args.integer(0, 230));
    else if (args.is("--rtf")) rtf = args.number(0.01, 1000);
    else if (args.is("--modes")) modes_arg = args.value();
    else args.unknown();
  }
  const std::map<std::string, Mode> known{{"shm", {"shm", "shm", ""}},
                                          {"old", {"old", "shm+udp", "shm+udp"}},
                                          {"default", {"default", "shm+udp", ""}}};
  std::vector<Mode> modes;
  std::stringstream ss(modes_arg);
  for (std::string tok; std::getline(ss, tok, ',');) {
    auto it = known.find(tok);
    if (it == known.end()) {
      std::fprintf(stderr, "--modes: unknown mode '%s' (expected shm, old, default)\n", tok.c_str());
      return 2;
    }
    modes.push_back(it->second);
  }
  const fs::path self = fs::read_symlink("/proc/self/exe");
  const fs::path build = self.parent_path().parent_path();
  const std::string pliant = (build / "bin" / "pliant").string();
  const char* src = std::getenv("PLIANT_SOURCE_DIR");
  const fs::path source = src && *src ? fs::path(src) : build.parent_path();
  const std::string deployment = (source / "deployments" / "needle_insertion.xml").string();
  if (!fs::exists(pliant) || !fs::exists(deployment)) {
    std::fprintf(stderr, "missing %s or %s (set PLIANT_SOURCE_DIR)\n", pliant.c_str(), deployment.c_str());
    return 2;
  }
  std::printf("needle_insertion, rtf %g, %g s per run, %d runs per mode, domain %d\n", rtf, duration, runs, domain);
  std::printf("%-8s %4s %8s %8s %6s\n", "mode", "run", "cpu_s", "wall_s", "exit");
  std::map<std::string, std::vector<double>> cpu, core;
  for (int run = 0; run < runs; ++run) {
    for (const Mode& m : modes) {
      const Run r = launch(pliant, deployment, m, domain, rtf, duration);
      std::printf("%-8s %4d %8.2f %8.2f %6d\n", m.name.c_str(), run + 1, r.cpu_s, r.wall_s, r.exit_code);
      std::fflush(stdout);
      cpu[m.name].push_back(r.cpu_s);
      core[m.name].push_back(100.0 * r.cpu_s / r.wall_s);
    }
  }
  const double base = cpu.count("shm") ? median(cpu["shm"]) : 0;
  std::printf("\n%-8s %12s %12s %12s\n", "mode", "median_cpu_s", "core_pct", "ratio_to_shm");
  for (const Mode& m : modes) {
    const double c = median(cpu[m.name]);
    if (base > 0) std::printf("%-8s %12.2f %12.1f %12.3f\n", m.name.c_str(), c, median(core[m.name]), c / base);
    else std::printf("%-8s %12.2f %12.1f %12s\n", m.name.c_str(), c, median(core[m.name]), "-");
  }
  return 0;
}
