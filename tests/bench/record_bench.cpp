// record_bench: `pliant record` under the issue-18 loads (not part of the pass/fail suite).
//
//   build/bench/record_bench [--case small|camera|all] [--seconds S] [--camera-seconds S]
//                            [--dir DIR] [--domain D]
//
// small:  10 topics x 1 kHz x 256 B for --seconds (default 60): samples published vs
//         recorded, lost (DDS sample-lost + the recorder's queue), the recorder's CPU (user +
//         system s over wall s, from wait4).
// camera: 1936x1456x3 bgr8 frames at 30 Hz (~254 MB/s) for --camera-seconds (default 10),
//         once with --compression none and once with lz4: recorded MB/s, lost, CPU, against
//         `dd` writing the same number of bytes to the same directory in the same run
//         (ratio = recorder MB/s / dd MB/s; the recorder cannot exceed the 254 MB/s offered,
//         so the ratio also says how much of the disk's bandwidth a recording takes).
// --dir: where files go (default /dev/shm: tmpfs, the 0-lost condition for camera).
// Domains 187 (small), 188 (camera); the publisher is tests' record_test_publisher.

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tools/pliant/bag/mcap_reader.hpp"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using Steady = std::chrono::steady_clock;

struct Proc {
  pid_t pid = -1;
  std::string out;
};

Proc spawn(std::vector<std::string> args, const std::string& out) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, (out + ".err").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  Proc p;
  p.out = out;
  if (posix_spawn(&p.pid, argv[0], &fa, nullptr, argv.data(), environ) != 0) {
    std::fprintf(stderr, "record_bench: cannot start %s\n", args[0].c_str());
    std::exit(1);
  }
  posix_spawn_file_actions_destroy(&fa);
  return p;
}

struct Exit {
  int code = -1;
  double cpu_s = 0;
};

Exit wait_proc(Proc& p) {
  int status = 0;
  rusage ru{};
  ::wait4(p.pid, &status, 0, &ru);
  p.pid = -1;
  Exit e;
  e.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  e.cpu_s = ru.ru_utime.tv_sec + ru.ru_utime.tv_usec * 1e-6 + ru.ru_stime.tv_sec + ru.ru_stime.tv_usec * 1e-6;
  return e;
}

std::string text(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

unsigned long long published_total(const std::string& out) {
  unsigned long long total = 0;
  std::istringstream in(out);
  for (std::string line; std::getline(in, line);) {
    char topic[256];
    unsigned long long n = 0;
    if (std::sscanf(line.c_str(), "published %255s %llu", topic, &n) == 2) total += n;
  }
  return total;
}

struct Run {
  unsigned long long published = 0, recorded = 0, lost = 0;
  double wall_s = 0, cpu_s = 0, bytes = 0;
  int rc = -1;
};

/// Starts the recorder, then the publisher (which waits for it), then stops the recorder.
Run run(int domain, const std::vector<std::string>& pub_args, const std::string& file, const std::string& compression,
        const std::string& dir, const std::string& tag) {
  const std::string tool = PLIANT_TOOL_PATH;
  fs::remove(file);
  Proc rec = spawn({tool, "record", "--all", "--exclude", "^pliant/", "--quiet", "--domain", std::to_string(domain), "-o",
                    file, "--compression", compression, "--queue-mb", "1024"},
                   dir + "/record_bench_recorder_" + tag + ".log");
  std::vector<std::string> pa{PLIANT_RECORD_TEST_PUBLISHER, "--domain", std::to_string(domain), "--wait-readers", "20",
                              "--linger", "1"};
  pa.insert(pa.end(), pub_args.begin(), pub_args.end());
  Proc pub = spawn(pa, dir + "/record_bench_publisher_" + tag + ".log");
  const auto t0 = Steady::now();
  const Exit pe = wait_proc(pub);
  ::kill(rec.pid, SIGINT);
  const Exit re = wait_proc(rec);
  Run r;
  r.wall_s = std::chrono::duration<double>(Steady::now() - t0).count();
  r.cpu_s = re.cpu_s;
  r.rc = re.code;
  r.published = published_total(text(pub.out));
  if (pe.code != 0) std::fprintf(stderr, "record_bench: publisher exit %d: %s\n", pe.code, text(pub.out + ".err").c_str());
  try {
    pliant::bag::McapReader reader(file);
    const auto st = reader.summary().statistics.value_or(pliant::bag::Statistics{});
    r.recorded = st.message_count;
    r.bytes = static_cast<double>(fs::file_size(file));
    for (const auto& m : reader.metadata()) {
      if (m.name == "pliant.record" && m.metadata.count("lost")) r.lost = std::stoull(m.metadata.at("lost"));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "record_bench: %s: %s\n", file.c_str(), e.what());
  }
  return r;
}

double dd_mb_per_s(const std::string& dir, double bytes) {
  const std::string f = dir + "/record_bench_dd.bin";
  const long long mib = static_cast<long long>(bytes / (1 << 20)) + 1;
  const std::string cmd = "dd if=/dev/zero of=" + f + " bs=1M count=" + std::to_string(mib) + " conv=fsync 2>/dev/null";
  const auto t0 = Steady::now();
  if (std::system(cmd.c_str()) != 0) std::fprintf(stderr, "record_bench: dd failed\n");
  const double s = std::chrono::duration<double>(Steady::now() - t0).count();
  fs::remove(f);
  return static_cast<double>(mib) * (1 << 20) / s / 1e6;
}

}  // namespace

