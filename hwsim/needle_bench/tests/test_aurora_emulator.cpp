// The Aurora emulator spoken to byte by byte over its pty (no driver involved).
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <thread>

#include "hwsim/needle_bench/aurora_emulator.hpp"
#include "sensing/magnetic_tracker/ndi_protocol.hpp"
#include "sensing/magnetic_tracker/serial_port.hpp"

using namespace pliant;
using namespace std::chrono_literals;
using ndi::CommandForm;
using ndi::Reply;
using ndi::ReplyKind;

namespace {

// Speaks to the device the way a minimal host program would.
struct Client {
  ndi::SerialPort port;
  ndi::ReplyFramer framer;
  int drops = 0;

  explicit Client(const std::string& path, int baud = 9600) {
    EXPECT_TRUE(port.open(path, baud)) << port.error();
  }
  std::optional<Reply> wait(std::chrono::milliseconds timeout = 500ms) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      Reply r;
      ndi::DropReason why;
      const auto res = framer.next(&r, &why);
      if (res == ndi::ReplyFramer::Result::kReply) return r;
      if (res == ndi::ReplyFramer::Result::kDropped) {
        ++drops;
        return std::nullopt;
      }
      if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
      std::uint8_t buf[512];
      const auto rr = port.read_some(buf, sizeof buf, 10ms);
      if (rr.status == ndi::SerialPort::Status::kOk) framer.push(buf, rr.bytes);
      else if (rr.status != ndi::SerialPort::Status::kTimeout) return std::nullopt;
    }
  }
  std::optional<Reply> raw(const std::string& bytes, std::chrono::milliseconds timeout = 500ms) {
    framer.clear();
    EXPECT_EQ(port.write_all(bytes, 200ms).status, ndi::SerialPort::Status::kOk);
    return wait(timeout);
  }
  std::optional<Reply> cmd(const std::string& name, const std::string& params = "",
                           CommandForm form = CommandForm::kCrc,
                           std::chrono::milliseconds timeout = 500ms) {
    return raw(ndi::format_command(name, params, form), timeout);
  }
  void expect_okay(const std::string& name, const std::string& params = "") {
    const auto r = cmd(name, params);
    ASSERT_TRUE(r) << name << " " << params << ": no reply";
    EXPECT_EQ(r->kind, ReplyKind::kOkay) << name << " " << params << ": " << r->text;
  }
  void expect_error(const std::string& name, const std::string& params, int code) {
    const auto r = cmd(name, params);
    ASSERT_TRUE(r) << name << ": no reply";
    EXPECT_EQ(r->kind, ReplyKind::kError) << name << " " << params << ": " << r->text;
    EXPECT_EQ(r->code, code) << name << " " << params;
  }
  ndi::TrackingData tx(const std::string& option = "0001") {
    const auto r = cmd("TX", option);
    EXPECT_TRUE(r && r->kind == ReplyKind::kText) << (r ? r->text : "no reply");
    ndi::TrackingData d;
    std::string why;
    EXPECT_TRUE(r && ndi::decode_tx(r->text, &d, &why)) << why;
    return d;
  }
  void start_tracking() {
    expect_okay("INIT");
    expect_okay("PINIT", "0A");
    expect_okay("PENA", "0AD");
    expect_okay("TSTART");
  }
};

struct SimClock {
  std::shared_ptr<std::atomic<double>> t = std::make_shared<std::atomic<double>>(0.0);
  hwsim::TimeSource source() const {
    auto p = t;
    return [p] { return p->load(); };
  }
  void set(double s) { t->store(s); }
};

hwsim::CoilTruth fixed_truth(int, double) {
  hwsim::CoilTruth c;
  c.position_mm = {10.123456, -20.987654, -300.004999};
  // Axis tilted 30 deg from +z, plus a 40 deg roll about the axis the device cannot see.
  c.orientation = Eigen::AngleAxisd(30 * M_PI / 180, Eigen::Vector3d(1, 1, 0).normalized()) *
                  Eigen::AngleAxisd(40 * M_PI / 180, Eigen::Vector3d::UnitZ());
  return c;
}

