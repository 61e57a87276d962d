#include "sensing/magnetic_tracker/ndi_driver.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <set>
#include <stdexcept>
#include <thread>

namespace pliant::ndi {

namespace {

constexpr int kPowerOnBaud = 9600;  // the Combined API's rate after power-up and reset

std::string hex4(unsigned v) {
  char b[8];
  std::snprintf(b, sizeof b, "%04X", v & 0xFFFF);
  return b;
}

std::string hex2(unsigned v) {
  char b[4];
  std::snprintf(b, sizeof b, "%02X", v & 0xFF);
  return b;
}

// Reply text made safe for a log line (the device's LFs and any garbage).
std::string printable(std::string_view s, std::size_t max = 80) {
  std::string out;
  for (char c : s.substr(0, max)) {
    if (c == '\n') out += "\\n";
    else if (c >= 0x20 && c <= 0x7E) out.push_back(c);
    else out += '?';
  }
  if (s.size() > max) out += "...";
  return out;
}

std::string describe_error(int code) {
  return "ERROR" + hex2(static_cast<unsigned>(code)) + " (" + error_description(code) + ")";
}

}  // namespace

const char* poll_status_name(PollStatus s) {
  switch (s) {
    case PollStatus::kOk: return "ok";
    case PollStatus::kNotConnected: return "not connected";
    case PollStatus::kTimeout: return "timeout";
    case PollStatus::kGarbled: return "garbled";
    case PollStatus::kDeviceError: return "device error";
    case PollStatus::kDeviceLost: return "device lost";
  }
  return "?";
}

bool NdiDriverOptions::IsValid(std::string* why) const {
  auto bad = [why](std::string msg) {
    if (why) *why = std::move(msg);
    return false;
  };
  using std::chrono::milliseconds;
  if (device_path.empty()) return bad("device_path is empty");
  if (!SerialPort::baud_supported(baud) || !comm_baud_code(baud))
    return bad("baud " + std::to_string(baud) +
               " unsupported (9600, 19200, 38400, 57600, 115200, 230400, 921600)");
  if (!std::isfinite(poll_rate_hz) || poll_rate_hz <= 0.0 || poll_rate_hz > 1000.0)
    return bad("poll_rate_hz must be in (0, 1000]");
  if (reply_timeout <= milliseconds(0) || setup_timeout <= milliseconds(0) ||
      init_timeout <= milliseconds(0))
    return bad("reply, setup and init timeouts must be positive");
  if (reset_timeout < milliseconds(0) || settle_delay < milliseconds(0))
    return bad("reset_timeout and settle_delay must not be negative");
  if (setup_retries < 0 || setup_retries > 10) return bad("setup_retries must be in [0, 10]");
  if (max_consecutive_timeouts < 1) return bad("max_consecutive_timeouts must be >= 1");
  if (reconnect_backoff_initial <= milliseconds(0) ||
      reconnect_backoff_max < reconnect_backoff_initial)
    return bad("need 0 < reconnect_backoff_initial <= reconnect_backoff_max");
  std::set<int> seen;
  for (int h : tool_handles) {
    if (h < 0x01 || h > 0xFF) return bad("tool handle " + std::to_string(h) + " outside 0x01..0xFF");
    if (!seen.insert(h).second) return bad("tool handle 0x" + hex2(static_cast<unsigned>(h)) + " listed twice");
  }
  for (int p : request_ports)
    if (p < 1 || p > 99) return bad("request port " + std::to_string(p) + " outside 1..99");
  if (!tool_handles.empty() && !request_ports.empty())
    return bad("tool_handles and request_ports are exclusive");
  if (tracking_priority != 'S' && tracking_priority != 'D' && tracking_priority != 'B')
    return bad("tracking_priority must be S, D or B");
  return true;
}

// ---------------------------------------------------------------------------------------

NdiDriver::NdiDriver(NdiDriverOptions options, Logger logger)
    : options_(std::move(options)), logger_(std::move(logger)) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("NdiDriverOptions: " + why);
  backoff_ = options_.reconnect_backoff_initial;
}

NdiDriver::~NdiDriver() { disconnect(true); }

