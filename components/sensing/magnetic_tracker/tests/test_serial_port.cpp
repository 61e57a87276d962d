// SerialPort on a real pseudo-terminal pair (the test holds the master side).
#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <string>
#include <vector>

#include "sensing/magnetic_tracker/serial_port.hpp"

using pliant::ndi::SerialPort;
using namespace std::chrono_literals;

namespace {

struct Pty {
  int master = -1;
  std::string slave;
  Pty() {
    master = posix_openpt(O_RDWR | O_NOCTTY);
    EXPECT_GE(master, 0);
    EXPECT_EQ(grantpt(master), 0);
    EXPECT_EQ(unlockpt(master), 0);
    char name[128];
    EXPECT_EQ(ptsname_r(master, name, sizeof name), 0);
    slave = name;
  }
  ~Pty() {
    if (master >= 0) close(master);
  }
  std::string read_master(std::chrono::milliseconds timeout) {
    std::string out;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      struct pollfd p {master, POLLIN, 0};
      if (poll(&p, 1, 10) > 0 && (p.revents & POLLIN)) {
        char buf[256];
        const ssize_t n = read(master, buf, sizeof buf);
        if (n > 0) out.append(buf, static_cast<std::size_t>(n));
      }
    }
    return out;
  }
};

std::string read_port(SerialPort& port, std::size_t want, std::chrono::milliseconds timeout) {
  std::string out;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (out.size() < want && std::chrono::steady_clock::now() < deadline) {
    std::uint8_t buf[256];
    const auto r = port.read_some(buf, sizeof buf, 20ms);
    if (r.status == SerialPort::Status::kOk) out.append(reinterpret_cast<char*>(buf), r.bytes);
    else if (r.status != SerialPort::Status::kTimeout) break;
  }
  return out;
}

}  // namespace

TEST(SerialPort, RawBidirectionalTransferOnPty) {
  Pty pty;
  SerialPort port;
  ASSERT_TRUE(port.open(pty.slave, 9600)) << port.error();
  EXPECT_TRUE(port.is_pseudo_terminal());
  EXPECT_EQ(port.baud(), 9600);

  // CR and LF must pass untranslated in both directions (raw mode).
  const std::string to_device = "TX:0001031A\r";
  ASSERT_EQ(port.write_all(to_device, 100ms).status, SerialPort::Status::kOk);
  EXPECT_EQ(pty.read_master(100ms), to_device);

  const std::string from_device = "01\n0000ABCD\r\x11\x13";
  ASSERT_EQ(write(pty.master, from_device.data(), from_device.size()),
            static_cast<ssize_t>(from_device.size()));
  EXPECT_EQ(read_port(port, from_device.size(), 500ms), from_device);
}

TEST(SerialPort, ReadTimesOutWithinBound) {
  Pty pty;
  SerialPort port;
  ASSERT_TRUE(port.open(pty.slave, 115200)) << port.error();
  std::uint8_t buf[8];
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = port.read_some(buf, sizeof buf, 50ms);
  const auto dt = std::chrono::steady_clock::now() - t0;
  EXPECT_EQ(r.status, SerialPort::Status::kTimeout);
  EXPECT_GE(dt, 45ms);
  EXPECT_LT(dt, 500ms);
}

TEST(SerialPort, SetBaudIsVisibleInTermios) {
  Pty pty;
  SerialPort port;
  ASSERT_TRUE(port.open(pty.slave, 9600)) << port.error();
  ASSERT_TRUE(port.set_baud(115200)) << port.error();
  struct termios t;
  ASSERT_EQ(tcgetattr(port.fd(), &t), 0);
  EXPECT_EQ(cfgetospeed(&t), B115200);
  EXPECT_EQ(cfgetispeed(&t), B115200);
  EXPECT_EQ(t.c_iflag & ICRNL, 0u);
  EXPECT_EQ(t.c_oflag & OPOST, 0u);
  EXPECT_EQ(t.c_lflag & (ICANON | ECHO), 0u);
  EXPECT_EQ(t.c_cflag & CSIZE, static_cast<tcflag_t>(CS8));
  EXPECT_FALSE(port.set_baud(14400));  // no termios speed for it
  EXPECT_FALSE(SerialPort::baud_supported(14400));
}

TEST(SerialPort, BreakOnPtyIsSentInBand) {
  Pty pty;
  SerialPort port;
  ASSERT_TRUE(port.open(pty.slave, 9600)) << port.error();
  ASSERT_TRUE(port.send_break());
  EXPECT_EQ(pty.read_master(100ms), std::string("\xFF\x00\x00", 3));
  port.set_pty_break_in_band(false);
  ASSERT_TRUE(port.send_break());
  EXPECT_EQ(pty.read_master(50ms), "");
}

TEST(SerialPort, MasterCloseIsReportedAsClosed) {
  Pty pty;
  SerialPort port;
  ASSERT_TRUE(port.open(pty.slave, 9600)) << port.error();
  close(pty.master);
  pty.master = -1;
  std::uint8_t buf[8];
  const auto r = port.read_some(buf, sizeof buf, 500ms);
  EXPECT_EQ(r.status, SerialPort::Status::kClosed);
  EXPECT_FALSE(port.error().empty());
  EXPECT_EQ(port.write_all("INIT \r", 100ms).status, SerialPort::Status::kClosed);
}

TEST(SerialPort, OpenFailuresAreClear) {
  SerialPort port;
  EXPECT_FALSE(port.open("/nonexistent/ttyUSB9", 9600));
  EXPECT_NE(port.error().find("/nonexistent/ttyUSB9"), std::string::npos);
  EXPECT_FALSE(port.is_open());

  char tmpl[] = "/tmp/pliant_serial_XXXXXX";
  const int fd = mkstemp(tmpl);
  ASSERT_GE(fd, 0);
  close(fd);
  EXPECT_FALSE(port.open(tmpl, 9600));
  EXPECT_NE(port.error().find("not a terminal"), std::string::npos);
  unlink(tmpl);

  Pty pty;
  EXPECT_FALSE(port.open(pty.slave, 12345));

  // A second opener of the same line is refused instead of interleaving bytes.
  SerialPort a, b;
  ASSERT_TRUE(a.open(pty.slave, 9600)) << a.error();
  EXPECT_FALSE(b.open(pty.slave, 9600));
  EXPECT_NE(b.error().find("in use"), std::string::npos);
  a.close();
  EXPECT_TRUE(b.open(pty.slave, 9600)) << b.error();

  std::uint8_t buf[4];
  SerialPort closed;
  EXPECT_EQ(closed.read_some(buf, 4, 1ms).status, SerialPort::Status::kError);
}