std::string temp_dir() {
  char tmpl[] = "/tmp/pliant_aurora_XXXXXX";
  const char* d = mkdtemp(tmpl);
  EXPECT_NE(d, nullptr);
  return d ? d : "/tmp";
}

}  // namespace

TEST(AuroraEmulator, RejectsCommandsInTheWrongState) {
  hwsim::AuroraEmulator emu({}, fixed_truth);
  Client c(emu.device_path());
  c.expect_error("TX", "0001", ndi::error::kInvalidMode);
  c.expect_error("PINIT", "0A", ndi::error::kSystemNotInitialized);
  c.expect_error("TSTART", "", ndi::error::kSystemNotInitialized);
  c.expect_error("FOO", "", ndi::error::kInvalidCommand);
  auto r = c.raw("TX:0001FFFF\r");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->code, ndi::error::kBadCommandCrc);
  r = c.raw("INIT\r");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->code, ndi::error::kInvalidCommand);
  c.expect_okay("INIT");
  c.expect_error("TX", "0001", ndi::error::kInvalidMode);  // not tracking yet
  c.expect_error("PINIT", "0F", ndi::error::kInvalidPortHandle);
  c.expect_error("PENA", "0AD", ndi::error::kHandleNotInitialized);
  c.expect_okay("PINIT", "0A");
  c.expect_error("PENA", "0AX", ndi::error::kInvalidPriority);
  c.expect_error("PENA", "0A", ndi::error::kWrongParameterCount);
  c.expect_error("BEEP", "0", ndi::error::kParameterOutOfRange);
  EXPECT_GE(emu.stats().error_replies, 10u);
}

TEST(AuroraEmulator, SetupSequenceAndTrackingReplies) {
  SimClock clock;
  clock.set(1.0);
  hwsim::AuroraEmulator emu({}, fixed_truth, clock.source());
  Client c(emu.device_path());
  c.expect_okay("INIT");
  auto r = c.cmd("PHSR", "02");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->text, "010A001");
  c.expect_okay("PINIT", "0A");
  EXPECT_EQ(c.cmd("PHSR", "03")->text, "010A011");
  EXPECT_EQ(c.cmd("PHSR", "02")->text, "00");
  c.expect_okay("PENA", "0AD");
  EXPECT_EQ(c.cmd("PHSR", "04")->text, "010A031");
  r = c.cmd("BEEP", "1");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->text, "1");
  r = c.cmd("VER", "4");
  ASSERT_TRUE(r);
  EXPECT_NE(r->text.find("emulator"), std::string::npos);
  c.expect_okay("TSTART");
  EXPECT_TRUE(emu.tracking());
  c.expect_error("PENA", "0AD", ndi::error::kInvalidMode);
  c.expect_error("INIT", "", ndi::error::kInvalidMode);

  const ndi::TrackingData d = c.tx();
  ASSERT_EQ(d.tools.size(), 1u);
  const ndi::ToolFrame& f = d.tools[0];
  EXPECT_EQ(f.handle, 0x0A);
  EXPECT_EQ(f.status, ndi::ToolStatus::kValid);
  EXPECT_EQ(f.frame_number, 40u);  // 1.0 s at 40 Hz
  EXPECT_EQ(f.port_status, 0x31u);
  // Quantisation: 0.01 mm.
  EXPECT_DOUBLE_EQ(f.position_mm[0], 10.12);
  EXPECT_DOUBLE_EQ(f.position_mm[1], -20.99);
  EXPECT_DOUBLE_EQ(f.position_mm[2], -300.0);
  // 5-DOF: the roll is gone (z = 0) and the axis is the truth's.
  EXPECT_EQ(f.rotation.z, 0.0);
  double axis[3];
  ndi::axis_from_quaternion(f.rotation, axis);
  const Eigen::Vector3d truth_axis = fixed_truth(0, 0).orientation * Eigen::Vector3d::UnitZ();
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(axis[k], truth_axis[k], 3e-4);
  EXPECT_DOUBLE_EQ(f.rms_error, 0.05);

  // BX carries the same measurement in binary.
  r = c.cmd("BX", "0001");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->kind, ReplyKind::kBinary);
  ndi::TrackingData b;
  ASSERT_TRUE(ndi::decode_bx(r->body, &b));
  ASSERT_EQ(b.tools.size(), 1u);
  EXPECT_NEAR(b.tools[0].position_mm[0], 10.12, 1e-4);
  EXPECT_NEAR(b.tools[0].rotation.w, f.rotation.w, 1e-6);
  EXPECT_EQ(b.tools[0].frame_number, 40u);

  // Plain (no CRC) commands are understood too.
  r = c.cmd("TX", "0001", CommandForm::kPlain);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->kind, ReplyKind::kText);
  c.expect_error("TX", "0002", ndi::error::kParameterOutOfRange);  // unsupported option
  c.expect_okay("TSTOP");
  c.expect_error("TX", "0001", ndi::error::kInvalidMode);
  EXPECT_GE(emu.stats().tracking_replies, 3u);
}