std::chrono::nanoseconds NdiDriver::poll_period() const {
  return std::chrono::nanoseconds(static_cast<long long>(1e9 / options_.poll_rate_hz));
}

void NdiDriver::log(const std::string& msg) const {
  if (logger_) logger_(msg);
}

bool NdiDriver::fail(const std::string& msg) {
  last_error_ = msg;
  log(msg);
  return false;
}

void NdiDriver::count_drop(DropReason why) {
  ++counters_.garbled;
  if (why == DropReason::kBadCrc) ++counters_.bad_crc;
  else ++counters_.malformed;
}

void NdiDriver::lose_device(const std::string& why) {
  connected_ = false;
  port_.close();
  framer_.clear();
  handles_.clear();
  ++counters_.device_lost;
  last_error_ = "device lost: " + why;
  log(last_error_);
}

NdiDriver::Exchange NdiDriver::wait_reply(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    Exchange ex;
    DropReason why{};
    const auto fr = framer_.next(&ex.reply, &why);
    if (fr == ReplyFramer::Result::kReply) {
      ex.wait = Wait::kReply;
      return ex;
    }
    if (fr == ReplyFramer::Result::kDropped) {
      count_drop(why);
      ex.wait = Wait::kGarbled;
      ex.message = std::string("reply dropped: ") + drop_reason_name(why);
      return ex;
    }
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) {
      if (framer_.pending() > 0) {
        ++counters_.garbled;
        ++counters_.truncated;
        ex.wait = Wait::kGarbled;
        ex.message = "truncated reply (" + std::to_string(framer_.pending()) + " bytes, no end)";
        framer_.clear();
        return ex;
      }
      ex.wait = Wait::kTimeout;
      ex.message = "no reply within " + std::to_string(timeout.count()) + " ms";
      return ex;
    }
    std::uint8_t buf[1024];
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - now) +
                      std::chrono::milliseconds(1);
    const auto rr = port_.read_some(buf, sizeof buf, left);
    if (rr.status == SerialPort::Status::kOk) {
      framer_.push(buf, rr.bytes);
    } else if (rr.status != SerialPort::Status::kTimeout) {
      ex.wait = Wait::kClosed;
      ex.message = port_.error();
      return ex;
    }
  }
}

NdiDriver::Exchange NdiDriver::send(std::string_view name, std::string_view params,
                                    std::chrono::milliseconds timeout) {
  // Whatever is still waiting belongs to an earlier, failed exchange (a late or truncated
  // reply); it must not be mistaken for the answer to this command.
  std::size_t stale = framer_.clear();
  for (int i = 0; i < 64; ++i) {
    std::uint8_t buf[512];
    const auto rr = port_.read_some(buf, sizeof buf, std::chrono::milliseconds(0));
    if (rr.status == SerialPort::Status::kOk) {
      stale += rr.bytes;
      continue;
    }
    if (rr.status != SerialPort::Status::kTimeout) {
      Exchange ex;
      ex.wait = Wait::kClosed;
      ex.message = port_.error();
      return ex;
    }
    break;
  }
  port_.flush_input();  // whatever a flood left beyond the counted bytes
  counters_.stale_bytes += stale;

  const std::string bytes =
      format_command(name, params, options_.crc_commands ? CommandForm::kCrc : CommandForm::kPlain);
  const auto w = port_.write_all(bytes, timeout);
  if (w.status != SerialPort::Status::kOk) {
    Exchange ex;
    // A line that cannot take a few bytes within the reply timeout is as good as gone.
    ex.wait = w.status == SerialPort::Status::kTimeout ? Wait::kTimeout : Wait::kClosed;
    ex.message = w.status == SerialPort::Status::kTimeout ? "write timed out" : port_.error();
    return ex;
  }
  return wait_reply(timeout);
}

