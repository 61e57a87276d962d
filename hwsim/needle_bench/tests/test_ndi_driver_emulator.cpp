// NdiDriver against the Aurora emulator over real pseudo-terminals, end to end; plus a
// scripted device for replies the emulator never sends (well-formed nonsense, errors).
#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <thread>

#include "hwsim/needle_bench/aurora_emulator.hpp"
#include "sensing/magnetic_tracker/ndi_driver.hpp"

using namespace pliant;
using namespace std::chrono_literals;
using ndi::NdiDriver;
using ndi::NdiDriverOptions;
using ndi::PollStatus;
using Clock = std::chrono::steady_clock;

namespace {

NdiDriverOptions fast_options(const std::string& path) {
  NdiDriverOptions o;
  o.device_path = path;
  o.baud = 115200;
  o.reply_timeout = 100ms;
  o.setup_timeout = 500ms;
  o.init_timeout = 500ms;
  o.reset_timeout = 300ms;
  o.settle_delay = 5ms;
  o.max_consecutive_timeouts = 3;
  o.reconnect_backoff_initial = 50ms;
  o.reconnect_backoff_max = 200ms;
  return o;
}

struct SimClock {
  std::shared_ptr<std::atomic<double>> t = std::make_shared<std::atomic<double>>(0.0);
  hwsim::TimeSource source() const {
    auto p = t;
    return [p] { return p->load(); };
  }
  void set(double s) { t->store(s); }
};

// A coil moving on a circle while its axis precesses.
hwsim::CoilTruth moving_truth(int, double t) {
  hwsim::CoilTruth c;
  const double w = 2 * M_PI * 0.5;
  c.position_mm = {50 * std::cos(w * t), 50 * std::sin(w * t), -250 + 10 * t};
  c.orientation = Eigen::AngleAxisd(0.4, Eigen::Vector3d(std::cos(w * t), std::sin(w * t), 0));
  return c;
}

hwsim::CoilTruth still_truth(int, double) {
  hwsim::CoilTruth c;
  c.position_mm = {1, 2, -200};
  return c;
}

std::string temp_dir() {
  char tmpl[] = "/tmp/pliant_ndi_XXXXXX";
  const char* d = mkdtemp(tmpl);
  EXPECT_NE(d, nullptr);
  return d ? d : "/tmp";
}

// A device whose every reply the test chooses. handler() gets the command line without CR
// (or "<BREAK>") and returns the raw bytes to send back ("" for silence).
class ScriptedDevice {
 public:
  using Handler = std::function<std::string(const std::string&)>;
  explicit ScriptedDevice(Handler h) : handler_(std::move(h)) {
    master_ = posix_openpt(O_RDWR | O_NOCTTY);
    grantpt(master_);
    unlockpt(master_);
    char name[128];
    ptsname_r(master_, name, sizeof name);
    path_ = name;
    held_ = open(name, O_RDWR | O_NOCTTY | O_NONBLOCK);
    struct termios t;
    tcgetattr(held_, &t);
    cfmakeraw(&t);
    tcsetattr(held_, TCSANOW, &t);
    thread_ = std::thread([this] { run(); });
  }
  ~ScriptedDevice() {
    running_ = false;
    thread_.join();
    close(held_);
    close(master_);
  }
  const std::string& path() const { return path_; }

  // Replies of a well-behaved one-tool device; TX goes to `tx`.
  static Handler standard(std::function<std::string()> tx) {
    return [tx](const std::string& line) -> std::string {
      auto ok = ndi::encode_text_reply("OKAY");
      if (line == "<BREAK>") return ndi::encode_text_reply("RESET");
      const auto p = ndi::parse_command(line);
      if (!p.command) return ndi::encode_text_reply("ERROR01");
      const auto& n = p.command->name;
      if (n == "VER") return ndi::encode_text_reply("scripted");
      if (n == "PHSR") return ndi::encode_text_reply(p.command->params == "04" ? "010A031" : "00");
      if (n == "TX") return tx();
      return ok;
    };
  }

