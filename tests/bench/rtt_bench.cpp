// Runtime overhead benchmark: ping-pong round-trip time between two processes, for
// (a) two raw Fast DDS participants (both answer from the listener thread, same QoS profiles) and
// (b) two pliant component processes (test_pinger <-> test_relay, executor-thread callbacks),
// measured in the same run; prints p50/p99 and the component/raw ratio per payload size.
//
//   build/bench/runtime_rtt_bench [--count N] [--sizes 16,4096,65536] [--domain D]   (domains D, D+1)
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <signal.h>
#include <sys/wait.h>
#include <fcntl.h>
#include <unistd.h>

#include <thread>

#include <algorithm>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

#include "pliant/idl/system_traits.hpp"
#include "pliant/idl/pliant_test_idl_traits.hpp"
#include "pliant/runtime/clock.hpp"
#include "pliant/runtime/dds.hpp"
#include "pliant/runtime/system_topics.hpp"

namespace fdds = eprosima::fastdds::dds;
using pliant::runtime::Clock;
using pliant::runtime::DdsContext;
using pliant::runtime::DdsOptions;
using pliant::test::Payload;

namespace {

class EchoListener : public fdds::DataReaderListener {
 public:
  explicit EchoListener(fdds::DataWriter* out) : out_(out) {}
  void on_data_available(fdds::DataReader* reader) override {
    fdds::SampleInfo info;
    while (reader->take_next_sample(&sample_, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) out_->write(&sample_);
    }
  }