TEST(AuroraEmulator, FrameNumberFollowsTheTimeSource) {
  SimClock clock;
  hwsim::AuroraEmulator emu({}, fixed_truth, clock.source());
  Client c(emu.device_path());
  c.start_tracking();
  clock.set(2.5);
  EXPECT_EQ(c.tx().tools.at(0).frame_number, 100u);
  clock.set(2.51);  // same frame: identical data
  const std::string a = c.cmd("TX", "0001")->text;
  EXPECT_EQ(c.cmd("TX", "0001")->text, a);
  clock.set(100.0);
  EXPECT_EQ(c.tx().tools.at(0).frame_number, 4000u);
  c.expect_okay("TSTOP");
  c.expect_okay("TSTART", "80");  // restart frame numbering
  clock.set(100.5);
  EXPECT_EQ(c.tx().tools.at(0).frame_number, 20u);
}

TEST(AuroraEmulator, MissingOutsideTheFieldVolume) {
  SimClock clock;
  auto truth = [](int, double t) {
    hwsim::CoilTruth c;
    c.position_mm = t < 1.0 ? Eigen::Vector3d(0, 0, -200) : Eigen::Vector3d(0, 0, -600);
    c.in_field = t < 2.0 || t >= 3.0;
    if (t >= 3.0) c.position_mm = {0, 300, -200};  // outside in y
    return c;
  };
  hwsim::AuroraEmulator emu({}, truth, clock.source());
  Client c(emu.device_path());
  c.start_tracking();
  EXPECT_EQ(c.tx().tools.at(0).status, ndi::ToolStatus::kValid);
  clock.set(1.5);
  ndi::ToolFrame f = c.tx().tools.at(0);
  EXPECT_EQ(f.status, ndi::ToolStatus::kMissing);
  EXPECT_TRUE(f.out_of_volume());
  EXPECT_EQ(f.port_status, 0x71u);
  // Option 0800 reports the transform anyway, flagged.
  f = c.tx("0801").tools.at(0);
  EXPECT_EQ(f.status, ndi::ToolStatus::kValid);
  EXPECT_TRUE(f.out_of_volume());
  EXPECT_DOUBLE_EQ(f.position_mm[2], -600.0);
  clock.set(2.5);  // provider says out of field although inside the box
  EXPECT_EQ(c.tx().tools.at(0).status, ndi::ToolStatus::kMissing);
  clock.set(3.5);
  EXPECT_EQ(c.tx().tools.at(0).status, ndi::ToolStatus::kMissing);
}

TEST(AuroraEmulator, CommSwitchesTheDeviceBaudRate) {
  hwsim::AuroraEmulator emu({}, fixed_truth);
  Client c(emu.device_path());
  c.expect_okay("INIT");
  c.expect_okay("COMM", "50000");
  EXPECT_EQ(emu.device_baud(), 115200);
  // The host still talks at 9600: the device cannot understand it.
  EXPECT_FALSE(c.cmd("VER", "4", CommandForm::kCrc, 150ms));
  EXPECT_GT(emu.stats().ignored_bytes, 0u);
  ASSERT_TRUE(c.port.set_baud(115200));
  const auto r = c.cmd("VER", "4");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->kind, ReplyKind::kText);
  c.expect_error("COMM", "90000", ndi::error::kParameterOutOfRange);
  c.expect_error("COMM", "51000", ndi::error::kCommParamsFailed);  // 7 data bits
}

