// Component containers (issue 13 §2), in one run:
//
// 1. Hop latency: test_pinger <-> test_relay round trips (the pinger's own p50/p99, steady
//    clock) with both components
//      in one pliant_container (one participant) with the runtime's local delivery
//      (local_delivery.hpp: the output hands its sample to the input, no DDS sample at all
//      when no other reader is matched) and with it off (PLIANT_LOCAL_DELIVERY=off: Fast DDS's
//      intra-process path, serialised at the write, deserialised at the take) -- before and
//      after in one run, same binaries;
//      as two processes (shared memory),
//    against raw Fast DDS (no runtime) with the echo in the same participant and in another
//    process. Hop = round trip / 2. Target: in-container hop p50 <= 10 us at 16 B.
//    "raw, +12 w/r other topics": the raw one-participant case with 12 more writers and
//    readers in the participant, as the components of a container bring system endpoints.
// 2. A camera frame (pliant::sensing::Image, 1936 x 1456 bgr8, 8.46 MB, the "large" QoS
//    profile, as cable_bench -> camera_contours) written by an output port and delivered to
//    an input port of the same participant, the in-container path, four ways: Fast DDS's path
//    (local delivery off), local delivery with write(T&) (one shared copy for the inputs) and
//    with write(T&&) (the writer's buffer itself), and the latter with a reader in another
//    participant (a recorder: DDS carries the frame to it, the local input drops its DDS copy
//    unread). The pixel buffer's copies are counted at the type support (every serialize and
//    deserialize copies the pixel sequence once: a counting subclass of the generated
//    ImagePubSubType is the participant's type support) plus the output port's own copies
//    (OutputPort::local_copies); "same_buf": the input saw the writer's buffer address.
//
// Measured 2026-12-21 02:26 on the 2-core machine (load 4.4), 2000 round trips, 20 frames:
//   16 B hop p50 / p99 (us): in-container local delivery 0.3 / 0.7, in-container Fast DDS path
//           3.0 / 7.4 (0.11x), raw 1 participant 4.2 / 12.3, raw 2 processes 22.2 / 77.5,
//           2 processes (runtime) 23.7 / 82.7.
//   Frame:  copies per frame / delivery p50 (p99): Fast DDS path 2.00 (1 serialize + 1
//           deserialize) / 2.72 ms (16.5); local write(T&) 1.00 / 1.04 ms (5.7); local
//           write(T&&) 0.00, same buffer / 0.01 ms (0.01); write(T&&) + recorder 1.00 (the
//           recorder's serialize; 20 DDS copies dropped unread) / 2.77 ms (10.7). One memcpy
//           of the frame: 0.8-1.0 ms.
//   Again 03:30 (load 6.8, --sizes 16,4096,65536): hop p50 local / Fast DDS path / raw 1
//           participant (us): 16 B 0.2 / 3.1 / 2.0, 4 KiB 0.3 / 5.7 / 3.4, 64 KiB 3.1 / 42.3 /
//           5.2 (the relay copies its input, then write(T&) copies once for the local reader);
//           between processes 64 KiB runtime / raw 1.08x. Frames: 2.00 / 1.00 / 0.00 / 1.00
//           copies, delivery p50 5.94 / 0.95 / 0.01 / 6.44 ms.
//
//   build/bench/container_bench [--count N] [--sizes 16,4096] [--frames N] [--domain D]
//   (domains D .. D+2; default 38)
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "pliant/idl/dlo_traits.hpp"
#include "pliant/idl/pliant_test_idl_traits.hpp"
#include "pliant/idl/system_traits.hpp"
#include "pliant/runtime/clock.hpp"
#include "pliant/runtime/dds.hpp"
#include "pliant/runtime/ports.hpp"
#include "pliant/runtime/system_topics.hpp"

namespace fdds = eprosima::fastdds::dds;
using pliant::runtime::Clock;
using pliant::runtime::DdsContext;
using pliant::runtime::DdsOptions;
using pliant::test::Payload;