 private:
  void run() {
    std::string line;
    int ff = 0;
    while (running_) {
      struct pollfd p {master_, POLLIN, 0};
      if (poll(&p, 1, 20) <= 0 || !(p.revents & POLLIN)) continue;
      char buf[512];
      const ssize_t n = read(master_, buf, sizeof buf);
      for (ssize_t i = 0; i < n; ++i) {
        const unsigned char b = static_cast<unsigned char>(buf[i]);
        if ((ff == 0 && b == 0xFF) || (ff > 0 && b == 0x00)) {
          if (++ff == 3) {
            ff = 0;
            respond("<BREAK>");
          }
          continue;
        }
        ff = 0;
        if (b == '\r') {
          respond(line);
          line.clear();
        } else {
          line.push_back(static_cast<char>(b));
        }
      }
    }
  }
  void respond(const std::string& line) {
    const std::string r = handler_(line);
    if (!r.empty()) {
      [[maybe_unused]] const ssize_t w = write(master_, r.data(), r.size());
    }
  }

  Handler handler_;
  int master_ = -1, held_ = -1;
  std::string path_;
  std::atomic<bool> running_{true};
  std::thread thread_;
};

}  // namespace

// ---------------------------------------------------------------------------------------

TEST(NdiDriverOptions, Validation) {
  NdiDriverOptions o = fast_options("/dev/ttyUSB0");
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  auto expect_invalid = [](NdiDriverOptions bad, const char* word) {
    std::string w;
    EXPECT_FALSE(bad.IsValid(&w)) << word;
    EXPECT_NE(w.find(word), std::string::npos) << w;
  };
  NdiDriverOptions b = o;
  b.device_path.clear();
  expect_invalid(b, "device_path");
  b = o;
  b.baud = 14400;  // has a COMM code but no termios speed
  expect_invalid(b, "baud");
  b = o;
  b.poll_rate_hz = 0;
  expect_invalid(b, "poll_rate_hz");
  b = o;
  b.reply_timeout = 0ms;
  expect_invalid(b, "timeouts");
  b = o;
  b.tool_handles = {0x0A, 0x0A};
  expect_invalid(b, "twice");
  b = o;
  b.tool_handles = {0x100};
  expect_invalid(b, "0x01..0xFF");
  b = o;
  b.tracking_priority = 'X';
  expect_invalid(b, "tracking_priority");
  b = o;
  b.reconnect_backoff_max = 1ms;
  expect_invalid(b, "backoff");
  b = o;
  b.max_consecutive_timeouts = 0;
  expect_invalid(b, "max_consecutive_timeouts");
  EXPECT_THROW(NdiDriver(NdiDriverOptions{}), std::invalid_argument);
}

TEST(NdiDriverEmulator, ConnectsAndTracksAt40HzForOneSecond) {
  hwsim::AuroraEmulatorOptions eo;
  eo.position_noise_mm = 0.2;
  eo.orientation_noise_deg = 0.5;
  eo.seed = 7;
  hwsim::AuroraEmulator emu(eo, moving_truth);  // real-time clock
  std::vector<std::string> log;
  NdiDriver driver(fast_options(emu.device_path()), [&log](std::string_view m) { log.emplace_back(m); });
  ASSERT_TRUE(driver.connect()) << driver.last_error();
  EXPECT_EQ(driver.handles(), std::vector<int>{0x0A});
  EXPECT_NE(driver.firmware_version().find("emulator"), std::string::npos);
  EXPECT_EQ(emu.device_baud(), 115200);
  EXPECT_TRUE(emu.tracking());
  EXPECT_FALSE(log.empty());

  const double pos_tol = 5 * eo.position_noise_mm + 0.005;
  const double ang_tol = 5 * eo.orientation_noise_deg * M_PI / 180 + 2e-4;
  int ok = 0;
  std::uint32_t first = 0, last = 0;
  const auto t0 = Clock::now();
  auto next = t0;
  for (int i = 0; i < 40; ++i) {
    next += 25ms;
    const auto r = driver.poll();
    if (r.status == PollStatus::kOk) {
      ASSERT_EQ(r.data.tools.size(), 1u);
      const ndi::ToolFrame& f = r.data.tools[0];
      ASSERT_EQ(f.status, ndi::ToolStatus::kValid);
      if (ok == 0) first = f.frame_number;
      EXPECT_GE(f.frame_number, last) << "frame numbers must not go back";
      last = f.frame_number;
      ++ok;
      // The emulator samples the truth at the frame's own time.
      const hwsim::CoilTruth truth = moving_truth(0, f.frame_number / 40.0);
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(f.position_mm[k], truth.position_mm[k], pos_tol);
      double a[3];
      ndi::axis_from_quaternion(f.rotation, a);
      const Eigen::Vector3d axis = truth.orientation * Eigen::Vector3d::UnitZ();
      EXPECT_LT(std::acos(std::min(1.0, axis.dot(Eigen::Vector3d(a[0], a[1], a[2])))), ang_tol);
      EXPECT_EQ(f.rotation.z, 0.0);
    }
    std::this_thread::sleep_until(next);
  }
  const double elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_GE(ok, 36);
  EXPECT_EQ(driver.counters().frames_ok, static_cast<std::uint64_t>(ok));
  EXPECT_EQ(driver.counters().garbled, 0u);
  // Frame numbers advance with time at 40 Hz.
  EXPECT_NEAR(static_cast<double>(last - first), elapsed * 40.0, 4.0);
  EXPECT_GE(last - first, 30u);
}