bool NdiDriver::command(std::string_view name, std::string_view params,
                        std::chrono::milliseconds timeout, Reply* out, bool accept_text) {
  const std::string what = std::string(name) + (params.empty() ? "" : " ") + std::string(params);
  for (int attempt = 0;; ++attempt) {
    Exchange ex = send(name, params, timeout);
    if (ex.wait == Wait::kReply) {
      const Reply& r = ex.reply;
      switch (r.kind) {
        case ReplyKind::kOkay: break;
        case ReplyKind::kWarning:
          log(what + ": WARNING" + hex2(static_cast<unsigned>(r.code)));
          break;
        case ReplyKind::kText:
          if (!accept_text) return fail(what + ": unexpected reply '" + printable(r.text) + "'");
          break;
        case ReplyKind::kError: return fail(what + ": " + describe_error(r.code));
        case ReplyKind::kReset: return fail(what + ": device reset unexpectedly");
        case ReplyKind::kBinary: return fail(what + ": unexpected binary reply");
      }
      if (out) *out = r;
      return true;
    }
    if (ex.wait == Wait::kClosed) return fail(what + ": " + ex.message);
    if (attempt >= options_.setup_retries)
      return fail(what + ": " + ex.message + " (" + std::to_string(attempt + 1) + " attempts)");
    log(what + ": " + ex.message + ", retrying");
  }
}

bool NdiDriver::phsr(int option, std::vector<PortHandleInfo>* out) {
  Reply r;
  if (!command("PHSR", hex2(static_cast<unsigned>(option)), options_.setup_timeout, &r, true)) return false;
  std::string why;
  if (!decode_phsr(r.text, out, &why)) return fail("PHSR " + hex2(static_cast<unsigned>(option)) + ": " + why);
  return true;
}

bool NdiDriver::initialise_device() {
  bool reset_seen = false;
  if (options_.reset_on_connect) {
    framer_.clear();
    port_.flush_input();
    if (!port_.send_break()) log("serial break failed: " + port_.error());
    Exchange ex = wait_reply(options_.reset_timeout);
    if (ex.wait == Wait::kClosed) return fail("line closed during reset: " + ex.message);
    if (ex.wait == Wait::kReply && ex.reply.kind == ReplyKind::kReset) {
      reset_seen = true;
    } else {
      log("no RESET reply to the serial break (" +
          (ex.wait == Wait::kReply ? "'" + printable(ex.reply.text) + "'" : ex.message) +
          "); trying INIT anyway");
    }
    std::this_thread::sleep_for(options_.settle_delay);
  }

  auto init = [this] { return send("INIT", "", options_.init_timeout); };
  Exchange ex = init();
  if (ex.wait == Wait::kTimeout && !reset_seen && options_.baud != kPowerOnBaud) {
    // No reset happened, so the device may still run at the rate a previous session set.
    log("no reply to INIT at 9600; trying " + std::to_string(options_.baud));
    if (!port_.set_baud(options_.baud)) return fail("set baud: " + port_.error());
    ex = init();
  }
  for (int attempt = 0; attempt < options_.setup_retries && ex.wait == Wait::kGarbled; ++attempt)
    ex = init();
  if (ex.wait == Wait::kReply && ex.reply.kind == ReplyKind::kError &&
      ex.reply.code == error::kInvalidMode) {
    log("device was still tracking; TSTOP before INIT");
    send("TSTOP", "", options_.setup_timeout);
    ex = init();
  }
  if (ex.wait != Wait::kReply) return fail("INIT: " + ex.message);
  if (ex.reply.kind == ReplyKind::kError) return fail("INIT: " + describe_error(ex.reply.code));
  if (ex.reply.kind != ReplyKind::kOkay) return fail("INIT: unexpected reply '" + printable(ex.reply.text) + "'");
  std::this_thread::sleep_for(options_.settle_delay);

  if (port_.baud() != options_.baud) {
    const std::string params = comm_params_8n1(options_.baud);
    Exchange comm = send("COMM", params, options_.setup_timeout);
    if (comm.wait == Wait::kClosed) return fail("COMM: " + comm.message);
    if (comm.wait == Wait::kReply && comm.reply.kind == ReplyKind::kError)
      return fail("COMM " + params + ": " + describe_error(comm.reply.code));
    // No retry: if only the OKAY was lost, the device has already switched. VER below
    // tells whether both sides now agree.
    if (comm.wait != Wait::kReply || comm.reply.kind != ReplyKind::kOkay)
      log("COMM " + params + ": " + (comm.wait == Wait::kReply ? printable(comm.reply.text) : comm.message) +
          "; switching anyway");
    std::this_thread::sleep_for(options_.settle_delay);
    if (!port_.set_baud(options_.baud)) return fail("set baud: " + port_.error());
  }

  Reply ver;
  if (!command("VER", "4", options_.setup_timeout, &ver, true)) return false;
  firmware_ = ver.text;
  log("connected to " + options_.device_path + " at " + std::to_string(port_.baud()) + " baud: " +
      printable(firmware_, 160));
  return true;
}

