#pragma once
// Driver for an NDI Aurora (or any Combined-API tracker) on a serial line: connection and
// initialisation, tracking polls, garbled-frame accounting and vanished-device detection.
// No DDS: the magnetic_tracker component wraps this class and publishes what poll()
// returns.
//
// Lifecycle: connect() resets and configures the device and starts tracking; poll() asks
// for one tracking reply; update() does both with reconnection backoff, for callers that
// just tick it at the poll rate. A garbled reply (bad CRC, truncated, unparsable) is
// counted and dropped and the next poll starts clean; a vanished device (hang-up, I/O
// error, a streak of unanswered polls, an unsolicited RESET) closes the line and reports
// PollStatus::kDeviceLost so that the caller (or update()) reconnects.
//
// Units: positions in mm and quaternions (w, x, y, z) exactly as the device reports them,
// in the field generator frame; the caller converts to SI. Not thread-safe.

#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "sensing/magnetic_tracker/ndi_protocol.hpp"
#include "sensing/magnetic_tracker/serial_port.hpp"

namespace pliant::ndi {

struct NdiDriverOptions {
  std::string device_path;  ///< e.g. /dev/ttyUSB0, or the emulator's symlink
  /// Operating baud rate. The device always starts at 9600; any other rate is switched to
  /// with COMM after INIT. One of 9600, 19200, 38400, 57600, 115200, 230400, 921600.
  int baud = 115200;
  double poll_rate_hz = 40.0;  ///< intended poll() rate (the Aurora updates at ~40 Hz)

  std::chrono::milliseconds reply_timeout{250};   ///< TX/BX reply
  std::chrono::milliseconds setup_timeout{5000};  ///< setup commands (PINIT reads the SROM)
  std::chrono::milliseconds init_timeout{10000};  ///< INIT (the system self-initialises)
  std::chrono::milliseconds reset_timeout{5000};  ///< RESET reply after a serial break
  /// Pause after RESET and after COMM before the next command, as the device needs.
  std::chrono::milliseconds settle_delay{100};
  int setup_retries = 2;             ///< re-sends of a setup command after timeout/garble
  int max_consecutive_timeouts = 5;  ///< unanswered polls in a row => device lost

  std::chrono::milliseconds reconnect_backoff_initial{250};
  std::chrono::milliseconds reconnect_backoff_max{5000};

  bool reset_on_connect = true;  ///< serial break before INIT (returns the device to 9600)
  /// On a pseudo-terminal, send the break in-band as FF 00 00 (see serial_port.hpp). Turn
  /// off when the pty is a bridge (socat, ser2net) to a real device.
  bool pty_break_in_band = true;
  /// Port handles to initialise and enable (e.g. {0x0A}). Empty: take every handle the
  /// device reports through PHSR (after the PHRQ requests below).
  std::vector<int> tool_handles;
  /// Physical wired ports (1..99) to request handles for with PHRQ before the PHSR scan,
  /// for tools the device does not assign automatically. Usually empty.
  std::vector<int> request_ports;
  char tracking_priority = 'D';  ///< PENA priority: S static, D dynamic, B button box
  bool binary = false;           ///< BX instead of TX
  bool crc_commands = true;      ///< "TX:0001<CRC>" (true) or "TX 0001" (false)
  /// Reply option 0x0800: out-of-volume transforms are reported (flagged) instead of
  /// MISSING.
  bool report_out_of_volume = false;

  bool IsValid(std::string* why = nullptr) const;
};

enum class PollStatus {
  kOk,            ///< data holds a decoded tracking reply
  kNotConnected,  ///< no line open (update(): waiting for the next reconnect attempt)
  kTimeout,       ///< no reply within reply_timeout (counted; streak => kDeviceLost)
  kGarbled,       ///< reply dropped: bad CRC, truncated, malformed or unparsable
  kDeviceError,   ///< the device answered ERRORxx (device_error)
  kDeviceLost,    ///< line closed; reconnect needed
};
const char* poll_status_name(PollStatus s);

struct PollResult {
  PollStatus status = PollStatus::kNotConnected;
  TrackingData data;     ///< kOk only
  int device_error = 0;  ///< kDeviceError only
  std::string message;   ///< why, for anything but kOk
};

/// Monotonic counters since construction.
struct NdiDriverCounters {
  std::uint64_t polls = 0;          ///< poll() calls that sent a request
  std::uint64_t frames_ok = 0;      ///< tracking replies decoded
  std::uint64_t timeouts = 0;       ///< polls without any reply byte
  /// Replies dropped, during polls and set-up alike (sum of the next four).
  std::uint64_t garbled = 0;
  std::uint64_t bad_crc = 0;        ///< ... CRC mismatch
  std::uint64_t truncated = 0;      ///< ... reply started but never finished
  std::uint64_t malformed = 0;      ///< ... framing impossible (length, overflow, no CRC)
  std::uint64_t unparsable = 0;     ///< ... CRC fine but content not a tracking reply
  std::uint64_t device_errors = 0;  ///< ERRORxx replies to polls
  std::uint64_t stale_bytes = 0;    ///< bytes found waiting before a request (late replies)
  std::uint64_t device_lost = 0;    ///< connections lost
  std::uint64_t connects = 0;       ///< successful connect() calls
  std::uint64_t connect_failures = 0;
};

class NdiDriver {
 public:
  using Logger = std::function<void(std::string_view)>;