struct Variant {
  const char* name;
  std::function<void(NdiDriverOptions&)> tweak;
};

TEST(NdiDriverEmulator, ConnectionVariants) {
  const std::vector<Variant> variants = {
      {"binary BX", [](NdiDriverOptions& o) { o.binary = true; }},
      {"plain commands", [](NdiDriverOptions& o) { o.crc_commands = false; }},
      {"9600 baud, no COMM", [](NdiDriverOptions& o) { o.baud = 9600; }},
      {"230400 baud", [](NdiDriverOptions& o) { o.baud = 230400; }},
      {"explicit handle", [](NdiDriverOptions& o) { o.tool_handles = {0x0A}; }},
      {"no reset", [](NdiDriverOptions& o) { o.reset_on_connect = false; }},
  };
  for (const auto& v : variants) {
    SCOPED_TRACE(v.name);
    hwsim::AuroraEmulator emu({}, still_truth);
    NdiDriverOptions o = fast_options(emu.device_path());
    v.tweak(o);
    NdiDriver driver(o);
    ASSERT_TRUE(driver.connect()) << driver.last_error();
    EXPECT_EQ(emu.device_baud(), o.baud);
    for (int i = 0; i < 3; ++i) {
      const auto r = driver.poll();
      ASSERT_EQ(r.status, PollStatus::kOk) << r.message;
      ASSERT_EQ(r.data.tools.size(), 1u);
      EXPECT_NEAR(r.data.tools[0].position_mm[2], -200.0, 1e-4);
    }
    // A graceful disconnect leaves the device idle at its power-on rate.
    driver.disconnect();
    EXPECT_FALSE(emu.tracking());
    EXPECT_EQ(emu.device_baud(), 9600);
  }
}

TEST(NdiDriverEmulator, PhrqRequestsHandlesTheDeviceDidNotAssign) {
  hwsim::AuroraEmulatorOptions eo;
  eo.auto_assign_handles = false;
  hwsim::AuroraEmulator emu(eo, still_truth);
  NdiDriverOptions o = fast_options(emu.device_path());
  {
    NdiDriver driver(o);
    EXPECT_FALSE(driver.connect());
    EXPECT_NE(driver.last_error().find("no tool"), std::string::npos) << driver.last_error();
  }
  o.request_ports = {1};
  NdiDriver driver(o);
  ASSERT_TRUE(driver.connect()) << driver.last_error();
  EXPECT_EQ(driver.handles(), std::vector<int>{0x0A});
  EXPECT_EQ(driver.poll().status, PollStatus::kOk);
}