namespace {

double pct(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

pid_t spawn(const std::vector<std::string>& args) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    if (!std::getenv("BENCH_VERBOSE")) {
      const int devnull = ::open("/dev/null", O_WRONLY);
      if (devnull >= 0) ::dup2(devnull, 2);
    }
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

void stop(pid_t pid) {
  ::kill(pid, SIGTERM);
  ::waitpid(pid, nullptr, 0);
}

struct Rtt {
  double p50 = 0, p99 = 0;
};

/// Starts `commands` (the pinger named "pinger" among them) and reads the pinger's result.
Rtt pinger_result(int domain, const std::vector<std::vector<std::string>>& commands) {
  DdsOptions o;
  o.domain = domain;
  o.participant_name = "container_bench";
  DdsContext ctx(o);
  auto* reader = ctx.create_reader(ctx.topic<pliant::system::TaskResult>(pliant::runtime::topics::kTaskResult), "latched");
  std::vector<pid_t> pids;
  for (const auto& c : commands) pids.push_back(spawn(c));
  Rtt out;
  bool got = false;
  const std::int64_t deadline = Clock::steady_ns() + 120'000'000'000LL;
  while (!got && Clock::steady_ns() < deadline) {
    pliant::system::TaskResult r;
    fdds::SampleInfo info;
    while (reader->take_next_sample(&r, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data || r.source() != "pinger") continue;
      for (const auto& f : r.figures()) {
        if (f.name() == "p50_us") out.p50 = f.value();
        if (f.name() == "p99_us") out.p99 = f.value();
      }
      got = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  for (auto it = pids.rbegin(); it != pids.rend(); ++it) stop(*it);
  if (!got) throw std::runtime_error("the pinger did not report within 120 s");
  return out;
}

std::vector<std::string> pinger_args(int domain, std::size_t size, int count, int warmup) {
  return {"--name", "pinger", "--domain", std::to_string(domain), "--autostart", "--param",
          "size=" + std::to_string(size), "--param", "count=" + std::to_string(count), "--param",
          "warmup=" + std::to_string(warmup)};
}
std::vector<std::string> relay_args(int domain) {
  return {"--name", "relay", "--domain", std::to_string(domain), "--autostart"};
}

Rtt in_container(const std::string& bin, int domain, std::size_t size, int count, int warmup, bool local = true) {
  ::setenv("PLIANT_LOCAL_DELIVERY", local ? "on" : "off", 1);  // the container inherits it
  std::vector<std::string> c = {bin + "/pliant_container", "--container", "bench", "--domain", std::to_string(domain)};
  const auto relay = relay_args(domain), pinger = pinger_args(domain, size, count, warmup);
  c.insert(c.end(), {"--component", "test_relay", std::to_string(relay.size())});
  c.insert(c.end(), relay.begin(), relay.end());
  c.insert(c.end(), {"--component", "test_pinger", std::to_string(pinger.size())});
  c.insert(c.end(), pinger.begin(), pinger.end());
  const Rtt r = pinger_result(domain, {c});
  ::unsetenv("PLIANT_LOCAL_DELIVERY");
  return r;
}

Rtt between_processes(const std::string& bin, int domain, std::size_t size, int count, int warmup) {
  std::vector<std::string> relay = {bin + "/test_relay"}, pinger = {bin + "/test_pinger"};
  for (const auto& a : relay_args(domain)) relay.push_back(a);
  for (const auto& a : pinger_args(domain, size, count, warmup)) pinger.push_back(a);
  return pinger_result(domain, {relay, pinger});
}

// ---- raw Fast DDS: the echo answers from its listener, the pinger sends the next ping from
// its own (no thread hop on either side, like the component path).

class Echo : public fdds::DataReaderListener {
 public:
  explicit Echo(fdds::DataWriter* out) : out_(out) {}
  void on_data_available(fdds::DataReader* reader) override {
    fdds::SampleInfo info;
    while (reader->take_next_sample(&sample_, &info) == ReturnCode_t::RETCODE_OK)
      if (info.valid_data) out_->write(&sample_);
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
  Echo echo(ctx.create_writer(ctx.topic<Payload>("pong"), "reliable"));
  ctx.create_reader(ctx.topic<Payload>("ping"), "reliable", &echo, fdds::StatusMask::data_available());
  sigset_t s;
  sigemptyset(&s);
  sigaddset(&s, SIGTERM);
  int sig = 0;
  sigwait(&s, &sig);
  return 0;
}

class Pong : public fdds::DataReaderListener {
 public:
  Pong(std::size_t size, int total, int warmup) : total_(total), warmup_(warmup) {
    ping_.data().assign(size, 0x5a);
    rtts.reserve(static_cast<std::size_t>(total));
  }
  fdds::DataWriter* out = nullptr;
  void on_data_available(fdds::DataReader* reader) override {
    fdds::SampleInfo info;
    while (reader->take_next_sample(&pong_, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      const std::int64_t now = Clock::steady_ns();
      std::lock_guard<std::recursive_mutex> lock(mutex);
      if (static_cast<std::int64_t>(pong_.id()) != next_id - 1) continue;
      if (next_id > warmup_) rtts.push_back(static_cast<double>(now - pong_.sent_ns()) * 1e-3);
      if (next_id >= total_) {
        done = true;
        continue;
      }
      send_locked();
    }
  }
  /// Sends the next ping. With the echo in this participant the pong arrives on this thread,
  /// inside the write: the next ping is then sent when the outer write has returned, in a
  /// loop (as the runtime takes a reply pending after a dispatch), not by recursing into
  /// Fast DDS once per round trip.
  void send_locked() {
    if (sending_) {
      again_ = true;
      return;
    }
    sending_ = true;
    do {
      again_ = false;
      ping_.id(static_cast<std::uint64_t>(next_id++));
      ping_.sent_ns(Clock::steady_ns());
      out->write(&ping_);
    } while (again_ && !done);
    sending_ = false;
  }
  // Recursive: with the echo in this participant, the echo's write delivers the pong on the
  // pinger's own thread, inside its write.
  std::recursive_mutex mutex;
  bool sending_ = false, again_ = false;
  std::vector<double> rtts;
  std::atomic<bool> done{false};
  std::int64_t next_id = 0;

 private:
  std::int64_t total_, warmup_;
  Payload ping_, pong_;
};

/// Raw round trips; the echo in this participant (`local`) or in a child process.
Rtt raw(const std::string& self, int domain, std::size_t size, int count, int warmup, bool local, int extra = 0) {
  pid_t child = -1;
  if (!local) child = spawn({self, "--raw-echo", std::to_string(domain)});
  Rtt r;
  {
    DdsOptions o;
    o.domain = domain;
    o.participant_name = "raw_ping";
    DdsContext ctx(o);
    Pong pong(size, count + warmup, warmup);
    pong.out = ctx.create_writer(ctx.topic<Payload>("ping"), "reliable");
    std::unique_ptr<Echo> echo;
    fdds::DataReader* echo_reader = nullptr;
    if (local) {
      echo = std::make_unique<Echo>(ctx.create_writer(ctx.topic<Payload>("pong"), "reliable"));
      echo_reader = ctx.create_reader(ctx.topic<Payload>("ping"), "reliable", echo.get(), fdds::StatusMask::data_available());
    }
    auto* in = ctx.create_reader(ctx.topic<Payload>("pong"), "reliable", &pong, fdds::StatusMask::data_available());
    // Endpoints of other topics in the same participant, as the components of a container
    // bring (status, lifecycle, stop, parameter request/reply per component).
    for (int k = 0; k < extra; ++k) {
      ctx.create_writer(ctx.topic<Payload>("extra_w" + std::to_string(k)), "reliable");
      ctx.create_reader(ctx.topic<Payload>("extra_r" + std::to_string(k)), "reliable");
    }
    for (int i = 0; i < 20000; ++i) {
      fdds::PublicationMatchedStatus st;
      fdds::SubscriptionMatchedStatus sr;
      pong.out->get_publication_matched_status(st);
      in->get_subscription_matched_status(sr);
      if (st.current_count > 0 && sr.current_count > 0) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    {
      std::lock_guard<std::recursive_mutex> lock(pong.mutex);
      pong.send_locked();
    }
    std::int64_t seen = -1;
    const std::int64_t deadline = Clock::steady_ns() + 120'000'000'000LL;
    while (!pong.done && Clock::steady_ns() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
      std::lock_guard<std::recursive_mutex> lock(pong.mutex);
      if (!pong.done && pong.next_id == seen) {  // lost: resend
        --pong.next_id;
        pong.send_locked();
      }
      seen = pong.next_id;
    }
    ctx.delete_reader(in);
    if (echo_reader) ctx.delete_reader(echo_reader);
    r.p50 = pct(pong.rtts, 0.5);
    r.p99 = pct(pong.rtts, 0.99);
  }
  if (child > 0) stop(child);
  return r;
}

// ---- camera frame, in-container path: copies of the pixel buffer.

std::atomic<int> g_serialize{0}, g_deserialize{0};

// Registered as the participant's type support for sensing::Image (DdsContext::topic<T,
// PubSub> wraps it in the runtime's DiscardingType, as it wraps the generated one): every
// serialize and deserialize of the type copies the pixel sequence once. A DDS copy that a
// port drops unread (local delivery) does not reach it.
class CountingImageType : public pliant::sensing::ImagePubSubType {
 public:
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override {
    ++g_serialize;
    return ImagePubSubType::serialize(data, payload);
  }
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    ++g_deserialize;
    return ImagePubSubType::deserialize(payload, data);
  }
};

enum class FrameMode {
  kFastDds,      // PLIANT_LOCAL_DELIVERY=off: Fast DDS's intra-process path (the old way)
  kLocalCopy,    // local delivery, write(T&): one shared copy for the participant's inputs
  kLocalMove,    // local delivery, write(T&&): the writer's buffer itself
  kLocalMoveRec  // the same with a reader in another participant (a recorder): DDS as well
};
const char* to_string(FrameMode m) {
  switch (m) {
    case FrameMode::kFastDds: return "Fast DDS intra-process (off)";
    case FrameMode::kLocalCopy: return "local, write(T&)";
    case FrameMode::kLocalMove: return "local, write(T&&)";
    case FrameMode::kLocalMoveRec: return "local, write(T&&) + recorder";
  }
  return "?";
}

struct FrameFigures {
  int frames = 0;
  double copies_per_frame = 0;
  int serialize = 0, deserialize = 0, local_copies = 0, dds_dropped = 0, remote_frames = 0;
  bool same_buffer = false;  // the reader saw the writer's own pixel buffer
  double deliver_p50_ms = 0, deliver_p99_ms = 0, memcpy_ms = 0;
};

FrameFigures camera_frames(int domain, int frames, FrameMode mode) {
  DdsOptions o;
  o.domain = domain;
  o.participant_name = "frame_bench";
  o.local_delivery = mode == FrameMode::kFastDds ? "off" : "on";
  DdsContext ctx(o);
  ctx.topic<pliant::sensing::Image, CountingImageType>("bench/image");
  // The recorder: a reader of the topic in another participant (another process's view).
  std::unique_ptr<DdsContext> other;
  fdds::DataReader* remote = nullptr;
  if (mode == FrameMode::kLocalMoveRec) {
    DdsOptions r = o;
    r.participant_name = "frame_bench_recorder";
    other = std::make_unique<DdsContext>(r);
    remote = other->create_reader(other->topic<pliant::sensing::Image>("bench/image"), "large");
  }
  pliant::runtime::Clock clock(pliant::runtime::ClockKind::kWall);
  pliant::runtime::WakeSignal wake;
  pliant::runtime::OutputPort<pliant::sensing::Image> out("image", "bench/image", "large", "");
  pliant::runtime::InputPort<pliant::sensing::Image> in("image", "bench/image", "large", "");
  std::mutex m;
  std::condition_variable cv;
  std::vector<double> deliver_ms;
  std::int64_t sent_ns = 0;
  const std::uint8_t* writer_buffer = nullptr;
  bool same = true;
  int received = 0;
  in.set_callback([&](const pliant::sensing::Image& img) {
    const std::int64_t now = Clock::steady_ns();
    std::lock_guard<std::mutex> lock(m);
    deliver_ms.push_back(static_cast<double>(now - sent_ns) * 1e-6);
    same = same && img.data().data() == writer_buffer;
    ++received;
    cv.notify_all();
  });
  in.set_dispatcher([](pliant::runtime::PortBase& p) { p.drain(true); });  // as the runner: on the DDS thread
  out.open(ctx, clock, wake);
  in.open(ctx, clock, wake);
  const int readers = remote ? 2 : 1;
  for (int i = 0; i < 5000 && (in.matched() == 0 || out.matched() < readers); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  const std::size_t bytes = static_cast<std::size_t>(1936) * 1456 * 3;
  pliant::sensing::Image frame;
  std::vector<std::uint8_t> scratch(bytes);
  std::vector<double> memcpy_ms;
  const int s0 = g_serialize, d0 = g_deserialize;
  int delivered = 0, remote_frames = 0;
  for (int i = 0; i < frames; ++i) {
    // The camera's frame: a moved-from sample gets its pixels again (a fresh buffer).
    frame.width(1936);
    frame.height(1456);
    frame.encoding("bgr8");
    frame.step(1936 * 3);
    frame.data().resize(bytes);
    std::fill(frame.data().begin(), frame.data().end(), static_cast<std::uint8_t>(i));
    frame.header().stamp_ns(0);
    {
      std::lock_guard<std::mutex> lock(m);
      writer_buffer = frame.data().data();
      sent_ns = Clock::steady_ns();
    }
    if (mode == FrameMode::kLocalMove || mode == FrameMode::kLocalMoveRec) out.write(std::move(frame));
    else out.write(frame);
    std::unique_lock<std::mutex> lock(m);
    if (cv.wait_for(lock, std::chrono::seconds(2), [&] { return received > delivered; })) delivered = received;
    lock.unlock();
    if (remote) {  // the recorder takes its copy (deserialised in its own participant)
      pliant::sensing::Image got;
      fdds::SampleInfo info;
      for (int k = 0; k < 2000; ++k) {
        if (remote->take_next_sample(&got, &info) == ReturnCode_t::RETCODE_OK && info.valid_data) {
          ++remote_frames;
          break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
    }
    const std::int64_t t0 = Clock::steady_ns();
    std::memcpy(scratch.data(), in.latest().data().data(), scratch.size());
    memcpy_ms.push_back(static_cast<double>(Clock::steady_ns() - t0) * 1e-6);
    std::this_thread::sleep_for(std::chrono::milliseconds(30));  // a 33 Hz camera
  }
  FrameFigures f;
  f.dds_dropped = static_cast<int>(in.dds_dropped());
  f.local_copies = static_cast<int>(out.local_copies());
  in.close();
  out.close();
  if (remote) other->delete_reader(remote);
  f.frames = delivered;
  f.remote_frames = remote_frames;
  f.serialize = g_serialize - s0;
  f.deserialize = g_deserialize - d0;
  f.copies_per_frame = delivered ? static_cast<double>(f.serialize + f.deserialize + f.local_copies) / delivered : 0;
  f.same_buffer = same && delivered > 0;
  f.deliver_p50_ms = pct(deliver_ms, 0.5);
  f.deliver_p99_ms = pct(deliver_ms, 0.99);
  f.memcpy_ms = pct(memcpy_ms, 0.5);
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  int count = 2000, warmup = 200, domain = 38, frames = 30;
  std::vector<std::size_t> sizes{16, 4096};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--raw-echo" && i + 1 < argc) return raw_echo(std::stoi(argv[++i]));
    if (a == "--count" && i + 1 < argc) count = std::stoi(argv[++i]);
    else if (a == "--domain" && i + 1 < argc) domain = std::stoi(argv[++i]);
    else if (a == "--frames" && i + 1 < argc) frames = std::stoi(argv[++i]);
    else if (a == "--sizes" && i + 1 < argc) {
      sizes.clear();
      std::stringstream ss(argv[++i]);
      for (std::string t; std::getline(ss, t, ',');) sizes.push_back(std::stoul(t));
    } else {
      std::fprintf(stderr, "usage: %s [--count N] [--sizes 16,4096] [--frames N] [--domain D]\n", argv[0]);
      return 64;
    }
  }
  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  const std::string bin = (std::filesystem::path(self).parent_path().parent_path() / "bin").string();
  ::setenv("PLIANT_SOURCE_DIR", std::filesystem::path(__FILE__).parent_path().parent_path().parent_path().c_str(), 0);

  std::printf("hop latency = round trip / 2 (us); %d round trips after %d warm-up, per size\n", count, warmup);
  std::fflush(stdout);
  std::printf("%-7s %-26s %9s %9s %9s %9s %8s\n", "size_B", "path", "rtt_p50", "rtt_p99", "hop_p50", "hop_p99",
              "vs_raw");
  bool pass = true;
  for (std::size_t size : sizes) {
    const Rtt raw_local = raw(self, domain + 2, size, count, warmup, true);
    const Rtt raw_local_endpoints = raw(self, domain + 2, size, count, warmup, true, 12);
    const Rtt raw_remote = raw(self, domain + 2, size, count, warmup, false);
    const Rtt boxed_off = in_container(bin, domain, size, count, warmup, false);
    const Rtt boxed = in_container(bin, domain, size, count, warmup, true);
    const Rtt procs = between_processes(bin, domain + 1, size, count, warmup);
    auto row = [&](const char* path, const Rtt& r, const Rtt& base) {
      std::printf("%-7zu %-26s %9.1f %9.1f %9.1f %9.1f %8.2f\n", size, path, r.p50, r.p99, r.p50 / 2, r.p99 / 2,
                  r.p50 / base.p50);
    };
    row("raw Fast DDS, 1 particip.", raw_local, raw_local);
    row("raw, +12 w/r other topics", raw_local_endpoints, raw_local);
    row("in-container, Fast DDS path", boxed_off, raw_local);
    row("in-container, local deliv.", boxed, raw_local);
    row("raw Fast DDS, 2 processes", raw_remote, raw_remote);
    row("2 processes (runtime)", procs, raw_remote);
    std::printf("%-7zu in-container / 2 processes: hop p50 %.2fx, p99 %.2fx; local delivery / Fast DDS path in the "
                "container: p50 %.2fx, p99 %.2fx\n",
                size, boxed.p50 / procs.p50, boxed.p99 / procs.p99, boxed.p50 / boxed_off.p50, boxed.p99 / boxed_off.p99);
    if (size == 16) {
      const bool ok = boxed.p50 / 2 <= 10.0;
      pass = pass && ok;
      std::printf("16 B in-container hop p50 %.1f us (target <= 10 us): %s\n", boxed.p50 / 2, ok ? "PASS" : "FAIL");
    }
    std::fflush(stdout);
  }
  std::printf("camera frame 1936x1456 bgr8 (8.46 MB), in-container path (one participant, \"large\" profile), %d "
              "frames per mode; copies of the pixel buffer per frame = (serialize + deserialize in the participant + "
              "the port's own copies) / frames delivered\n",
              frames);
  std::printf("%-30s %6s %7s %5s %5s %5s %5s %8s %9s %9s %7s\n", "path", "frames", "copies", "ser", "deser", "copy",
              "drop", "same_buf", "deliv_p50", "deliv_p99", "memcpy");
  bool frame_pass = false;
  for (FrameMode mode : {FrameMode::kFastDds, FrameMode::kLocalCopy, FrameMode::kLocalMove, FrameMode::kLocalMoveRec}) {
    const FrameFigures f = camera_frames(domain + 2, frames, mode);
    std::printf("%-30s %6d %7.2f %5d %5d %5d %5d %8s %7.2fms %7.2fms %5.2fms", to_string(mode), f.frames,
                f.copies_per_frame, f.serialize, f.deserialize, f.local_copies, f.dds_dropped,
                f.same_buffer ? "yes" : "no", f.deliver_p50_ms, f.deliver_p99_ms, f.memcpy_ms);
    if (mode == FrameMode::kLocalMoveRec) std::printf("  (recorder got %d frames)", f.remote_frames);
    std::printf("\n");
    if (mode == FrameMode::kLocalMove) frame_pass = f.frames == frames && f.copies_per_frame == 0 && f.same_buffer;
    std::fflush(stdout);
  }
  std::printf("camera frame in-container without a copy of the pixel buffer (write(T&&), target 0 copies): %s\n",
              frame_pass ? "PASS" : "FAIL");
  pass = pass && frame_pass;
  return pass ? 0 : 1;
}
