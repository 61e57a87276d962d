// `pliant topic list|info|echo|hz|bw` and `pliant ps` end to end: real component processes
// (test_talker, test_listener) and a bare test publisher on their own DDS domains, the tool
// run as a process, assertions on its stdout/stderr and exit status.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

extern char** environ;

namespace {

using json = nlohmann::json;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

// Domains 210..222, one per test case (ctest runs each case as its own process, possibly in
// parallel): 210 + index, TopicWithTalker's cases 6..12, the others 1..5. Overridable for
// machines that reserve a range.
int domain(int index) {
  int base = 210;
  if (const char* env = std::getenv("PLIANT_TOPIC_TEST_DOMAIN_BASE")) base = std::atoi(env);
  return base + index;
}
std::string domain_arg(int index) { return std::to_string(domain(index)); }

class SuiteEnvironment : public ::testing::Environment {
 public:
  void TearDown() override {
    // Killed processes cannot remove their shared-memory segments and port locks.
    if (std::system("fastdds shm clean > /dev/null 2>&1") != 0) std::fprintf(stderr, "note: 'fastdds shm clean' failed\n");
  }
};
const auto* const g_env = ::testing::AddGlobalTestEnvironment(new SuiteEnvironment);

struct Result {
  int exit_code = -1;
  std::string out;
  std::string err;
  std::vector<std::string> lines() const {
    std::vector<std::string> v;
    std::size_t start = 0;
    while (start < out.size()) {
      const auto nl = out.find('\n', start);
      v.push_back(out.substr(start, nl == std::string::npos ? std::string::npos : nl - start));
      if (nl == std::string::npos) break;
      start = nl + 1;
    }
    return v;
  }
};

/// A child process with stdout and stderr on pipes; killed (SIGINT, then SIGKILL) if still
/// running when destroyed.
class Child {
 public:
  explicit Child(std::vector<std::string> args) {
    int out[2], err[2];
    if (::pipe2(out, O_CLOEXEC) != 0 || ::pipe2(err, O_CLOEXEC) != 0) throw std::runtime_error("pipe");
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, out[1], 1);
    posix_spawn_file_actions_adddup2(&fa, err[1], 2);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (posix_spawn(&pid_, argv[0], &fa, nullptr, argv.data(), environ) != 0) {
      throw std::runtime_error("cannot start " + args[0]);
    }
    posix_spawn_file_actions_destroy(&fa);
    ::close(out[1]);
    ::close(err[1]);
    out_fd_ = out[0];
    err_fd_ = err[0];
  }
  ~Child() {
    if (pid_ > 0 && !exited_) {
      ::kill(pid_, SIGINT);
      if (!wait_exit(5s)) {
        ::kill(pid_, SIGKILL);
        wait_exit(5s);
      }
    }
    if (out_fd_ >= 0) ::close(out_fd_);
    if (err_fd_ >= 0) ::close(err_fd_);
  }
  pid_t pid() const { return pid_; }

  /// Reads both pipes until the child exits or `timeout`; then kills it. Returns its result.
  Result finish(std::chrono::milliseconds timeout) {
    const auto end = Clock::now() + timeout;
    while (!exited_ && Clock::now() < end) {
      pump(20);
      reap();
    }
    if (!exited_) {
      ADD_FAILURE() << "process " << pid_ << " did not exit within " << timeout.count() << " ms";
      ::kill(pid_, SIGKILL);
      wait_exit(5s);
    }
    while (pump(0)) {
    }
    Result r;
    r.exit_code = status_;
    r.out = out_;
    r.err = err_;
    return r;
  }
  /// Output so far (non-blocking).
  std::string out_so_far() {
    pump(0);
    return out_;
  }

 private:
  bool pump(int timeout_ms) {
    pollfd fds[2] = {{out_fd_, POLLIN, 0}, {err_fd_, POLLIN, 0}};
    if (::poll(fds, 2, timeout_ms) <= 0) return false;
    bool any = false;
    char buf[65536];
    for (int i = 0; i < 2; ++i) {
      if (fds[i].revents & (POLLIN | POLLHUP)) {
        const ssize_t n = ::read(fds[i].fd, buf, sizeof buf);
        if (n > 0) {
          (i == 0 ? out_ : err_).append(buf, static_cast<std::size_t>(n));
          any = true;
        }
      }
    }
    return any;
  }
  void reap() {
    int st = 0;
    if (::waitpid(pid_, &st, WNOHANG) == pid_) {
      exited_ = true;
      status_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    }
  }
  bool wait_exit(std::chrono::milliseconds timeout) {
    const auto end = Clock::now() + timeout;
    while (!exited_ && Clock::now() < end) {
      pump(10);
      reap();
    }
    return exited_;
  }