TEST(AuroraEmulator, BreakResetsTheDevice) {
  hwsim::AuroraEmulator emu({}, fixed_truth);
  Client c(emu.device_path());
  c.start_tracking();
  c.expect_okay("COMM", "50000");
  ASSERT_TRUE(c.port.set_baud(115200));
  EXPECT_EQ(c.tx().tools.size(), 1u);
  ASSERT_TRUE(c.port.set_baud(9600));  // as a host does before sending a break
  c.framer.clear();
  ASSERT_TRUE(c.port.send_break());
  const auto r = c.wait();
  ASSERT_TRUE(r);
  EXPECT_EQ(r->kind, ReplyKind::kReset);
  EXPECT_EQ(emu.stats().breaks, 1u);
  EXPECT_FALSE(emu.tracking());
  EXPECT_EQ(emu.device_baud(), 9600);
  c.expect_error("TX", "0001", ndi::error::kInvalidMode);
  c.expect_error("PINIT", "0A", ndi::error::kSystemNotInitialized);
  // The RESET command does the same.
  const auto rr = c.cmd("RESET", "0");
  ASSERT_TRUE(rr);
  EXPECT_EQ(rr->kind, ReplyKind::kReset);
  EXPECT_EQ(emu.stats().breaks, 2u);
}

TEST(AuroraEmulator, PhrqAssignsHandlesWhenNotAutomatic) {
  hwsim::AuroraEmulatorOptions o;
  o.auto_assign_handles = false;
  o.num_tools = 2;
  hwsim::AuroraEmulator emu(o, fixed_truth);
  Client c(emu.device_path());
  c.expect_okay("INIT");
  EXPECT_EQ(c.cmd("PHSR", "00")->text, "00");
  auto r = c.cmd("PHRQ", "*********002**");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->text, "0A");
  c.expect_error("PHRQ", "*********002**", ndi::error::kPortAlreadyAssigned);
  c.expect_error("PHRQ", "*********007**", ndi::error::kInvalidPortDescription);
  r = c.cmd("PHRQ", "*************");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->code, ndi::error::kWrongParameterCount);
  r = c.cmd("PHRQ", "*********0****");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->text, "0B");
  EXPECT_EQ(c.cmd("PHSR", "02")->text, "020B0010A001");
  c.expect_okay("PHF", "0B");
  EXPECT_EQ(c.cmd("PHSR", "00")->text, "010A001");
}

TEST(AuroraEmulator, SeveralToolsEachGetAHandle) {
  hwsim::AuroraEmulatorOptions o;
  o.num_tools = 3;
  auto truth = [](int i, double) {
    hwsim::CoilTruth c;
    c.position_mm = {10.0 * i, 0, -200};
    return c;
  };
  hwsim::AuroraEmulator emu(o, truth);
  Client c(emu.device_path());
  c.expect_okay("INIT");
  EXPECT_EQ(c.cmd("PHSR", "02")->text, "030A0010B0010C001");
  for (const char* h : {"0A", "0B", "0C"}) {
    c.expect_okay("PINIT", h);
    c.expect_okay("PENA", std::string(h) + "D");
  }
  c.expect_okay("TSTART");
  const auto d = c.tx();
  ASSERT_EQ(d.tools.size(), 3u);
  EXPECT_EQ(d.tools[2].handle, 0x0C);
  EXPECT_DOUBLE_EQ(d.tools[2].position_mm[0], 20.0);
}