 private:
  fdds::DataWriter* out_;
  Payload sample_;
};

int raw_echo(int domain) {
  DdsOptions o;
  o.domain = domain;
  o.participant_name = "raw_echo";
  DdsContext ctx(o);
  auto* out = ctx.create_writer(ctx.topic<Payload>("pong"), "reliable");
  EchoListener listener(out);
  ctx.create_reader(ctx.topic<Payload>("ping"), "reliable", &listener, fdds::StatusMask::data_available());
  sigset_t s;
  sigemptyset(&s);
  sigaddset(&s, SIGTERM);
  int sig = 0;
  sigwait(&s, &sig);
  return 0;
}

// The raw pinger answers each pong from the listener thread, as the component pinger does from
// its on-sample callback (the DDS thread): the baseline must not pay a thread hop the
// component path does not (a condition-variable hand-off to the main thread made raw Fast DDS
// look 20-25 % slower than the runtime at 16 B).
class PongListener : public fdds::DataReaderListener {
 public:
  PongListener(fdds::DataWriter* out, std::size_t size, int total, int warmup)
      : out_(out), total_(total), warmup_(warmup) {
    ping_.data().assign(size, 0x5a);
    rtts.reserve(static_cast<std::size_t>(total));
  }
  void on_data_available(fdds::DataReader* reader) override {
    fdds::SampleInfo info;
    while (reader->take_next_sample(&pong_, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      const std::int64_t now = Clock::steady_ns();
      std::lock_guard<std::mutex> lock(mutex);
      if (static_cast<std::int64_t>(pong_.id()) != next_id_ - 1) continue;  // a late echo of a re-sent ping
      if (next_id_ > warmup_) rtts.push_back(static_cast<double>(now - pong_.sent_ns()) * 1e-3);
      if (next_id_ >= total_) {
        done = true;
        cv.notify_one();
        continue;
      }
      send_locked();
    }
  }
  void on_subscription_matched(fdds::DataReader*, const fdds::SubscriptionMatchedStatus& s) override {
    std::lock_guard<std::mutex> lock(mutex);
    matched = s.current_count;
    cv.notify_one();
  }
  /// (Re)sends the ping in flight, or the first one.
  void send_locked() {
    ping_.id(static_cast<std::uint64_t>(next_id_++));
    ping_.sent_ns(Clock::steady_ns());
    out_->write(&ping_);
  }
  void resend_locked() {
    --next_id_;
    send_locked();
  }
  std::mutex mutex;
  std::condition_variable cv;
  std::vector<double> rtts;
  int matched = 0;
  bool done = false;
  std::int64_t next_id_ = 0;

 private:
  fdds::DataWriter* out_;
  std::int64_t total_, warmup_;
  Payload ping_, pong_;
};

std::vector<double> raw_ping(int domain, std::size_t size, int count, int warmup) {
  DdsOptions o;
  o.domain = domain;
  o.participant_name = "raw_ping";
  DdsContext ctx(o);
  auto* out = ctx.create_writer(ctx.topic<Payload>("ping"), "reliable");
  PongListener listener(out, size, count + warmup, warmup);
  auto* in = ctx.create_reader(ctx.topic<Payload>("pong"), "reliable", &listener,
                               fdds::StatusMask::data_available() << fdds::StatusMask::subscription_matched());
  {
    std::unique_lock<std::mutex> lock(listener.mutex);
    if (!listener.cv.wait_for(lock, std::chrono::seconds(20), [&] { return listener.matched > 0; })) {
      throw std::runtime_error("raw echo did not match within 20 s");
    }
  }
  // Writer-side match too: wait until the echo's reader is known to our writer.
  for (int i = 0; i < 2000; ++i) {
    fdds::PublicationMatchedStatus st;
    out->get_publication_matched_status(st);
    if (st.current_count > 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  std::unique_lock<std::mutex> lock(listener.mutex);
  listener.send_locked();
  std::int64_t seen = listener.next_id_;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!listener.done) {
    if (std::chrono::steady_clock::now() > deadline) throw std::runtime_error("raw ping did not finish within 120 s");
    listener.cv.wait_for(lock, std::chrono::seconds(1), [&] { return listener.done; });
    if (!listener.done && listener.next_id_ == seen) listener.resend_locked();  // lost (reliable: should not happen)
    seen = listener.next_id_;
  }
  lock.unlock();
  ctx.delete_reader(in);  // no listener call after this function returns
  std::sort(listener.rtts.begin(), listener.rtts.end());
  return listener.rtts;
}

double pct(const std::vector<double>& v, double q) { return v.empty() ? 0 : v[static_cast<std::size_t>(q * (v.size() - 1))]; }

pid_t spawn(const std::vector<std::string>& args) {
  pid_t pid = fork();
  if (pid == 0) {
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    if (!std::getenv("BENCH_VERBOSE")) {
      int devnull = ::open("/dev/null", O_WRONLY);
      if (devnull >= 0) dup2(devnull, 2);
    }
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

void stop(pid_t pid) {
  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);
}

// Runs test_pinger <-> test_relay and returns {p50, p99} from the pinger's task result.
std::pair<double, double> component_ping(const std::string& bin, int domain, std::size_t size, int count, int warmup) {
  DdsOptions o;
  o.domain = domain;
  o.participant_name = "bench_driver";
  DdsContext ctx(o);
  auto* reader = ctx.create_reader(ctx.topic<pliant::system::TaskResult>(pliant::runtime::topics::kTaskResult), "latched");
  const std::string d = std::to_string(domain);
  pid_t relay = spawn({bin + "/test_relay", "--name", "relay", "--domain", d, "--autostart"});
  pid_t pinger = spawn({bin + "/test_pinger", "--name", "pinger", "--domain", d, "--autostart", "--param",
                        "size=" + std::to_string(size), "--param", "count=" + std::to_string(count), "--param",
                        "warmup=" + std::to_string(warmup)});
  std::pair<double, double> out{0, 0};
  const std::int64_t deadline = Clock::steady_ns() + 120'000'000'000LL;
  bool got = false;
  while (!got && Clock::steady_ns() < deadline) {
    pliant::system::TaskResult r;
    fdds::SampleInfo info;
    while (reader->take_next_sample(&r, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data || r.source() != "pinger") continue;
      for (const auto& f : r.figures()) {
        if (f.name() == "p50_us") out.first = f.value();
        if (f.name() == "p99_us") out.second = f.value();
      }
      got = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  stop(pinger);
  stop(relay);
  if (!got) throw std::runtime_error("component pinger did not report within 120 s");
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  int count = 2000, warmup = 200, domain = 53;
  std::vector<std::size_t> sizes{16, 4096, 65536};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--raw-echo" && i + 1 < argc) return raw_echo(std::stoi(argv[++i]));
    if (a == "--count" && i + 1 < argc) count = std::stoi(argv[++i]);
    else if (a == "--domain" && i + 1 < argc) domain = std::stoi(argv[++i]);
    else if (a == "--sizes" && i + 1 < argc) {
      sizes.clear();
      std::stringstream ss(argv[++i]);
      std::string tok;
      while (std::getline(ss, tok, ',')) sizes.push_back(std::stoul(tok));
    } else {
      std::fprintf(stderr, "usage: %s [--count N] [--sizes 16,4096,65536] [--domain D]\n", argv[0]);
      return 2;
    }
  }
  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  const std::string bin = (std::filesystem::path(self).parent_path().parent_path() / "bin").string();
  std::printf("%-8s %12s %12s %12s %12s %10s\n", "size_B", "raw_p50_us", "raw_p99_us", "comp_p50_us", "comp_p99_us",
              "ratio_p50");
  for (std::size_t size : sizes) {
    pid_t echo = spawn({self, "--raw-echo", std::to_string(domain)});
    auto raw = raw_ping(domain, size, count, warmup);
    stop(echo);
    auto comp = component_ping(bin, domain + 1, size, count, warmup);
    std::printf("%-8zu %12.1f %12.1f %12.1f %12.1f %10.3f\n", size, pct(raw, 0.5), pct(raw, 0.99), comp.first,
                comp.second, comp.first / pct(raw, 0.5));
    std::fflush(stdout);
  }
  return 0;
}