  /// Throws std::invalid_argument if !options.IsValid().
  explicit NdiDriver(NdiDriverOptions options, Logger logger = {});
  ~NdiDriver();  ///< disconnects gracefully (TSTOP, COMM back to 9600)
  NdiDriver(const NdiDriver&) = delete;
  NdiDriver& operator=(const NdiDriver&) = delete;

  /// Opens the line and brings the device to tracking: break/RESET, INIT, COMM, VER,
  /// handle set-up (PHRQ, PHSR/PHF, PINIT, PENA), TSTART. Returns false with last_error()
  /// if any step fails; the line is then closed. A current connection is dropped first
  /// without TSTOP (the reset makes that unnecessary). Blocks for the set-up exchanges:
  /// about 0.2 s with a responsive device, up to the sum of the timeouts without one.
  bool connect();
  /// Leaves tracking and restores 9600 baud if `graceful` and connected (so the next
  /// session needs no reset), then closes the line.
  void disconnect(bool graceful = true);
  bool connected() const { return connected_; }

  /// One TX (or BX) exchange. Never blocks longer than about reply_timeout.
  PollResult poll();

  /// Connect-if-due, then poll. While disconnected, a connection attempt is made when
  /// `now` reaches the next attempt time; failed attempts back off exponentially from
  /// reconnect_backoff_initial to reconnect_backoff_max. A lost device is retried after
  /// reconnect_backoff_initial.
  PollResult update(std::chrono::steady_clock::time_point now);

  /// Handles being tracked (valid once connected).
  const std::vector<int>& handles() const { return handles_; }
  /// The device's "VER 4" reply (firmware identification), if it gave one.
  const std::string& firmware_version() const { return firmware_; }
  const NdiDriverCounters& counters() const { return counters_; }
  const std::string& last_error() const { return last_error_; }
  const NdiDriverOptions& options() const { return options_; }
  std::chrono::nanoseconds poll_period() const;
  /// Current reconnection delay (grows while attempts fail).
  std::chrono::milliseconds current_backoff() const { return backoff_; }

 private:
  enum class Wait { kReply, kTimeout, kGarbled, kClosed };
  struct Exchange {
    Wait wait = Wait::kTimeout;
    Reply reply;
    std::string message;
  };

  Exchange send(std::string_view name, std::string_view params, std::chrono::milliseconds timeout);
  Exchange wait_reply(std::chrono::milliseconds timeout);
  /// Sends a setup command with retries; true on OKAY (or WARNING, logged), else sets
  /// last_error_. Fills *reply with the accepted reply when not null.
  bool command(std::string_view name, std::string_view params, std::chrono::milliseconds timeout,
               Reply* reply = nullptr, bool accept_text = false);
  bool initialise_device();
  bool setup_handles();
  bool phsr(int option, std::vector<PortHandleInfo>* out);
  void count_drop(DropReason why);
  void lose_device(const std::string& why);
  void log(const std::string& msg) const;
  bool fail(const std::string& msg);

  NdiDriverOptions options_;
  Logger logger_;
  SerialPort port_;
  ReplyFramer framer_;
  bool connected_ = false;
  std::vector<int> handles_;
  std::string firmware_;
  NdiDriverCounters counters_;
  std::string last_error_;
  int consecutive_timeouts_ = 0;
  std::chrono::milliseconds backoff_;
  std::chrono::steady_clock::time_point next_attempt_{};
};

}  // namespace pliant::ndi
