#include "sensing/magnetic_tracker/serial_port.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <utility>

namespace pliant::ndi {

namespace {

bool speed_of(int baud, speed_t* s) {
  switch (baud) {
    case 9600: *s = B9600; return true;
    case 19200: *s = B19200; return true;
    case 38400: *s = B38400; return true;
    case 57600: *s = B57600; return true;
    case 115200: *s = B115200; return true;
    case 230400: *s = B230400; return true;
#ifdef B921600
    case 921600: *s = B921600; return true;
#endif
    default: return false;
  }
}

// Linux Unix98 pty slaves have majors 136..143 (UNIX98_PTY_SLAVE_MAJOR and the 7 after it).
bool fd_is_pty_slave(int fd) {
  struct stat st;
  if (fstat(fd, &st) != 0 || !S_ISCHR(st.st_mode)) return false;
  const unsigned maj = major(st.st_rdev);
  return maj >= 136 && maj <= 143;
}

int remaining_ms(std::chrono::steady_clock::time_point deadline) {
  const auto left =
      std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
  if (left.count() <= 0) return 0;
  return static_cast<int>(std::min<long long>(left.count(), 1 << 30));
}

}  // namespace

SerialPort::~SerialPort() { close(); }

SerialPort::SerialPort(SerialPort&& o) noexcept { *this = std::move(o); }

SerialPort& SerialPort::operator=(SerialPort&& o) noexcept {
  if (this != &o) {
    close();
    fd_ = std::exchange(o.fd_, -1);
    baud_ = o.baud_;
    is_pty_ = o.is_pty_;
    pty_break_in_band_ = o.pty_break_in_band_;
    path_ = std::move(o.path_);
    error_ = std::move(o.error_);
  }
  return *this;
}

bool SerialPort::termios_speed(int baud, speed_t* speed) { return speed_of(baud, speed); }

bool SerialPort::baud_supported(int baud) {
  speed_t s;
  return speed_of(baud, &s);
}

void SerialPort::set_errno_error(const char* what) {
  error_ = std::string(what) + " " + path_ + ": " + std::strerror(errno);
}

bool SerialPort::open(const std::string& path, int baud) {
  close();
  path_ = path;
  error_.clear();
  speed_t s;
  if (!speed_of(baud, &s)) {
    error_ = "unsupported baud rate " + std::to_string(baud);
    return false;
  }
  // O_NONBLOCK: reads never block (poll() does the waiting) and open() does not wait for
  // carrier detect on lines without CLOCAL yet.
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    set_errno_error("cannot open");
    return false;
  }
  if (!isatty(fd)) {
    error_ = path + " is not a terminal device";
    ::close(fd);
    return false;
  }
  if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
    error_ = path + " is in use by another process (lock held)";
    ::close(fd);
    return false;
  }
  fd_ = fd;
  is_pty_ = fd_is_pty_slave(fd);
  if (!apply_termios(baud)) {
    const std::string e = error_;
    close();
    error_ = e;
    return false;
  }
  tcflush(fd_, TCIOFLUSH);
  return true;
}

bool SerialPort::apply_termios(int baud) {
  speed_t s;
  if (!speed_of(baud, &s)) {
    error_ = "unsupported baud rate " + std::to_string(baud);
    return false;
  }
  struct termios t;
  if (tcgetattr(fd_, &t) != 0) {
    set_errno_error("tcgetattr");
    return false;
  }
  // Raw: no CR/LF translation (replies end in CR and carry LFs), no echo, no signals, no
  // software flow control (XON/XOFF bytes can appear in BX payloads).
  t.c_iflag &= ~static_cast<tcflag_t>(IGNBRK | BRKINT | PARMRK | ISTRIP | INLCR | IGNCR | ICRNL |
                                      IXON | IXOFF | IXANY | INPCK);
  t.c_oflag &= ~static_cast<tcflag_t>(OPOST);
  t.c_lflag &= ~static_cast<tcflag_t>(ECHO | ECHONL | ICANON | ISIG | IEXTEN);
  t.c_cflag &= ~static_cast<tcflag_t>(CSIZE | PARENB | CSTOPB | CRTSCTS);
  t.c_cflag |= CS8 | CREAD | CLOCAL;
  // VMIN=1 with O_NONBLOCK makes "no data" an EAGAIN, so that read() == 0 only ever means
  // hang-up (with VMIN=0 the tty layer returns 0 for both).
  t.c_cc[VMIN] = 1;
  t.c_cc[VTIME] = 0;
  cfsetispeed(&t, s);
  cfsetospeed(&t, s);
  if (tcsetattr(fd_, TCSANOW, &t) != 0) {
    set_errno_error("tcsetattr");
    return false;
  }
  // tcsetattr succeeds if any one change took; check the speed really is what we asked.
  struct termios check;
  if (tcgetattr(fd_, &check) != 0 || cfgetospeed(&check) != s) {
    error_ = "device refused baud rate " + std::to_string(baud);
    return false;
  }
  baud_ = baud;
  return true;
}