TEST(NdiDriverEmulator, MissingOutsideTheVolume) {
  SimClock clock;
  auto truth = [](int, double t) {
    hwsim::CoilTruth c;
    c.position_mm = {0, 0, t < 1.0 ? -200.0 : -700.0};
    return c;
  };
  hwsim::AuroraEmulator emu({}, truth, clock.source());
  NdiDriverOptions o = fast_options(emu.device_path());
  NdiDriver driver(o);
  ASSERT_TRUE(driver.connect()) << driver.last_error();
  auto r = driver.poll();
  ASSERT_EQ(r.status, PollStatus::kOk);
  EXPECT_EQ(r.data.tools.at(0).status, ndi::ToolStatus::kValid);
  clock.set(1.5);
  r = driver.poll();
  ASSERT_EQ(r.status, PollStatus::kOk) << r.message;
  const ndi::ToolFrame& f = r.data.tools.at(0);
  EXPECT_EQ(f.status, ndi::ToolStatus::kMissing);
  EXPECT_TRUE(f.out_of_volume());
  EXPECT_EQ(f.frame_number, 60u);
  EXPECT_TRUE(std::isnan(f.position_mm[2]));

  o.report_out_of_volume = true;
  driver.disconnect();
  NdiDriver flagged(o);
  ASSERT_TRUE(flagged.connect()) << flagged.last_error();
  r = flagged.poll();
  ASSERT_EQ(r.status, PollStatus::kOk);
  EXPECT_EQ(r.data.tools.at(0).status, ndi::ToolStatus::kValid);
  EXPECT_TRUE(r.data.tools.at(0).out_of_volume());
  EXPECT_DOUBLE_EQ(r.data.tools.at(0).position_mm[2], -700.0);
}

TEST(NdiDriverEmulator, GarbledAndTruncatedRepliesAreCountedAndDropped) {
  hwsim::AuroraEmulator emu({}, still_truth);
  NdiDriverOptions o = fast_options(emu.device_path());
  for (bool binary : {false, true}) {
    SCOPED_TRACE(binary ? "BX" : "TX");
    o.binary = binary;
    NdiDriver driver(o);
    ASSERT_TRUE(driver.connect()) << driver.last_error();
    ASSERT_EQ(driver.poll().status, PollStatus::kOk);

    emu.garble_next_replies(3);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(driver.poll().status, PollStatus::kGarbled);
    EXPECT_EQ(driver.counters().garbled, 3u);
    EXPECT_EQ(driver.counters().bad_crc, 3u);
    EXPECT_EQ(driver.poll().status, PollStatus::kOk);

    emu.truncate_next_replies(1);
    const auto r = driver.poll();
    EXPECT_EQ(r.status, PollStatus::kGarbled);
    EXPECT_NE(r.message.find("truncated"), std::string::npos) << r.message;
    EXPECT_EQ(driver.counters().truncated, 1u);
    EXPECT_EQ(driver.counters().garbled, 4u);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(driver.poll().status, PollStatus::kOk);
    EXPECT_EQ(driver.counters().frames_ok, 5u);
    EXPECT_EQ(driver.counters().device_lost, 0u);
    EXPECT_TRUE(driver.connected());
  }
}

TEST(NdiDriverEmulator, StallIsSurvivedButALongOneLosesTheDevice) {
  hwsim::AuroraEmulator emu({}, still_truth);
  NdiDriverOptions o = fast_options(emu.device_path());
  o.max_consecutive_timeouts = 5;
  NdiDriver driver(o);
  ASSERT_TRUE(driver.connect()) << driver.last_error();
  emu.stall_for(250ms);
  int timeouts = 0;
  for (int i = 0; i < 10; ++i) {
    const auto r = driver.poll();
    if (r.status == PollStatus::kOk) break;
    EXPECT_EQ(r.status, PollStatus::kTimeout) << r.message;
    ++timeouts;
  }
  EXPECT_GE(timeouts, 1);
  EXPECT_LT(timeouts, 5);
  EXPECT_EQ(driver.counters().timeouts, static_cast<std::uint64_t>(timeouts));
  EXPECT_TRUE(driver.connected());

  emu.stall_for(2000ms);
  PollStatus last = PollStatus::kOk;
  for (int i = 0; i < 5 && last != PollStatus::kDeviceLost; ++i) last = driver.poll().status;
  EXPECT_EQ(last, PollStatus::kDeviceLost);
  EXPECT_FALSE(driver.connected());
  EXPECT_EQ(driver.counters().device_lost, 1u);
  EXPECT_EQ(driver.poll().status, PollStatus::kNotConnected);
}