TEST(AuroraEmulator, NoiseHasTheConfiguredSpreadAndNoRoll) {
  SimClock clock;
  hwsim::AuroraEmulatorOptions o;
  o.position_noise_mm = 1.0;
  o.orientation_noise_deg = 2.0;
  o.seed = 42;
  o.pace_bytes = false;  // 400 replies: the line's byte timing has its own test
  hwsim::AuroraEmulator emu(o, fixed_truth, clock.source());
  Client c(emu.device_path(), 9600);
  c.start_tracking();
  const hwsim::CoilTruth truth = fixed_truth(0, 0);
  const Eigen::Vector3d axis0 = truth.orientation * Eigen::Vector3d::UnitZ();
  const int n = 400;
  double sum2 = 0.0, tilt2 = 0.0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    clock.set(i / 40.0 + 1e-3);
    const ndi::ToolFrame f = c.tx().tools.at(0);
    ASSERT_EQ(f.frame_number, static_cast<std::uint32_t>(i));
    EXPECT_EQ(f.rotation.z, 0.0);
    const Eigen::Vector3d p(f.position_mm[0], f.position_mm[1], f.position_mm[2]);
    mean += p;
    sum2 += (p - truth.position_mm).squaredNorm();
    double a[3];
    ndi::axis_from_quaternion(f.rotation, a);
    const double ang = std::acos(std::clamp(Eigen::Vector3d(a[0], a[1], a[2]).dot(axis0), -1.0, 1.0));
    tilt2 += ang * ang;
  }
  mean /= n;
  EXPECT_LT((mean - truth.position_mm).norm(), 0.3);
  EXPECT_NEAR(std::sqrt(sum2 / (3 * n)), 1.0, 0.15);
  // orientation_noise_deg is the RMS of the total tilt angle (the specification's figure).
  EXPECT_NEAR(std::sqrt(tilt2 / n) * 180 / M_PI, 2.0, 0.3);
}

TEST(AuroraEmulator, SymlinkIsStableAndOwned) {
  const std::string dir = temp_dir();
  const std::string link = dir + "/aurora";
  std::string first_slave;
  {
    hwsim::AuroraEmulatorOptions o;
    o.symlink_path = link;
    hwsim::AuroraEmulator a(o, fixed_truth);
    EXPECT_EQ(a.device_path(), link);
    first_slave = a.slave_path();
    char target[256] = {};
    ASSERT_GT(readlink(link.c_str(), target, sizeof target - 1), 0);
    EXPECT_EQ(std::string(target), a.slave_path());
    Client c(link);
    c.expect_okay("INIT");
    {
      // A second emulator takes the path over; the first must not delete its link.
      hwsim::AuroraEmulator b(o, fixed_truth);
      a.close_pty();
      char t2[256] = {};
      ASSERT_GT(readlink(link.c_str(), t2, sizeof t2 - 1), 0);
      EXPECT_EQ(std::string(t2), b.slave_path());
    }
    struct stat st;
    EXPECT_NE(lstat(link.c_str(), &st), 0);  // b removed its own link
  }
  // A regular file at the path is never clobbered.
  FILE* f = std::fopen(link.c_str(), "w");
  ASSERT_NE(f, nullptr);
  std::fclose(f);
  hwsim::AuroraEmulatorOptions o;
  o.symlink_path = link;
  EXPECT_THROW(hwsim::AuroraEmulator(o, fixed_truth), std::runtime_error);
  unlink(link.c_str());
  rmdir(dir.c_str());
}

TEST(AuroraEmulator, FaultInjection) {
  SimClock clock;
  hwsim::AuroraEmulatorOptions o;
  o.symlink_path = temp_dir() + "/aurora";
  hwsim::AuroraEmulator emu(o, fixed_truth, clock.source());
  Client c(emu.device_path());
  c.start_tracking();

  emu.garble_next_replies(2);
  EXPECT_FALSE(c.cmd("TX", "0001"));
  EXPECT_FALSE(c.cmd("BX", "0001"));
  EXPECT_EQ(c.drops, 2);
  EXPECT_EQ(c.tx().tools.size(), 1u);

  emu.truncate_next_replies(1);
  EXPECT_FALSE(c.cmd("TX", "0001", CommandForm::kCrc, 200ms));
  EXPECT_GT(c.framer.pending(), 10u);  // half a reply, never finished
  EXPECT_EQ(c.tx().tools.size(), 1u);
  EXPECT_EQ(emu.stats().faults_applied, 3u);

  emu.stall_for(300ms);
  EXPECT_FALSE(c.cmd("TX", "0001", CommandForm::kCrc, 100ms));
  std::this_thread::sleep_for(300ms);
  EXPECT_EQ(c.tx().tools.size(), 1u);

  const std::string link = emu.device_path();
  emu.close_pty();
  EXPECT_FALSE(emu.is_open());
  std::uint8_t buf[8];
  EXPECT_EQ(c.port.read_some(buf, sizeof buf, 500ms).status, ndi::SerialPort::Status::kClosed);
  struct stat st;
  EXPECT_NE(lstat(link.c_str(), &st), 0);
  rmdir(link.substr(0, link.rfind('/')).c_str());
}