void SerialPort::close() {
  if (fd_ >= 0) {
    ::close(fd_);  // also releases the flock
    fd_ = -1;
  }
  is_pty_ = false;
  baud_ = 0;
}

bool SerialPort::set_baud(int baud) {
  if (fd_ < 0) {
    error_ = "port not open";
    return false;
  }
  tcdrain(fd_);
  return apply_termios(baud);
}

SerialPort::IoResult SerialPort::read_some(std::uint8_t* buf, std::size_t n,
                                           std::chrono::milliseconds timeout) {
  if (fd_ < 0) {
    error_ = "port not open";
    return {Status::kError, 0};
  }
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    struct pollfd p {fd_, POLLIN, 0};
    const int r = ::poll(&p, 1, remaining_ms(deadline));
    if (r < 0) {
      if (errno == EINTR) continue;
      set_errno_error("poll");
      return {Status::kError, 0};
    }
    if (r == 0) return {Status::kTimeout, 0};
    if (p.revents & POLLNVAL) {
      error_ = "invalid file descriptor";
      return {Status::kError, 0};
    }
    // POLLHUP may come with POLLIN while unread data remains: read it first.
    const ssize_t got = ::read(fd_, buf, n);
    if (got > 0) return {Status::kOk, static_cast<std::size_t>(got)};
    if (got == 0) {
      error_ = path_ + ": hang-up (end of file)";
      return {Status::kClosed, 0};
    }
    if (errno == EINTR) continue;
    if (errno == EAGAIN || errno == EWOULDBLOCK) {
      if (p.revents & (POLLHUP | POLLERR)) {
        error_ = path_ + ": hang-up";
        return {Status::kClosed, 0};
      }
      if (remaining_ms(deadline) == 0) return {Status::kTimeout, 0};
      continue;
    }
    if (errno == EIO || errno == ENXIO || errno == ENODEV) {
      set_errno_error("device vanished");
      return {Status::kClosed, 0};
    }
    set_errno_error("read");
    return {Status::kError, 0};
  }
}

SerialPort::IoResult SerialPort::write_all(const std::uint8_t* data, std::size_t n,
                                           std::chrono::milliseconds timeout) {
  if (fd_ < 0) {
    error_ = "port not open";
    return {Status::kError, 0};
  }
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  std::size_t done = 0;
  while (done < n) {
    const ssize_t w = ::write(fd_, data + done, n - done);
    if (w > 0) {
      done += static_cast<std::size_t>(w);
      continue;
    }
    if (w < 0 && errno == EINTR) continue;
    if (w < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      struct pollfd p {fd_, POLLOUT, 0};
      const int ms = remaining_ms(deadline);
      if (ms == 0) return {Status::kTimeout, done};
      const int r = ::poll(&p, 1, ms);
      if (r < 0 && errno != EINTR) {
        set_errno_error("poll");
        return {Status::kError, done};
      }
      if (r > 0 && (p.revents & (POLLHUP | POLLERR)) && !(p.revents & POLLOUT)) {
        error_ = path_ + ": hang-up";
        return {Status::kClosed, done};
      }
      continue;
    }
    if (w < 0 && (errno == EIO || errno == ENXIO || errno == ENODEV)) {
      set_errno_error("device vanished");
      return {Status::kClosed, done};
    }
    set_errno_error("write");
    return {Status::kError, done};
  }
  return {Status::kOk, done};
}

void SerialPort::flush_input() {
  if (fd_ >= 0) tcflush(fd_, TCIFLUSH);
}

bool SerialPort::send_break() {
  if (fd_ < 0) {
    error_ = "port not open";
    return false;
  }
  tcflush(fd_, TCIOFLUSH);
  if (is_pty_) {
    if (!pty_break_in_band_) return true;
    static const std::uint8_t kBreak[3] = {0xFF, 0x00, 0x00};
    return write_all(kBreak, sizeof kBreak, std::chrono::milliseconds(200)).status == Status::kOk;
  }
  if (tcsendbreak(fd_, 0) != 0) {
    set_errno_error("tcsendbreak");
    return false;
  }
  return true;
}

}  // namespace pliant::ndi