TEST(NdiDriverEmulator, VanishedDeviceIsReportedAndReconnectedAtTheSameSymlink) {
  const std::string dir = temp_dir();
  hwsim::AuroraEmulatorOptions eo;
  eo.symlink_path = dir + "/aurora";
  auto first = std::make_unique<hwsim::AuroraEmulator>(eo, still_truth);
  NdiDriver driver(fast_options(eo.symlink_path));

  auto t = Clock::now();
  auto r = driver.update(t);
  ASSERT_EQ(r.status, PollStatus::kOk) << r.message;

  first->close_pty();  // unplugged
  r = driver.update(Clock::now());
  EXPECT_EQ(r.status, PollStatus::kDeviceLost) << r.message;
  EXPECT_EQ(driver.counters().device_lost, 1u);
  EXPECT_FALSE(driver.connected());

  // While nothing is at the path, attempts fail and back off.
  const auto lost_at = Clock::now();
  int attempts_failed = 0;
  while (Clock::now() - lost_at < 300ms) {
    r = driver.update(Clock::now());
    EXPECT_EQ(r.status, PollStatus::kNotConnected);
    std::this_thread::sleep_for(10ms);
  }
  attempts_failed = static_cast<int>(driver.counters().connect_failures);
  EXPECT_GE(attempts_failed, 1);
  EXPECT_LE(attempts_failed, 5);  // 50, 100, 200, 200 ms backoff, not a busy loop
  EXPECT_EQ(driver.current_backoff(), 200ms);

  // A new device appears at the same path.
  first.reset();
  {
    hwsim::AuroraEmulator second(eo, still_truth);
    const auto deadline = Clock::now() + 3s;
    while (Clock::now() < deadline) {
      r = driver.update(Clock::now());
      if (r.status == PollStatus::kOk) break;
      std::this_thread::sleep_for(10ms);
    }
    EXPECT_EQ(r.status, PollStatus::kOk) << r.message << " / " << driver.last_error();
    EXPECT_EQ(driver.counters().connects, 2u);
    EXPECT_TRUE(second.tracking());
    EXPECT_EQ(driver.current_backoff(), 50ms);
    driver.disconnect();
  }
  EXPECT_EQ(rmdir(dir.c_str()), 0) << "the emulator must remove its symlink";
}

TEST(NdiDriverEmulator, ConnectsToADeviceLeftTrackingByACrashedSession) {
  for (bool reset : {true, false}) {
    SCOPED_TRACE(reset ? "with break" : "without break");
    hwsim::AuroraEmulator emu({}, still_truth);
    NdiDriverOptions o = fast_options(emu.device_path());
    o.reset_on_connect = reset;
    o.init_timeout = 200ms;
    {
      NdiDriver crashed(o);
      ASSERT_TRUE(crashed.connect()) << crashed.last_error();
      crashed.disconnect(false);  // no TSTOP, no COMM back to 9600
    }
    ASSERT_TRUE(emu.tracking());
    ASSERT_EQ(emu.device_baud(), 115200);
    NdiDriver driver(o);
    ASSERT_TRUE(driver.connect()) << driver.last_error();
    EXPECT_EQ(driver.poll().status, PollStatus::kOk);
  }
}

TEST(NdiDriverEmulator, ConnectFailuresAreClearAndBackOff) {
  NdiDriverOptions o = fast_options("/nonexistent/aurora");
  NdiDriver driver(o);
  EXPECT_FALSE(driver.connect());
  EXPECT_NE(driver.last_error().find("/nonexistent/aurora"), std::string::npos);
  const auto t0 = Clock::now();
  EXPECT_EQ(driver.update(t0).status, PollStatus::kNotConnected);
  EXPECT_EQ(driver.counters().connect_failures, 2u);
  EXPECT_EQ(driver.current_backoff(), 100ms);
  driver.update(t0 + 40ms);  // before the 50 ms backoff: no attempt
  EXPECT_EQ(driver.counters().connect_failures, 2u);
  driver.update(t0 + 50ms);
  EXPECT_EQ(driver.counters().connect_failures, 3u);
  EXPECT_EQ(driver.current_backoff(), 200ms);
  driver.update(t0 + 150ms);
  driver.update(t0 + 350ms);
  EXPECT_EQ(driver.current_backoff(), 200ms);  // capped
  EXPECT_EQ(driver.counters().connect_failures, 5u);
}