int main(int argc, char** argv) {
  std::string which = "all", dir = "/dev/shm";
  double seconds = 60, camera_seconds = 10;
  int domain = 187;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&] {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "record_bench: %s needs a value\n", a.c_str());
        std::exit(64);
      }
      return std::string(argv[++i]);
    };
    if (a == "--case") which = value();
    else if (a == "--seconds") seconds = std::atof(value().c_str());
    else if (a == "--camera-seconds") camera_seconds = std::atof(value().c_str());
    else if (a == "--dir") dir = value();
    else if (a == "--domain") domain = std::atoi(value().c_str());
    else {
      std::fprintf(stderr, "usage: record_bench [--case small|camera|all] [--seconds S] [--camera-seconds S] [--dir D] [--domain D]\n");
      return 64;
    }
  }
  int failures = 0;
  if (which == "small" || which == "all") {
    const long long count = static_cast<long long>(seconds * 1000);
    const Run r = run(domain, {"--topics", "10", "--prefix", "bench/t", "--rate", "1000", "--size", "256", "--count",
                               std::to_string(count)},
                      dir + "/record_bench_small.mcap", "zstd", dir, "small");
    std::printf("small: 10 topics x 1 kHz x 256 B, %.0f s: published %llu recorded %llu lost %llu; recorder CPU %.1f s "
                "over %.1f s wall = %.1f %% of one core; file %.1f MB (zstd)\n",
                seconds, r.published, r.recorded, r.lost, r.cpu_s, r.wall_s, 100 * r.cpu_s / r.wall_s, r.bytes / 1e6);
    failures += r.recorded != r.published || r.lost != 0;
  }
  if (which == "camera" || which == "all") {
    const long long count = static_cast<long long>(camera_seconds * 30);
    for (const char* c : {"none", "lz4"}) {
      const Run r = run(domain + 1, {"--topic", "bench/camera", "--image", "1936x1456", "--rate", "30", "--count",
                                     std::to_string(count), "--profile", "large"},
                        dir + "/record_bench_camera.mcap", c, dir, std::string("camera_") + c);
      // The same bytes: the frames the recorder took (uncompressed), per second of recording.
      const double frame = 1936.0 * 1456 * 3 + 64;
      const double raw = static_cast<double>(r.recorded) * frame;
      const double mb_s = raw / 1e6 / camera_seconds;
      const double dd = dd_mb_per_s(dir, raw);
      std::printf("camera %s: 1936x1456x3 at 30 Hz, %.0f s: published %llu recorded %llu lost %llu; file %.0f MB, "
                  "frames %.0f MB/s vs dd of the same bytes %.0f MB/s to %s (ratio %.2f); recorder CPU %.1f s over %.1f s wall\n",
                  c, camera_seconds, r.published, r.recorded, r.lost, r.bytes / 1e6, mb_s, dd, dir.c_str(), mb_s / dd,
                  r.cpu_s, r.wall_s);
      failures += std::string(c) == "none" && (r.recorded != r.published || r.lost != 0);
    }
    fs::remove(dir + "/record_bench_camera.mcap");
  }
  fs::remove(dir + "/record_bench_small.mcap");
  return failures ? 1 : 0;
}
