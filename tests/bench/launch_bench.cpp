// Time from `pliant launch` to all components active, for the 8-component deployment
// launch8.xml (target <= 1.5 s): wall time from spawning the launcher to its
// "all 8 components active" line (which it prints once every status shows ACTIVE).
//
//   build/bench/launch_bench [--runs N] [--domain D]
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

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

  std::vector<double> times;
  for (int run = 0; run < runs; ++run) {
    int out[2];
    if (pipe(out) != 0) return 1;
    const auto t0 = std::chrono::steady_clock::now();
    const pid_t pid = fork();
    if (pid == 0) {
      dup2(out[1], 1);
      close(out[0]);
      freopen("/dev/null", "w", stderr);
      const std::string d = "domain:=" + std::to_string(domain);
      execl(pliant.c_str(), pliant.c_str(), "launch", file.c_str(), d.c_str(), "--duration", "30", nullptr);
      _exit(127);
    }
    close(out[1]);
    FILE* in = fdopen(out[0], "r");
    char line[4096];
    double elapsed = -1;
    while (fgets(line, sizeof line, in)) {
      if (std::string(line).find("all 8 components active") != std::string::npos) {
        elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        break;
      }
    }
    kill(pid, SIGINT);
    while (fgets(line, sizeof line, in)) {
    }
    fclose(in);
    int status = 0;
    waitpid(pid, &status, 0);
    std::printf("run %d: %s\n", run + 1, elapsed < 0 ? "no 'all active' line" : (std::to_string(elapsed) + " s").c_str());
    if (elapsed > 0) times.push_back(elapsed);
  }
  if (times.empty()) return 1;
  std::sort(times.begin(), times.end());
  std::printf("launch to all 8 active: median %.3f s, min %.3f s, max %.3f s (target <= 1.5 s)\n",
              times[times.size() / 2], times.front(), times.back());
  return 0;
}