TEST(NdiDriverScripted, UnparsableErrorAndResetRepliesDuringTracking) {
  std::atomic<int> mode{0};
  ScriptedDevice dev(ScriptedDevice::standard([&mode]() -> std::string {
    switch (mode.load()) {
      case 0: return ndi::encode_text_reply("010A+10000+00000+00000+00000+000100+000200-020000+00000"
                                            "000000310000002A\n0000");
      case 1: return ndi::encode_text_reply("010AGARBAGE-WITH-GOOD-CRC\n0000");
      case 2: return ndi::encode_text_reply("ERROR0C");
      default: return ndi::encode_text_reply("RESET");
    }
  }));
  NdiDriverOptions o = fast_options(dev.path());
  o.baud = 9600;  // the script does not emulate COMM
  NdiDriver driver(o);
  ASSERT_TRUE(driver.connect()) << driver.last_error();
  EXPECT_EQ(driver.firmware_version(), "scripted");
  auto r = driver.poll();
  ASSERT_EQ(r.status, PollStatus::kOk) << r.message;
  EXPECT_EQ(r.data.tools.at(0).frame_number, 0x2Au);
  EXPECT_DOUBLE_EQ(r.data.tools.at(0).position_mm[2], -200.0);

  mode = 1;
  r = driver.poll();
  EXPECT_EQ(r.status, PollStatus::kGarbled);
  EXPECT_EQ(driver.counters().unparsable, 1u);
  EXPECT_EQ(driver.counters().garbled, 1u);

  mode = 2;
  r = driver.poll();
  EXPECT_EQ(r.status, PollStatus::kDeviceError);
  EXPECT_EQ(r.device_error, 0x0C);
  EXPECT_EQ(driver.counters().device_errors, 1u);
  EXPECT_TRUE(driver.connected());

  mode = 3;
  r = driver.poll();
  EXPECT_EQ(r.status, PollStatus::kDeviceLost);
  EXPECT_NE(r.message.find("RESET"), std::string::npos) << r.message;
}

TEST(NdiDriverScripted, DeviceWithoutResetReplyStillConnects) {
  // A line that swallows the break (as a pty would without the in-band convention).
  ScriptedDevice dev([](const std::string& line) -> std::string {
    if (line == "<BREAK>") return "";
    return ScriptedDevice::standard([] { return ndi::encode_text_reply("000000"); })(line);
  });
  NdiDriverOptions o = fast_options(dev.path());
  o.baud = 9600;
  o.reset_timeout = 100ms;
  NdiDriver driver(o);
  ASSERT_TRUE(driver.connect()) << driver.last_error();
  const auto r = driver.poll();
  ASSERT_EQ(r.status, PollStatus::kOk) << r.message;
  EXPECT_TRUE(r.data.tools.empty());
}

TEST(NdiDriverScripted, SetupErrorsFailTheConnectionWithTheDeviceMessage) {
  ScriptedDevice dev([](const std::string& line) -> std::string {
    const auto p = ndi::parse_command(line);
    if (p.command && p.command->name == "TSTART") return ndi::encode_text_reply("ERROR12");
    return ScriptedDevice::standard([] { return std::string(); })(line);
  });
  NdiDriverOptions o = fast_options(dev.path());
  o.baud = 9600;
  NdiDriver driver(o);
  EXPECT_FALSE(driver.connect());
  EXPECT_NE(driver.last_error().find("TSTART"), std::string::npos) << driver.last_error();
  EXPECT_NE(driver.last_error().find("ERROR12"), std::string::npos) << driver.last_error();
  EXPECT_FALSE(driver.connected());
  EXPECT_EQ(driver.counters().connect_failures, 1u);
}