  pid_t pid_ = -1;
  int out_fd_ = -1, err_fd_ = -1;
  bool exited_ = false;
  int status_ = -1;
  std::string out_, err_;
};

std::string bin(const char* name) { return std::string(PLIANT_BIN_DIR) + "/" + name; }

Result tool(std::vector<std::string> args, std::chrono::milliseconds timeout = 20s) {
  args.insert(args.begin(), PLIANT_TOPIC_TOOL_PATH);
  Child c(args);
  return c.finish(timeout);
}

std::unique_ptr<Child> talker(int d, const std::string& name, double rate, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args{bin("test_talker"), "--name", name, "--domain", domain_arg(d), "--autostart",
                                "--param", "rate=" + std::to_string(rate)};
  args.insert(args.end(), extra.begin(), extra.end());
  return std::make_unique<Child>(args);
}

std::unique_ptr<Child> listener(int d, const std::string& name, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args{bin("test_listener"), "--name", name, "--domain", domain_arg(d), "--autostart",
                                "--param", "expect=1000000"};
  args.insert(args.end(), extra.begin(), extra.end());
  return std::make_unique<Child>(args);
}

std::unique_ptr<Child> publisher(int d, const std::vector<std::string>& extra) {
  std::vector<std::string> args{PLIANT_TOPIC_TEST_PUBLISHER, "--domain", domain_arg(d)};
  args.insert(args.end(), extra.begin(), extra.end());
  return std::make_unique<Child>(args);
}

// Waits until the publisher printed its payload size (its writer exists).
std::size_t publisher_payload_bytes(Child& p) {
  const auto end = Clock::now() + 10s;
  while (Clock::now() < end) {
    const std::string out = p.out_so_far();
    const auto at = out.find("payload_bytes=");
    if (at != std::string::npos && out.find('\n', at) != std::string::npos) {
      return std::stoul(out.substr(at + 14));
    }
    std::this_thread::sleep_for(20ms);
  }
  ADD_FAILURE() << "publisher did not start";
  return 0;
}

json last_json_line(const Result& r) {
  const auto lines = r.lines();
  for (auto it = lines.rbegin(); it != lines.rend(); ++it) {
    if (!it->empty()) return json::parse(*it);
  }
  return json();
}

constexpr double kTalkerRate = 50.0;

// A 50 Hz talker on the test's own domain.
class TopicWithTalker : public ::testing::Test {
 protected:
  void SetUp() override {
    static const std::map<std::string, int> kDomainIndex = {
        {"ListShowsChatterWithTypeAndOneWriter", 6},  {"EchoPrintsIncreasingSamplesAsJsonLines", 7},
        {"EchoDecodesTheKeyedLatchedStatusTopic", 8}, {"HzMatchesTheTalkerRate", 9},
        {"PsListsTheTalkerActiveWithAFreshHeartbeat", 10}, {"PsShowsTheIncompatibleQosBothPortsCounted", 11},
        {"InfoOnACompatibleTopicHasNoWarning", 12}};
    const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    const auto it = kDomainIndex.find(name);
    ASSERT_NE(it, kDomainIndex.end()) << "give " << name << " its own domain index";
    d_ = it->second;
    talker_ = talker(d_, "talker", kTalkerRate);
  }
  std::string dom() const { return domain_arg(d_); }

  int d_ = 0;
  std::unique_ptr<Child> talker_;
};