// ---- measurement model: the device's errors beyond white noise --------------------------

static hwsim::CoilTruth truth_at(const Eigen::Vector3d& p_mm) {
  hwsim::CoilTruth t;
  t.position_mm = p_mm;
  t.orientation = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 0).normalized());
  return t;
}

TEST(CoilMeasurementModel, OrientationNoiseTotalAngleIsTheSpecification) {
  hwsim::AuroraEmulatorOptions o;
  o.orientation_noise_deg = 0.5;  // Aurora 5-DOF specification
  hwsim::CoilMeasurementModel m(o, 3);
  const hwsim::CoilTruth t = truth_at({0, 0, -200});
  const Eigen::Vector3d axis0 = t.orientation * Eigen::Vector3d::UnitZ();
  double s2 = 0;
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    const hwsim::CoilReading r = m.read(t, k);
    double a[3];
    ndi::axis_from_quaternion(r.rotation, a);
    const double ang = std::acos(std::clamp(Eigen::Vector3d(a[0], a[1], a[2]).dot(axis0), -1.0, 1.0));
    s2 += ang * ang;
  }
  // Before: 0.5 deg per perpendicular axis gave a 0.71 deg total.
  EXPECT_NEAR(std::sqrt(s2 / n) * 180 / M_PI, 0.5, 0.02);
}

TEST(CoilMeasurementModel, NoiseIsAr1CorrelatedWithTheConfiguredTimeConstant) {
  hwsim::AuroraEmulatorOptions o;
  o.position_noise_mm = 1.0;
  o.noise_correlation_s = 0.1;
  o.frame_rate_hz = 40.0;
  hwsim::CoilMeasurementModel m(o, 5);
  const double a = std::exp(-1.0 / 4.0);
  EXPECT_NEAR(m.ar_coefficient(), a, 1e-12);
  const hwsim::CoilTruth t = truth_at({0, 0, -200});
  auto err = [&](std::int64_t k) { return m.read(t, k).position_mm[0] - 0.0; };
  const int n = 40000;
  std::vector<double> e(n);
  for (int k = 0; k < n; ++k) e[static_cast<std::size_t>(k)] = err(k);
  double s0 = 0, s1 = 0, s4 = 0;
  for (int k = 4; k < n; ++k) {
    s0 += e[k] * e[k];
    s1 += e[k] * e[k - 1];
    s4 += e[k] * e[k - 4];
  }
  EXPECT_NEAR(std::sqrt(s0 / (n - 4)), 1.0, 0.05);  // stationary SD = sigma
  EXPECT_NEAR(s1 / s0, a, 0.02);
  EXPECT_NEAR(s4 / s0, std::pow(a, 4), 0.03);
  // Skipped frames decorrelate as the elapsed frames say: lag-8 pairs via one call each.
  hwsim::CoilMeasurementModel g(o, 6);
  double p0 = 0, p8 = 0, prev = g.read(t, 0).position_mm[0];
  for (int k = 1; k < 6000; ++k) {
    const double x = g.read(t, 8 * k).position_mm[0];
    p0 += x * x;
    p8 += x * prev;
    prev = x;
  }
  EXPECT_NEAR(p8 / p0, std::pow(a, 8), 0.04);
  // White noise without a time constant.
  o.noise_correlation_s = 0.0;
  EXPECT_EQ(hwsim::CoilMeasurementModel(o, 1).ar_coefficient(), 0.0);
}

