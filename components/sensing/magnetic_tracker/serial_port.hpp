#pragma once

#include <termios.h>
// A POSIX serial line in raw 8N1 mode, with poll()-bounded reads and writes.
//
// Works the same on a USB-serial adapter (/dev/ttyUSB0), a built-in UART and the slave side
// of a pseudo-terminal (what the hardware emulators expose). Every call returns within its
// timeout; a vanished device (USB unplug, pty master closed) is reported as kClosed rather
// than as an error code to decode.
//
// Serial break on a pseudo-terminal: Linux ptys cannot carry a break (tcsendbreak is a
// no-op there). When the line is a pty and `pty_break_in_band` is set, send_break() writes
// the bytes FF 00 00 instead, which is how POSIX delivers a received break to a reader with
// PARMRK set; the emulators interpret that sequence as a break. Real serial lines get a
// genuine break and nothing in-band.
//
// Not thread-safe: one owner per port.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <string>

namespace pliant::ndi {

class SerialPort {
 public:
  enum class Status {
    kOk,       ///< the operation completed (read: at least one byte)
    kTimeout,  ///< nothing (more) could be read/written before the timeout
    kClosed,   ///< hang-up: the device went away (EOF, EIO, POLLHUP); close and reopen
    kError,    ///< any other failure; `error()` has the text
  };
  struct IoResult {
    Status status = Status::kError;
    std::size_t bytes = 0;  ///< bytes transferred (also on kTimeout for partial writes)
  };

  SerialPort() = default;
  ~SerialPort();
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;
  SerialPort(SerialPort&& other) noexcept;
  SerialPort& operator=(SerialPort&& other) noexcept;

  /// True if `baud` has a termios speed on this platform (9600 ... 921600; 14400 has none).
  static bool baud_supported(int baud);
  /// The termios speed constant of `baud`; false for a rate this port does not support.
  static bool termios_speed(int baud, speed_t* speed);

  /// Opens `path` (a terminal device or a symlink to one) raw, 8N1, no flow control, at
  /// `baud`, takes an exclusive advisory lock (a second opener fails rather than
  /// interleaving bytes) and flushes both queues. Closes a previously open line first.
  /// On failure returns false with the reason in `error()`.
  bool open(const std::string& path, int baud);
  void close();
  bool is_open() const { return fd_ >= 0; }
  /// True if the open line is the slave side of a pseudo-terminal.
  bool is_pseudo_terminal() const { return is_pty_; }
  int baud() const { return baud_; }

  /// Waits for pending output, then switches both directions to `baud`.
  bool set_baud(int baud);

  /// Reads up to `n` bytes, waiting at most `timeout` for the first one; returns kOk with
  /// bytes > 0, kTimeout with 0 bytes, or kClosed / kError.
  IoResult read_some(std::uint8_t* buf, std::size_t n, std::chrono::milliseconds timeout);
  /// Writes all `n` bytes unless `timeout` elapses first or the line fails.
  IoResult write_all(const std::uint8_t* data, std::size_t n, std::chrono::milliseconds timeout);
  IoResult write_all(const std::string& s, std::chrono::milliseconds timeout) {
    return write_all(reinterpret_cast<const std::uint8_t*>(s.data()), s.size(), timeout);
  }

  /// Discards received but unread bytes.
  void flush_input();
  /// Sends a serial break (about 0.25 s on a real UART); see the file comment for ptys.
  bool send_break();
  /// Whether send_break() writes FF 00 00 on a pseudo-terminal (default true).
  void set_pty_break_in_band(bool on) { pty_break_in_band_ = on; }

  /// Text of the last failure (open, set_baud, kError/kClosed results).
  const std::string& error() const { return error_; }
  int fd() const { return fd_; }

 private:
  bool apply_termios(int baud);
  void set_errno_error(const char* what);

  int fd_ = -1;
  int baud_ = 0;
  bool is_pty_ = false;
  bool pty_break_in_band_ = true;
  std::string path_;
  std::string error_;
};

}  // namespace pliant::ndi