bool NdiDriver::setup_handles() {
  const std::string prio(1, options_.tracking_priority);
  const auto timeout = options_.setup_timeout;
  handles_.clear();
  if (!options_.tool_handles.empty()) {
    for (int h : options_.tool_handles) {
      if (!command("PINIT", hex2(static_cast<unsigned>(h)), timeout)) return false;
      if (!command("PENA", hex2(static_cast<unsigned>(h)) + prio, timeout)) return false;
    }
    handles_ = options_.tool_handles;
    return true;
  }

  for (int port : options_.request_ports) {
    // Any device number, any system type, wired tool, this port, any channel.
    char params[16];
    std::snprintf(params, sizeof params, "*********0%02d**", port);
    Reply r;
    if (!command("PHRQ", params, timeout, &r, true)) return false;
    if (r.text.size() != 2 || !std::isxdigit(static_cast<unsigned char>(r.text[0])) ||
        !std::isxdigit(static_cast<unsigned char>(r.text[1])))
      return fail("PHRQ: bad reply '" + printable(r.text) + "'");
    log("PHRQ port " + std::to_string(port) + " -> handle " + r.text);
  }

  std::vector<PortHandleInfo> list;
  if (!phsr(phsr::kToBeFreed, &list)) return false;
  for (const auto& h : list)
    if (!command("PHF", hex2(static_cast<unsigned>(h.handle)), timeout)) return false;

  // Initialising a handle can make the device assign more (e.g. a splitter with two 5-DOF
  // sensors), hence the repeated scans.
  for (int round = 0; round < 4; ++round) {
    if (!phsr(phsr::kNotInitialized, &list)) return false;
    if (list.empty()) break;
    for (const auto& h : list)
      if (!command("PINIT", hex2(static_cast<unsigned>(h.handle)), timeout)) return false;
  }
  for (int round = 0; round < 4; ++round) {
    if (!phsr(phsr::kNotEnabled, &list)) return false;
    if (list.empty()) break;
    for (const auto& h : list)
      if (!command("PENA", hex2(static_cast<unsigned>(h.handle)) + prio, timeout)) return false;
  }
  if (!phsr(phsr::kEnabled, &list)) return false;
  for (const auto& h : list) handles_.push_back(h.handle);
  if (handles_.empty()) return fail("no tool found: the device reports no port handle to track");
  return true;
}

bool NdiDriver::connect() {
  disconnect(false);
  consecutive_timeouts_ = 0;
  firmware_.clear();
  port_.set_pty_break_in_band(options_.pty_break_in_band);
  if (!port_.open(options_.device_path, kPowerOnBaud)) {
    ++counters_.connect_failures;
    return fail("open: " + port_.error());
  }
  framer_.clear();
  if (!initialise_device() || !setup_handles() ||
      !command("TSTART", "", options_.setup_timeout)) {
    port_.close();
    framer_.clear();
    handles_.clear();
    ++counters_.connect_failures;
    return false;
  }
  connected_ = true;
  ++counters_.connects;
  std::string list;
  for (int h : handles_) list += (list.empty() ? "" : " ") + hex2(static_cast<unsigned>(h));
  log("tracking handles " + list);
  return true;
}