TEST(CoilMeasurementModel, DistortionIsSmoothBoundedAndTheRoomsNotTheRuns) {
  hwsim::AuroraEmulatorOptions o;
  o.distortion_mm = 1.0;
  o.distortion_wavelength_mm = 500.0;
  hwsim::CoilMeasurementModel m(o, 1), other_seed(o, 99);
  double max_b = 0, s2 = 0, max_slope = 0;
  int n = 0;
  for (double x = -250; x <= 250; x += 25)
    for (double y = -250; y <= 250; y += 25)
      for (double z = -550; z <= -50; z += 25) {
        const Eigen::Vector3d p(x, y, z);
        const Eigen::Vector3d b = m.distortion_mm(p);
        max_b = std::max(max_b, b.norm());
        s2 += b.squaredNorm();
        ++n;
        max_slope = std::max(max_slope, (m.distortion_mm(p + Eigen::Vector3d(1, 1, 1) / std::sqrt(3.0)) - b).norm());
        EXPECT_EQ(b, other_seed.distortion_mm(p));
      }
  EXPECT_LE(max_b, 1.0 + 1e-12);
  EXPECT_GT(max_b, 0.8);                     // up to ~1 mm somewhere in the volume
  EXPECT_GT(std::sqrt(s2 / n), 0.4);         // sub-millimetre typically
  EXPECT_LT(std::sqrt(s2 / n), 0.9);
  EXPECT_LT(max_slope, 2 * M_PI / 500.0 * 1.0 + 1e-9);  // at most 12.6 um per mm
  // Noise-free readings carry exactly the bias (to the TX resolution).
  const Eigen::Vector3d p(30, -40, -250);
  const hwsim::CoilReading r = m.read(truth_at(p), 0);
  const Eigen::Vector3d b = m.distortion_mm(p);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(r.position_mm[k], p[k] + b[k], 0.005 + 1e-9);
  o.distortion_seed = 2;
  EXPECT_NE(hwsim::CoilMeasurementModel(o, 1).distortion_mm(p), b);
}

TEST(CoilTruthHistory, InterpolatesAndForgets) {
  hwsim::CoilTruthHistory h(0.5);
  EXPECT_FALSE(h.at(0.0).position_mm.allFinite());
  for (int i = 0; i <= 100; ++i) h.push(i * 0.01, truth_at({i * 1.0, 0, -100}));
  EXPECT_NEAR(h.at(0.555).position_mm.x(), 55.5, 1e-9);
  EXPECT_NEAR(h.at(2.0).position_mm.x(), 100.0, 1e-12);   // newest
  EXPECT_NEAR(h.at(0.0).position_mm.x(), 49.0, 1.0 + 1e-9);  // older than the span: the oldest kept
  h.push(0.0, truth_at({-1, 0, 0}));  // time went back (a new session): history restarts
  EXPECT_NEAR(h.at(1.0).position_mm.x(), -1.0, 1e-12);
}

TEST(AuroraEmulator, FramesReportThePoseLatencyEarlier) {
  SimClock clock;
  hwsim::AuroraEmulatorOptions o;
  o.latency_s = 0.03;
  o.pace_bytes = false;
  auto moving = [](int, double t) { return truth_at({100.0 * t, 0, -200}); };  // 0.1 mm per ms
  hwsim::AuroraEmulator emu(o, moving, clock.source());
  Client c(emu.device_path(), 9600);
  c.start_tracking();
  for (int k : {10, 11, 40}) {
    clock.set(k / 40.0 + 1e-4);
    const ndi::ToolFrame f = c.tx().tools.at(0);
    ASSERT_EQ(f.frame_number, static_cast<std::uint32_t>(k));
    EXPECT_NEAR(f.position_mm[0], 100.0 * (k / 40.0 - 0.03), 0.006) << "frame " << k;
  }
}

// One TX at 9600 baud on a tracking emulator: the wall time from the command to its whole
// reply, and the reply's wire time (text + 4 CRC digits + CR, 10 bits per byte).
struct TimedReply {
  double wall_s = 0.0;
  double wire_s = 0.0;
};
TimedReply timed_tx(hwsim::AuroraEmulator& emu) {
  Client c(emu.device_path(), 9600);
  c.start_tracking();
  c.framer.clear();
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = c.cmd("TX", "0001", CommandForm::kCrc, 2000ms);
  const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_TRUE(r);
  return {dt, r ? static_cast<double>(r->text.size() + 5) * 10.0 / 9600.0 : 0.0};
}