TEST_F(TopicWithTalker, ListShowsChatterWithTypeAndOneWriter) {
  const Result r = tool({"topic", "list", "--domain", dom(), "--wait", "1", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json topics = last_json_line(r);
  bool chatter = false, status = false;
  for (const auto& t : topics) {
    if (t["name"] == "chatter") {
      chatter = true;
      EXPECT_EQ(t["types"], json::array({"pliant::common::VectorStamped"}));
      EXPECT_EQ(t["writers"], 1);
      EXPECT_EQ(t["readers"], 0);
    }
    if (t["name"] == "pliant/status") status = true;
  }
  EXPECT_TRUE(chatter) << r.out;
  EXPECT_TRUE(status) << r.out;

  const Result text = tool({"topic", "list", "--domain", dom(), "--wait", "1"});
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_NE(text.out.find("TOPIC"), std::string::npos);
  EXPECT_NE(text.out.find("pliant::common::VectorStamped"), std::string::npos);
}

TEST_F(TopicWithTalker, EchoPrintsIncreasingSamplesAsJsonLines) {
  const Result r = tool({"topic", "echo", "chatter", "--count", "3", "--domain", dom(), "--timeout", "10"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto lines = r.lines();
  ASSERT_EQ(lines.size(), 3u) << r.out;
  double last_value = -1;
  std::int64_t last_seq = -1;
  for (const auto& line : lines) {
    const json s = json::parse(line);
    ASSERT_EQ(s["data"].size(), 2u) << line;
    EXPECT_GT(s["data"][0].get<double>(), last_value);
    EXPECT_GT(s["header"]["seq"].get<std::int64_t>(), last_seq);
    EXPECT_EQ(s["header"]["frame_id"], "test");
    last_value = s["data"][0];
    last_seq = s["header"]["seq"];
  }

  const Result stamped = tool({"topic", "echo", "chatter", "--once", "--timestamp", "--domain", dom()});
  ASSERT_EQ(stamped.exit_code, 0) << stamped.err;
  const json s = last_json_line(stamped);
  EXPECT_GT(s["source_timestamp_ns"].get<std::int64_t>(), 1'600'000'000'000'000'000);
  EXPECT_TRUE(s["sample"]["header"].is_object());

  const Result yaml = tool({"topic", "echo", "chatter", "--once", "--yaml", "--domain", dom()});
  ASSERT_EQ(yaml.exit_code, 0) << yaml.err;
  EXPECT_EQ(yaml.out.rfind("---\nheader:\n  stamp_ns: ", 0), 0u) << yaml.out;
  EXPECT_NE(yaml.out.find("\ndata: ["), std::string::npos) << yaml.out;
}

TEST_F(TopicWithTalker, EchoDecodesTheKeyedLatchedStatusTopic) {
  const Result r = tool({"topic", "echo", "pliant/status", "--once", "--domain", dom(), "--timeout", "10"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json s = last_json_line(r);
  EXPECT_EQ(s["name"], "talker");
  EXPECT_EQ(s["type"], "test_talker");
  EXPECT_EQ(s["state"], "ACTIVE");
  EXPECT_EQ(s["pid"], talker_->pid());
}

TEST_F(TopicWithTalker, HzMatchesTheTalkerRate) {
  // Measure a talker that is up: its first period after the start is not its rate.
  ASSERT_EQ(tool({"topic", "echo", "chatter", "--once", "--domain", dom(), "--timeout", "10"}).exit_code, 0);
  const Result r = tool({"topic", "hz", "chatter", "--domain", dom(), "--duration", "2.5", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json s = last_json_line(r);
  ASSERT_TRUE(s.contains("rate_hz")) << r.out;
  EXPECT_NEAR(s["rate_hz"].get<double>(), kTalkerRate, 0.15 * kTalkerRate) << r.out;
  EXPECT_GT(s["samples"].get<int>(), 70);
  EXPECT_LE(s["period_min_s"].get<double>(), s["period_mean_s"].get<double>());
  EXPECT_GE(s["period_max_s"].get<double>(), s["period_mean_s"].get<double>());
}

TEST_F(TopicWithTalker, PsListsTheTalkerActiveWithAFreshHeartbeat) {
  const Result r = tool({"ps", "--domain", dom(), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json list = last_json_line(r);
  ASSERT_EQ(list.size(), 1u) << r.out;
  const json& t = list[0];
  EXPECT_EQ(t["name"], "talker");
  EXPECT_EQ(t["type"], "test_talker");
  EXPECT_EQ(t["pid"], talker_->pid());
  EXPECT_EQ(t["state"], "active");
  EXPECT_EQ(t["alive"], true);
  EXPECT_GE(t["heartbeat_age_s"].get<double>(), -0.5);
  EXPECT_LT(t["heartbeat_age_s"].get<double>(), 1.5);  // heartbeats every 0.5 s
  EXPECT_EQ(t["unmatched_inputs"], json::array());
  EXPECT_EQ(t["run_id"], "");  // started by hand, not by a launcher
  EXPECT_TRUE(t["timer_overruns"].is_number_unsigned()) << t;  // a loaded machine may make some
  EXPECT_EQ(t["port_faults"], json::array());

  const Result table = tool({"ps", "--domain", dom()});
  ASSERT_EQ(table.exit_code, 0) << table.err;
  EXPECT_NE(table.out.find("NAME"), std::string::npos);
  EXPECT_NE(table.out.find("FAULTS"), std::string::npos);
  EXPECT_NE(table.out.find("talker"), std::string::npos);
  EXPECT_NE(table.out.find("active"), std::string::npos);
}

// A reader asking for more than the talker offers (transient-local from a volatile writer):
// both components count the refused match and ps shows it on both ports.
TEST_F(TopicWithTalker, PsShowsTheIncompatibleQosBothPortsCounted) {
  auto l = listener(d_, "strict", {"--qos", "in=latched"});
  json list;
  auto faults_of = [&](const std::string& name) {
    for (const auto& c : list) {
      if (c["name"] == name) return c["port_faults"];
    }
    return json::array();
  };
  const auto deadline = Clock::now() + 15s;
  while (Clock::now() < deadline) {
    const Result r = tool({"ps", "--domain", dom(), "--json", "--wait", "0.5"});
    if (r.exit_code == 0) list = last_json_line(r);
    if (!faults_of("strict").empty() && !faults_of("talker").empty()) break;
  }
  const json strict = faults_of("strict"), talker = faults_of("talker");
  ASSERT_EQ(strict.size(), 1u) << list.dump();
  EXPECT_EQ(strict[0]["port"], "in");
  EXPECT_EQ(strict[0]["topic"], "chatter");
  EXPECT_GE(strict[0]["incompatible_qos"].get<int>(), 1) << strict.dump();
  ASSERT_EQ(talker.size(), 1u) << list.dump();
  EXPECT_EQ(talker[0]["port"], "out");
  EXPECT_GE(talker[0]["incompatible_qos"].get<int>(), 1) << talker.dump();
  const Result table = tool({"ps", "--domain", dom()});
  EXPECT_NE(table.out.find("in(chatter):qos="), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("out(chatter):qos="), std::string::npos) << table.out;
}

TEST_F(TopicWithTalker, InfoOnACompatibleTopicHasNoWarning) {
  auto l = listener(d_, "listener");
  const Result r = tool({"topic", "info", "chatter", "--domain", dom(), "--wait", "1.5"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("writers: 1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("readers: 1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("participant: talker"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("reliability: RELIABLE"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("WARN"), std::string::npos) << r.out;
}

TEST(Topic, InfoWarnsOnIncompatibleQosAndTypes) {
  // A best-effort writer, a reliable reader, a transient-local reader, and a writer of another
  // type on the same topic.
  auto w = talker(2, "fast_talker", 20, {"--qos", "out=sensor"});
  auto reliable = listener(2, "reliable_listener");
  auto latched = listener(2, "latched_listener", {"--qos", "in=latched"});
  auto other = publisher(2, {"--topic", "chatter", "--type", "payload", "--size", "4"});
  const Result r = tool({"topic", "info", "chatter", "--domain", domain_arg(2), "--wait", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("writers: 2"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("readers: 2"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("WARN: writer fast_talker"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("-> reader reliable_listener"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("BEST_EFFORT writer cannot serve a RELIABLE reader"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("VOLATILE writer cannot serve a TRANSIENT_LOCAL reader"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("type name mismatch: writer has pliant::test::Payload, reader has "
                       "pliant::common::VectorStamped"),
            std::string::npos)
      << r.out;

  // Same discovery window as above: on a loaded machine 1 s can miss the second writer.
  const Result j = tool({"topic", "info", "chatter", "--domain", domain_arg(2), "--wait", "2", "--json"});
  ASSERT_EQ(j.exit_code, 0) << j.err;
  const json info = last_json_line(j);
  EXPECT_EQ(info["types"].size(), 2u);
  // talker: reliability x2 + durability; payload writer: type x2 + durability.
  EXPECT_EQ(info["warnings"].size(), 6u) << j.out;
}

TEST(Topic, InfoWarnsOnADeadlineOfferedLongerThanRequested) {
  // Deadlines travel in discovery: a writer offering 0.5 s and a reader asking for 0.1 s.
  auto p = publisher(5, {"--topic", "cmd", "--deadline", "0.5", "--reader-deadline", "0.1"});
  publisher_payload_bytes(*p);
  // info collects for the whole --wait: long enough for discovery on a loaded machine.
  const Result r = tool({"topic", "info", "cmd", "--domain", domain_arg(5), "--wait", "2.5", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json info = last_json_line(r);
  ASSERT_EQ(info["writers"].size(), 1u) << r.out;
  EXPECT_EQ(info["writers"][0]["deadline"], "0.5 s");
  EXPECT_EQ(info["readers"][0]["deadline"], "0.1 s");
  ASSERT_EQ(info["warnings"].size(), 1u) << r.out;
  EXPECT_EQ(info["warnings"][0]["reason"], "deadline: writer offers 0.5 s but reader requests 0.1 s");
}

TEST(Topic, BandwidthAndRateOfImageSizedSamples) {
  constexpr double kRate = 20;
  constexpr int kDoubles = 200'000;  // 1.6 MB per sample
  auto p = publisher(1, {"--topic", "big", "--profile", "large", "--rate", "20", "--size", std::to_string(kDoubles)});
  const std::size_t bytes = publisher_payload_bytes(*p);
  ASSERT_GT(bytes, 8u * kDoubles);

  const Result bw = tool({"topic", "bw", "big", "--domain", domain_arg(1), "--duration", "2.5", "--window", "40", "--json"});
  ASSERT_EQ(bw.exit_code, 0) << bw.err;
  // The tool reports the transports it uses; large samples must go over the 32 MiB segment.
  EXPECT_NE(bw.err.find("SHM (segment 32.0 MiB)"), std::string::npos) << bw.err;
  const json b = last_json_line(bw);
  ASSERT_TRUE(b.contains("bytes_per_s")) << bw.out;
  EXPECT_EQ(b["size_mean_bytes"].get<double>(), static_cast<double>(bytes));
  EXPECT_EQ(b["size_max_bytes"].get<std::size_t>(), bytes);
  EXPECT_NEAR(b["bytes_per_s"].get<double>(), bytes * kRate, 0.15 * bytes * kRate) << bw.out;
  EXPECT_NEAR(b["rate_hz"].get<double>(), kRate, 0.15 * kRate) << bw.out;
  std::fprintf(stderr, "[bw] %zu B/sample at %g Hz: %s\n", bytes, kRate, b.dump().c_str());

  const Result hz = tool({"topic", "hz", "big", "--domain", domain_arg(1), "--duration", "2", "--json"});
  ASSERT_EQ(hz.exit_code, 0) << hz.err;
  const json h = last_json_line(hz);
  EXPECT_NEAR(h["rate_hz"].get<double>(), kRate, 0.15 * kRate) << hz.out;
  std::fprintf(stderr, "[hz] %s\n", h.dump().c_str());
}

TEST(Topic, UnknownTypeIsNamedButStillMeasurable) {
  auto p = publisher(3, {"--topic", "opaque", "--type", "payload", "--size", "1000", "--rate", "20"});
  publisher_payload_bytes(*p);
  const Result echo = tool({"topic", "echo", "opaque", "--once", "--domain", domain_arg(3)});
  EXPECT_EQ(echo.exit_code, 1);
  EXPECT_NE(echo.err.find("unknown type pliant::test::Payload"), std::string::npos) << echo.err;
  EXPECT_EQ(echo.out, "");

  // hz/bw need no decoding.
  const Result hz = tool({"topic", "hz", "opaque", "--domain", domain_arg(3), "--duration", "1.5", "--json"});
  ASSERT_EQ(hz.exit_code, 0) << hz.err;
  EXPECT_NEAR(last_json_line(hz)["rate_hz"].get<double>(), 20, 3) << hz.out;
}

TEST(Topic, ExitCodesForMissingTopicsAndBadUsage) {
  const std::string empty = domain_arg(4);
  Result r = tool({"topic", "echo", "nosuch", "--domain", empty, "--wait", "0.5"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("topic 'nosuch' not found on domain " + empty), std::string::npos) << r.err;
  r = tool({"topic", "list", "--domain", empty, "--wait", "0.3"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("nothing discovered"), std::string::npos) << r.err;
  r = tool({"topic", "info", "nosuch", "--domain", empty, "--wait", "0.3"});
  EXPECT_EQ(r.exit_code, 1);
  r = tool({"topic", "hz", "nosuch", "--domain", empty, "--wait", "0.3"});
  EXPECT_EQ(r.exit_code, 1);
  r = tool({"ps", "--domain", empty, "--wait", "0.3", "--json"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.out, "[]\n");

  for (const auto& bad : std::vector<std::vector<std::string>>{{"topic"},
                                                               {"topic", "bogus"},
                                                               {"topic", "echo"},
                                                               {"topic", "echo", "a", "b"},
                                                               {"topic", "hz", "x", "--count", "3"},
                                                               {"topic", "echo", "x", "--count", "0"},
                                                               {"topic", "list", "--domain", "999"},
                                                               {"topic", "list", "--frobnicate"},
                                                               {"topic", "pub", "x"},
                                                               {"topic", "echo", "x", "--rate", "3"},
                                                               {"ps", "extra"}}) {
    r = tool(bad);
    EXPECT_EQ(r.exit_code, 64) << bad[1];  // EX_USAGE, as every pliant command
    EXPECT_NE(r.err.find("usage:"), std::string::npos) << r.err;
  }
  r = tool({"topic", "--help"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("usage: pliant topic"), std::string::npos);
}

}  // namespace