void NdiDriver::disconnect(bool graceful) {
  if (connected_ && graceful && port_.is_open()) {
    const auto t = std::min(options_.setup_timeout, std::chrono::milliseconds(1000));
    Exchange ex = send("TSTOP", "", t);
    // Back to the power-on rate so that the next session can talk without a reset. Only
    // if the device still answers: a hung one would make this wait twice.
    if (ex.wait == Wait::kReply && port_.baud() != kPowerOnBaud) {
      ex = send("COMM", comm_params_8n1(kPowerOnBaud), t);
      if (ex.wait == Wait::kReply && ex.reply.kind == ReplyKind::kOkay)
        std::this_thread::sleep_for(options_.settle_delay);
    }
  }
  connected_ = false;
  port_.close();
  framer_.clear();
}

PollResult NdiDriver::poll() {
  PollResult res;
  if (!connected_) {
    res.status = PollStatus::kNotConnected;
    res.message = last_error_.empty() ? "not connected" : last_error_;
    return res;
  }
  ++counters_.polls;
  std::uint16_t option = reply_option::kTransforms;
  if (options_.report_out_of_volume) option |= reply_option::kNotNormallyReported;
  Exchange ex = send(options_.binary ? "BX" : "TX", hex4(option), options_.reply_timeout);

  switch (ex.wait) {
    case Wait::kClosed:
      lose_device(ex.message);
      res.status = PollStatus::kDeviceLost;
      res.message = last_error_;
      return res;
    case Wait::kTimeout:
      ++counters_.timeouts;
      if (++consecutive_timeouts_ >= options_.max_consecutive_timeouts) {
        lose_device(std::to_string(consecutive_timeouts_) + " polls in a row without reply");
        res.status = PollStatus::kDeviceLost;
        res.message = last_error_;
        return res;
      }
      res.status = PollStatus::kTimeout;
      res.message = ex.message;
      return res;
    case Wait::kGarbled:
      consecutive_timeouts_ = 0;
      res.status = PollStatus::kGarbled;
      res.message = ex.message;
      return res;
    case Wait::kReply: break;
  }
  consecutive_timeouts_ = 0;
  const Reply& r = ex.reply;
  if (r.kind == ReplyKind::kError) {
    ++counters_.device_errors;
    res.status = PollStatus::kDeviceError;
    res.device_error = r.code;
    res.message = describe_error(r.code);
    return res;
  }
  if (r.kind == ReplyKind::kReset) {
    // The device lost its configuration (power glitch, someone sent a break).
    lose_device("device reset itself (RESET received while tracking)");
    res.status = PollStatus::kDeviceLost;
    res.message = last_error_;
    return res;
  }
  std::string why;
  bool ok = false;
  if (options_.binary) {
    ok = r.kind == ReplyKind::kBinary && decode_bx(r.body, &res.data, &why);
    if (r.kind != ReplyKind::kBinary) why = "text reply '" + printable(r.text) + "' to BX";
  } else {
    ok = r.kind == ReplyKind::kText && decode_tx(r.text, &res.data, &why);
    if (r.kind != ReplyKind::kText) why = "unexpected reply kind to TX";
  }
  if (!ok) {
    ++counters_.garbled;
    ++counters_.unparsable;
    res.data = {};
    res.status = PollStatus::kGarbled;
    res.message = "unparsable tracking reply: " + why;
    return res;
  }
  ++counters_.frames_ok;
  res.status = PollStatus::kOk;
  return res;
}

PollResult NdiDriver::update(std::chrono::steady_clock::time_point now) {
  if (!connected_) {
    if (now < next_attempt_) {
      PollResult r;
      r.status = PollStatus::kNotConnected;
      r.message = "waiting to reconnect (" + last_error_ + ")";
      return r;
    }
    if (!connect()) {
      next_attempt_ = now + backoff_;
      backoff_ = std::min(backoff_ * 2, options_.reconnect_backoff_max);
      PollResult r;
      r.status = PollStatus::kNotConnected;
      r.message = "connect failed: " + last_error_;
      return r;
    }
    backoff_ = options_.reconnect_backoff_initial;
  }
  PollResult r = poll();
  if (r.status == PollStatus::kDeviceLost) {
    backoff_ = options_.reconnect_backoff_initial;
    next_attempt_ = now + backoff_;
  }
  return r;
}

}  // namespace pliant::ndi