TEST(AuroraEmulator, RepliesLeaveAtTheLinesByteRate) {
  auto reply_time = [](bool pace) {
    hwsim::AuroraEmulatorOptions o;
    o.pace_bytes = pace;
    hwsim::AuroraEmulator emu(o, fixed_truth);  // steady clock: the line's own time
    return timed_tx(emu);
  };
  const TimedReply paced = reply_time(true);
  ASSERT_GT(paced.wire_s, 60 * 10.0 / 9600.0);
  // 10 bits per byte at 9600 baud on the emulator's clock (the command's own bytes are not
  // paced by the host side).
  EXPECT_GE(paced.wall_s, 0.95 * paced.wire_s);
  EXPECT_LT(paced.wall_s, paced.wire_s + 0.15);
  const TimedReply fast = reply_time(false);
  EXPECT_LT(fast.wall_s, 0.5 * fast.wire_s);
}

TEST(AuroraEmulator, BytePacingFollowsTheEmulatorClock) {
  // A clock at 4x real time: the reply's wire time shrinks 4x in wall time.
  hwsim::AuroraEmulatorOptions o;
  const auto t0 = std::chrono::steady_clock::now();
  auto fast_clock = [t0] { return 4.0 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  hwsim::AuroraEmulator emu(o, fixed_truth, fast_clock);
  const TimedReply r = timed_tx(emu);
  ASSERT_GT(r.wire_s, 0.0);
  EXPECT_GE(r.wall_s, 0.9 * r.wire_s / 4.0);
  EXPECT_LT(r.wall_s, 0.75 * r.wire_s);
}

TEST(AuroraEmulator, AClockThatStandsWhileTheHostWaitsDoesNotPaceTheReply) {
  // A lockstep sim clock stands until the driver, which waits for this reply, has answered the
  // round: pacing on it can only end at the wall-time bound (20 ms + 4x the wire time per
  // reply, every 40 Hz poll). Told that the clock does not run, the emulator sends at once.
  auto reply_time = [](bool clock_runs) {
    SimClock frozen;
    frozen.set(1.0);
    hwsim::AuroraEmulatorOptions o;  // pace_bytes
    hwsim::AuroraEmulator emu(o, fixed_truth, frozen.source(), [clock_runs] { return clock_runs; });
    return timed_tx(emu);
  };
  const TimedReply stood = reply_time(true);
  ASSERT_GT(stood.wire_s, 0.06);
  EXPECT_GE(stood.wall_s, 0.95 * (0.02 + 4.0 * stood.wire_s)) << "a standing clock paced up to the wall bound";
  const TimedReply unpaced = reply_time(false);
  EXPECT_LT(unpaced.wall_s, 0.5 * unpaced.wire_s);
}

TEST(AuroraEmulator, OptionsAreValidated) {
  hwsim::AuroraEmulatorOptions o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.num_tools = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("num_tools"), std::string::npos);
  o = {};
  o.frame_rate_hz = 0;
  EXPECT_FALSE(o.IsValid());
  o = {};
  o.position_noise_mm = -1;
  EXPECT_FALSE(o.IsValid());
  o = hwsim::AuroraEmulatorOptions();
  o.latency_s = -0.01;
  EXPECT_FALSE(o.IsValid());
  o = hwsim::AuroraEmulatorOptions();
  o.noise_correlation_s = std::nan("");
  EXPECT_FALSE(o.IsValid());
  o = hwsim::AuroraEmulatorOptions();
  o.distortion_mm = -1;
  EXPECT_FALSE(o.IsValid());
  o = {};
  o.volume.max_mm.x() = -300;
  EXPECT_FALSE(o.IsValid());
  o = {};
  o.version_text = "bad\rtext";
  EXPECT_FALSE(o.IsValid());
  EXPECT_THROW(hwsim::AuroraEmulator(hwsim::AuroraEmulatorOptions{}, hwsim::PoseProvider{}),
               std::invalid_argument);
  o = {};
  o.num_tools = 0;
  EXPECT_THROW(hwsim::AuroraEmulator(o, fixed_truth), std::invalid_argument);
}
