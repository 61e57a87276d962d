#include "hwsim/needle_bench/aurora_emulator.hpp"
#include "sensing/magnetic_tracker/serial_port.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cmath>
#include <limits>
#include <condition_variable>
#include <cstring>
#include <mutex>
#include <random>
#include <stdexcept>
#include <thread>
#include <vector>

#include "sensing/magnetic_tracker/ndi_protocol.hpp"

namespace pliant::hwsim {

namespace ndi = pliant::ndi;

namespace {

constexpr int kPowerOnBaud = 9600;
constexpr int kFirstHandle = 0x0A;  // the Aurora numbers handles from 0A


std::string errno_text(const std::string& what) { return what + ": " + std::strerror(errno); }

bool parse_hex_exact(const std::string& s, std::size_t pos, std::size_t len, int* out) {
  if (s.size() < pos + len) return false;
  int v = 0;
  for (std::size_t i = pos; i < pos + len; ++i) {
    const char c = s[i];
    int d;
    if (c >= '0' && c <= '9') d = c - '0';
    else if (c >= 'A' && c <= 'F') d = c - 'A' + 10;
    else if (c >= 'a' && c <= 'f') d = c - 'a' + 10;
    else return false;
    v = v * 16 + d;
  }
  *out = v;
  return true;
}

}  // namespace

bool AuroraEmulatorOptions::IsValid(std::string* why) const {
  auto bad = [why](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (num_tools < 1 || num_tools > 32) return bad("num_tools must be in [1, 32]");
  if (!std::isfinite(frame_rate_hz) || frame_rate_hz <= 0.0 || frame_rate_hz > 1000.0)
    return bad("frame_rate_hz must be in (0, 1000]");
  if (!std::isfinite(position_noise_mm) || position_noise_mm < 0.0)
    return bad("position_noise_mm must be finite and >= 0");
  if (!std::isfinite(orientation_noise_deg) || orientation_noise_deg < 0.0 || orientation_noise_deg > 90.0)
    return bad("orientation_noise_deg must be in [0, 90]");
  if (!std::isfinite(noise_correlation_s) || noise_correlation_s < 0.0 || noise_correlation_s > 60.0)
    return bad("noise_correlation_s must be in [0, 60] s");
  if (!std::isfinite(distortion_mm) || distortion_mm < 0.0 || distortion_mm > 50.0)
    return bad("distortion_mm must be in [0, 50]");
  if (!std::isfinite(distortion_wavelength_mm) || distortion_wavelength_mm < 10.0)
    return bad("distortion_wavelength_mm must be >= 10");
  if (!std::isfinite(latency_s) || latency_s < 0.0 || latency_s > 1.0) return bad("latency_s must be in [0, 1] s");
  if (!std::isfinite(rms_error) || rms_error < 0.0 || rms_error > 9.9999)
    return bad("rms_error must be in [0, 9.9999] (the TX field range)");
  if (!volume.min_mm.allFinite() || !volume.max_mm.allFinite() ||
      !(volume.min_mm.array() < volume.max_mm.array()).all())
    return bad("field volume needs finite min_mm < max_mm on every axis");
  for (char c : version_text)
    if (c != '\n' && (c < 0x20 || c > 0x7E)) return bad("version_text must be printable ASCII and LF");
  return true;
}

struct AuroraEmulator::Impl {
  struct Tool {
    int port = 0;  // physical port, 1-based
    int handle = 0;
    bool initialized = false;
    bool enabled = false;
    // Measurement of the current frame, so that repeated polls within a frame agree.
    std::int64_t cached_frame = -1;
    bool pose_ok = false;  // the provider gave a usable pose
    bool in_volume = false;
    ndi::Quaternion rotation;
    double position_mm[3] = {0, 0, 0};
  };

  AuroraEmulatorOptions opt;
  PoseProvider poses;
  TimeSource clock;
  TimeRuns clock_runs;  // empty: the clock always runs

  int master = -1;
  int held_slave = -1;  // keeps the slave side alive between client sessions
  int wake[2] = {-1, -1};
  std::string slave_path;
  std::string device_path;
  bool own_symlink = false;

  std::thread thread;
  std::atomic<bool> running{true};
  std::atomic<bool> open{false};
  std::atomic<bool> tracking{false};
  std::atomic<int> baud{kPowerOnBaud};

  // Device state: emulator thread only.
  bool initialized = false;
  std::int64_t frame_offset = 0;
  std::vector<Tool> tools;
  std::string line;
  bool line_overflow = false;
  int break_state = 0;  // bytes of FF 00 00 seen so far
  std::vector<CoilMeasurementModel> models;  // one per tool

  // Shared with the public methods.
  mutable std::mutex mu;
  std::condition_variable cv;
  int garble = 0;
  int truncate = 0;
  std::chrono::steady_clock::time_point stall_until{};
  bool close_requested = false;
  Stats stats;

  void create_pty();
  void create_symlink();
  void remove_symlink();
  void close_fds();
  void wakeup();
  void run();
  void handle_bytes(const std::uint8_t* data, std::size_t n);
  void feed(std::uint8_t b, bool accept);
  void handle_line();
  void dispatch(const ndi::Command& c);
  void reset_device();
  void reply_text(const std::string& text, bool tracking_reply = false);
  void reply_error(int code);
  void reply_bytes(std::vector<std::uint8_t> bytes, bool tracking_reply);
  bool host_baud_matches() const;
  Tool* find_handle(int handle);
  void assign_handles();
  ndi::TrackingData tracking_data(std::uint16_t option);
  void measure(Tool& tool, int index, std::int64_t frame);
};

// ---------------------------------------------------------------------------------------

void AuroraEmulator::Impl::create_pty() {
  master = posix_openpt(O_RDWR | O_NOCTTY);
  if (master < 0) throw std::runtime_error(errno_text("posix_openpt"));
  if (grantpt(master) != 0 || unlockpt(master) != 0) {
    const std::string e = errno_text("grantpt/unlockpt");
    ::close(master);
    master = -1;
    throw std::runtime_error(e);
  }
  char name[128];
  if (ptsname_r(master, name, sizeof name) != 0) {
    const std::string e = errno_text("ptsname_r");
    ::close(master);
    master = -1;
    throw std::runtime_error(e);
  }
  slave_path = name;
  fcntl(master, F_SETFL, fcntl(master, F_GETFL) | O_NONBLOCK);
  fcntl(master, F_SETFD, FD_CLOEXEC);
  held_slave = ::open(name, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (held_slave < 0) {
    const std::string e = errno_text("open " + slave_path);
    ::close(master);
    master = -1;
    throw std::runtime_error(e);
  }
  // Raw from the start: with the default cooked mode the line discipline would echo and
  // translate bytes before any client had configured the line.
  struct termios t;
  if (tcgetattr(held_slave, &t) == 0) {
    cfmakeraw(&t);
    t.c_cflag |= CLOCAL | CREAD;
    cfsetispeed(&t, B9600);
    cfsetospeed(&t, B9600);
    tcsetattr(held_slave, TCSANOW, &t);
  }
  if (pipe2(wake, O_CLOEXEC | O_NONBLOCK) != 0) {
    const std::string e = errno_text("pipe2");
    close_fds();
    throw std::runtime_error(e);
  }
  open = true;
}

void AuroraEmulator::Impl::create_symlink() {
  device_path = slave_path;
  if (opt.symlink_path.empty()) return;
  struct stat st;
  if (lstat(opt.symlink_path.c_str(), &st) == 0 && !S_ISLNK(st.st_mode))
    throw std::runtime_error(opt.symlink_path + " exists and is not a symlink; refusing to replace it");
  static std::atomic<int> counter{0};
  const std::string tmp = opt.symlink_path + ".tmp." + std::to_string(getpid()) + "." +
                          std::to_string(counter.fetch_add(1));
  ::unlink(tmp.c_str());
  if (::symlink(slave_path.c_str(), tmp.c_str()) != 0)
    throw std::runtime_error(errno_text("symlink " + tmp));
  // rename() replaces atomically: a client never sees the path missing or half-made.
  if (::rename(tmp.c_str(), opt.symlink_path.c_str()) != 0) {
    const std::string e = errno_text("rename " + tmp + " -> " + opt.symlink_path);
    ::unlink(tmp.c_str());
    throw std::runtime_error(e);
  }
  device_path = opt.symlink_path;
  own_symlink = true;
}

void AuroraEmulator::Impl::remove_symlink() {
  if (!own_symlink) return;
  own_symlink = false;
  char target[PATH_MAX];
  const ssize_t n = ::readlink(opt.symlink_path.c_str(), target, sizeof target - 1);
  if (n < 0) return;
  target[n] = '\0';
  // Another emulator may have taken the path over since; leave its link alone.
  if (slave_path == target) ::unlink(opt.symlink_path.c_str());
}

void AuroraEmulator::Impl::close_fds() {
  remove_symlink();
  if (master >= 0) ::close(master);
  if (held_slave >= 0) ::close(held_slave);
  master = held_slave = -1;
  open = false;
}

void AuroraEmulator::Impl::wakeup() {
  if (wake[1] >= 0) {
    const char c = 1;
    [[maybe_unused]] const ssize_t r = ::write(wake[1], &c, 1);
  }
}

void AuroraEmulator::Impl::run() {
  while (running) {
    struct pollfd fds[2] = {{master, POLLIN, 0}, {wake[0], POLLIN, 0}};
    const int r = ::poll(fds, 2, 100);
    if (r < 0 && errno != EINTR) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      continue;
    }
    if (fds[1].revents & POLLIN) {
      char buf[64];
      while (::read(wake[0], buf, sizeof buf) > 0) {
      }
    }
    {
      std::lock_guard<std::mutex> lock(mu);
      if (close_requested && master >= 0) {
        close_fds();
        cv.notify_all();
      }
    }
    if (!running || master < 0) continue;  // poll() ignores the negative fd from now on
    if (fds[0].revents & POLLIN) {
      std::uint8_t buf[4096];
      const ssize_t n = ::read(master, buf, sizeof buf);
      if (n > 0) handle_bytes(buf, static_cast<std::size_t>(n));
    } else if (fds[0].revents & (POLLHUP | POLLERR)) {
      // No slave open: cannot happen while held_slave is open, but never spin on it.
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
}

bool AuroraEmulator::Impl::host_baud_matches() const {
  if (!opt.enforce_host_baud) return true;
  struct termios t;
  if (held_slave < 0 || tcgetattr(held_slave, &t) != 0) return true;
  speed_t want;
  if (!pliant::ndi::SerialPort::termios_speed(baud.load(), &want)) return false;
  return cfgetospeed(&t) == want;
}

void AuroraEmulator::Impl::handle_bytes(const std::uint8_t* data, std::size_t n) {
  bool stalled;
  {
    std::lock_guard<std::mutex> lock(mu);
    stalled = std::chrono::steady_clock::now() < stall_until;
  }
  // The host's line speed is sampled per chunk: a client changes it between commands.
  const bool accept = !stalled && host_baud_matches();
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t b = data[i];
    if (break_state == 0 && b == 0xFF) {
      break_state = 1;
      continue;
    }
    if (break_state == 1) {
      if (b == 0x00) {
        break_state = 2;
        continue;
      }
      break_state = 0;
      feed(0xFF, accept);
    } else if (break_state == 2) {
      break_state = 0;
      if (b == 0x00) {
        // A break resets the device whatever the baud rate; a hung device stays hung.
        if (!stalled) reset_device();
        continue;
      }
      feed(0xFF, accept);
      feed(0x00, accept);
    }
    feed(b, accept);
  }
}

void AuroraEmulator::Impl::feed(std::uint8_t b, bool accept) {
  if (!accept) {
    std::lock_guard<std::mutex> lock(mu);
    ++stats.ignored_bytes;
    return;
  }
  if (b == '\r') {
    handle_line();
    line.clear();
    line_overflow = false;
    return;
  }
  if (line.size() <= ndi::kMaxCommandLength) line.push_back(static_cast<char>(b));
  else line_overflow = true;
}

void AuroraEmulator::Impl::handle_line() {
  {
    std::lock_guard<std::mutex> lock(mu);
    ++stats.commands;
  }
  if (line_overflow) {
    reply_error(ndi::error::kCommandTooLong);
    return;
  }
  const ndi::CommandParse p = ndi::parse_command(line);
  if (!p.command) {
    reply_error(p.error);
    return;
  }
  dispatch(*p.command);
}

void AuroraEmulator::Impl::reset_device() {
  tracking = false;
  initialized = false;
  baud = kPowerOnBaud;
  frame_offset = 0;
  line.clear();
  line_overflow = false;
  for (auto& t : tools) {
    t.handle = 0;
    t.initialized = t.enabled = false;
    t.cached_frame = -1;
  }
  {
    std::lock_guard<std::mutex> lock(mu);
    ++stats.breaks;
  }
  reply_text("RESET");
}

AuroraEmulator::Impl::Tool* AuroraEmulator::Impl::find_handle(int handle) {
  for (auto& t : tools)
    if (t.handle != 0 && t.handle == handle) return &t;
  return nullptr;
}

void AuroraEmulator::Impl::assign_handles() {
  int next = kFirstHandle;
  for (auto& t : tools) {
    t.initialized = t.enabled = false;
    t.cached_frame = -1;
    t.handle = opt.auto_assign_handles ? next++ : 0;
  }
}

void AuroraEmulator::Impl::reply_error(int code) {
  char text[16];
  std::snprintf(text, sizeof text, "ERROR%02X", code & 0xFF);
  {
    std::lock_guard<std::mutex> lock(mu);
    ++stats.error_replies;
  }
  reply_text(text);
}

void AuroraEmulator::Impl::reply_text(const std::string& text, bool tracking_reply) {
  const std::string wire = ndi::encode_text_reply(text);
  reply_bytes(std::vector<std::uint8_t>(wire.begin(), wire.end()), tracking_reply);
}

void AuroraEmulator::Impl::reply_bytes(std::vector<std::uint8_t> bytes, bool tracking_reply) {
  {
    std::lock_guard<std::mutex> lock(mu);
    if (garble > 0 && bytes.size() >= 2) {
      --garble;
      ++stats.faults_applied;
      // One flipped bit in the middle: the CRC catches it, and the frame keeps its length
      // and terminator (the flip never creates or removes a CR).
      std::size_t i = bytes.size() / 2;
      if (bytes[i] == '\r') i -= 1;
      bytes[i] ^= static_cast<std::uint8_t>((bytes[i] ^ 0x01) == '\r' ? 0x02 : 0x01);
    } else if (truncate > 0) {
      --truncate;
      ++stats.faults_applied;
      bytes.resize(bytes.size() / 2);
    }
    ++stats.replies;
    if (tracking_reply) ++stats.tracking_replies;
  }
  std::size_t done = 0;
  // A UART sends 10 bits per byte (8N1): byte i leaves at start + (i + 1) * byte_time, on the
  // emulator's clock (deployment time: a sim clock faster than real time speeds the line up
  // with everything else; its step is the pacing's granularity). The pty gets chunks of up
  // to 16 bytes, each when its last byte would have left the wire.
  // A clock that stands while the host waits for this reply (lockstep) cannot pace it.
  const bool can_pace = opt.pace_bytes && (!clock_runs || clock_runs());
  const double byte_s = can_pace ? 10.0 / static_cast<double>(baud.load()) : 0.0;
  const double start_t = byte_s > 0.0 ? clock() : 0.0;
  const auto wall_limit = std::chrono::steady_clock::now() + std::chrono::milliseconds(20) +
                          std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                              std::chrono::duration<double>(4.0 * byte_s * static_cast<double>(bytes.size())));
  const auto deadline = wall_limit + std::chrono::milliseconds(200);  // for a reader that does not read
  while (done < bytes.size() && master >= 0) {
    std::size_t chunk = bytes.size() - done;
    if (byte_s > 0.0) {
      chunk = std::min<std::size_t>(chunk, 16);
      const double due = start_t + byte_s * static_cast<double>(done + chunk);
      // A clock that stops (a paused sim, a test's frozen clock) must not hang the device:
      // past wall_limit (4x the wire time in wall time, i.e. exact down to a real-time
      // factor of 1/4) the rest goes out unpaced.
      while (clock() < due && std::chrono::steady_clock::now() < wall_limit)
        std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    const ssize_t w = ::write(master, bytes.data() + done, chunk);
    if (w > 0) {
      done += static_cast<std::size_t>(w);
      continue;
    }
    if (w < 0 && errno == EINTR) continue;
    if (w < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      // Nobody reads the slave side: a real device would overrun the host's buffer too.
      if (std::chrono::steady_clock::now() >= deadline) break;
      struct pollfd p {master, POLLOUT, 0};
      ::poll(&p, 1, 10);
      continue;
    }
    break;
  }
}

AuroraEmulatorOptions bench_tracker_options(const std::string& profile) {
  AuroraEmulatorOptions o;
  if (profile == "spec") {
    o.position_noise_mm = 1.0;
    o.orientation_noise_deg = 0.5;
  } else if (profile == "paper") {
    o.position_noise_mm = 3.0;
    o.orientation_noise_deg = 1.5;
  } else if (profile != "none") {
    throw std::invalid_argument("tracker noise profile '" + profile + "': expected spec, paper or none");
  }
  o.noise_correlation_s = 0.1;
  o.distortion_mm = 1.0;
  o.distortion_wavelength_mm = 500.0;
  o.latency_s = 0.03;
  o.pace_bytes = true;
  return o;
}

CoilMeasurementModel::CoilMeasurementModel(const AuroraEmulatorOptions& opt, std::uint64_t seed)
    : opt_(opt), rng_(seed) {
  if (opt_.noise_correlation_s > 0.0) a_ = std::exp(-1.0 / (opt_.frame_rate_hz * opt_.noise_correlation_s));
  // The room's distortion: its own generator, independent of the noise seed.
  std::mt19937_64 room(opt_.distortion_seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::uniform_real_distribution<double> phase(0.0, 2.0 * M_PI);
  for (int i = 0; i < 3; ++i) {
    Eigen::Vector3d u(n01(room), n01(room), n01(room));
    u_[i] = u.norm() > 1e-9 ? Eigen::Vector3d(u.normalized()) : Eigen::Vector3d::Unit(i);
    phase_[i] = phase(room);
  }
}

Eigen::Vector3d CoilMeasurementModel::distortion_mm(const Eigen::Vector3d& p_mm) const {
  if (opt_.distortion_mm <= 0.0) return Eigen::Vector3d::Zero();
  const double k = 2.0 * M_PI / opt_.distortion_wavelength_mm;
  Eigen::Vector3d b;
  for (int i = 0; i < 3; ++i) b[i] = std::sin(k * u_[i].dot(p_mm) + phase_[i]);
  return opt_.distortion_mm / std::sqrt(3.0) * b;
}

CoilReading CoilMeasurementModel::read(const CoilTruth& truth, std::int64_t frame) {
  std::normal_distribution<double> n01(0.0, 1.0);
  const Eigen::Vector3d np(n01(rng_), n01(rng_), n01(rng_));
  const Eigen::Vector3d nr(n01(rng_), n01(rng_), n01(rng_));
  const double sigma_rot = opt_.orientation_noise_deg * M_PI / 180.0 / std::sqrt(2.0);
  if (!started_) {
    pos_err_ = opt_.position_noise_mm * np;  // stationary start
    rot_err_ = sigma_rot * nr;
    started_ = true;
  } else {
    const std::int64_t n = std::max<std::int64_t>(1, frame - last_frame_);
    const double an = std::pow(a_, static_cast<double>(n));
    const double bn = std::sqrt(std::max(0.0, 1.0 - an * an));
    pos_err_ = an * pos_err_ + bn * opt_.position_noise_mm * np;
    rot_err_ = an * rot_err_ + bn * sigma_rot * nr;
  }
  last_frame_ = std::max(last_frame_, frame);
  CoilReading r;
  const Eigen::Quaterniond& q = truth.orientation;
  r.pose_ok = truth.position_mm.allFinite() && q.coeffs().allFinite() && q.norm() > 1e-9;
  r.in_volume = r.pose_ok && truth.in_field && opt_.volume.contains(truth.position_mm);
  if (!r.pose_ok) return r;
  const Eigen::Vector3d p = truth.position_mm + distortion_mm(truth.position_mm) + pos_err_;
  Eigen::Vector3d axis = q.normalized() * Eigen::Vector3d::UnitZ();
  // Tilt the axis by the rotation noise's component perpendicular to it; no roll (5-DOF).
  // Each perpendicular component has SD sigma_rot, so the total angle's RMS is
  // sqrt(2) sigma_rot = orientation_noise_deg.
  const Eigen::Vector3d rv = rot_err_ - rot_err_.dot(axis) * axis;
  if (rv.norm() > 0.0) axis = Eigen::AngleAxisd(rv.norm(), rv.normalized()) * axis;
  const ndi::Quaternion qa = ndi::quaternion_from_axis(axis.x(), axis.y(), axis.z());
  auto q4 = [](double x) { return std::nearbyint(x * 1e4) / 1e4; };
  r.rotation = {q4(qa.w), q4(qa.x), q4(qa.y), q4(qa.z)};
  for (int k = 0; k < 3; ++k) r.position_mm[k] = std::nearbyint(p[k] * 100.0) / 100.0;
  return r;
}

void CoilTruthHistory::push(double t_s, const CoilTruth& truth) {
  if (!samples_.empty() && t_s < samples_.back().first) samples_.clear();
  if (!samples_.empty() && t_s == samples_.back().first) {
    samples_.back().second = truth;
  } else {
    samples_.emplace_back(t_s, truth);
  }
  std::size_t drop = 0;
  while (drop + 2 < samples_.size() && samples_[drop + 1].first < t_s - span_s_) ++drop;
  if (drop > 0) samples_.erase(samples_.begin(), samples_.begin() + static_cast<std::ptrdiff_t>(drop));
}

CoilTruth CoilTruthHistory::at(double t_s) const {
  if (samples_.empty()) {
    CoilTruth t;
    t.position_mm = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    return t;
  }
  if (t_s <= samples_.front().first) return samples_.front().second;
  if (t_s >= samples_.back().first) return samples_.back().second;
  auto it = std::upper_bound(samples_.begin(), samples_.end(), t_s,
                             [](double t, const std::pair<double, CoilTruth>& s) { return t < s.first; });
  const auto& b = *it;
  const auto& a = *(it - 1);
  const double f = (t_s - a.first) / (b.first - a.first);
  CoilTruth out;
  out.position_mm = a.second.position_mm + f * (b.second.position_mm - a.second.position_mm);
  out.orientation = a.second.orientation.slerp(f, b.second.orientation);
  out.in_field = a.second.in_field && b.second.in_field;
  return out;
}

void AuroraEmulator::Impl::measure(Tool& tool, int index, std::int64_t frame) {
  const double t_frame = static_cast<double>(frame) / opt.frame_rate_hz;
  CoilTruth truth;
  bool provider_ok = true;
  try {
    truth = poses(index, std::max(0.0, t_frame - opt.latency_s));
  } catch (...) {
    provider_ok = false;  // a failing provider must not take the device thread down
  }
  if (!provider_ok) truth.position_mm = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  const CoilReading r = models[static_cast<std::size_t>(index)].read(truth, frame);
  tool.cached_frame = frame;
  tool.pose_ok = r.pose_ok;
  tool.in_volume = r.in_volume;
  if (!r.pose_ok) return;
  tool.rotation = r.rotation;
  for (int k = 0; k < 3; ++k) tool.position_mm[k] = r.position_mm[k];
}

ndi::TrackingData AuroraEmulator::Impl::tracking_data(std::uint16_t option) {
  double t = clock();
  if (!std::isfinite(t) || t < 0.0) t = 0.0;
  const std::int64_t frame = static_cast<std::int64_t>(std::floor(t * opt.frame_rate_hz + 1e-9));
  const auto frame_number = static_cast<std::uint32_t>(frame - frame_offset);
  ndi::TrackingData data;
  for (std::size_t i = 0; i < tools.size(); ++i) {
    Tool& tool = tools[i];
    if (tool.handle == 0 || !tool.enabled) continue;
    if (tool.cached_frame != frame) measure(tool, static_cast<int>(i), frame);
    ndi::ToolFrame f;
    f.handle = tool.handle;
    f.frame_number = frame_number;
    f.port_status = ndi::port_status::kOccupied | ndi::port_status::kInitialized | ndi::port_status::kEnabled;
    if (!tool.in_volume) f.port_status |= ndi::port_status::kOutOfVolume;
    // Option 0800 reports out-of-volume transforms (flagged); a missing pose stays MISSING.
    const bool report = tool.in_volume || (option & ndi::reply_option::kNotNormallyReported);
    if (report && tool.pose_ok) {
      f.status = ndi::ToolStatus::kValid;
      f.rotation = tool.rotation;
      for (int k = 0; k < 3; ++k) f.position_mm[k] = tool.position_mm[k];
      f.rms_error = opt.rms_error;
    } else {
      f.status = ndi::ToolStatus::kMissing;
    }
    data.tools.push_back(f);
  }
  return data;
}

void AuroraEmulator::Impl::dispatch(const ndi::Command& c) {
  namespace err = ndi::error;
  const std::string& n = c.name;
  const std::string& p = c.params;

  if (n == "RESET") {
    reset_device();
    return;
  }
  if (n == "INIT") {
    if (tracking) return reply_error(err::kInvalidMode);
    initialized = true;
    assign_handles();
    return reply_text("OKAY");
  }
  if (n == "COMM") {
    if (p.size() != 5) return reply_error(err::kWrongParameterCount);
    const auto rate = ndi::comm_baud_rate(p[0]);
    if (!rate || p[4] < '0' || p[4] > '1') return reply_error(err::kParameterOutOfRange);
    // Only 8 data bits, no parity, 1 stop bit are emulated.
    if (p.substr(1, 3) != "000") return reply_error(err::kCommParamsFailed);
    // The OKAY goes out at the old rate and the device switches after it. On a pty the
    // reply's rate is moot, so switching first only makes the new state visible to
    // device_baud() by the time a client holds the OKAY.
    baud = *rate;
    return reply_text("OKAY");
  }
  if (n == "BEEP") {
    if (p.size() != 1) return reply_error(err::kWrongParameterCount);
    if (p[0] < '1' || p[0] > '9') return reply_error(err::kParameterOutOfRange);
    return reply_text("1");
  }
  if (n == "VER") {
    if (p.size() != 1) return reply_error(err::kWrongParameterCount);
    if (p[0] < '0' || p[0] > '5') return reply_error(err::kParameterOutOfRange);
    return reply_text(opt.version_text);
  }
  if (n == "TSTOP") {
    if (!tracking) return reply_error(err::kInvalidMode);
    tracking = false;
    return reply_text("OKAY");
  }
  if (n == "TX" || n == "BX") {
    if (!tracking) return reply_error(err::kInvalidMode);
    int option = ndi::reply_option::kTransforms;
    if (!p.empty() && (p.size() != 4 || !parse_hex_exact(p, 0, 4, &option)))
      return reply_error(err::kWrongParameterCount);
    if ((option & ~ndi::reply_option::kSupportedMask) || !(option & ndi::reply_option::kTransforms))
      return reply_error(err::kParameterOutOfRange);
    const ndi::TrackingData data = tracking_data(static_cast<std::uint16_t>(option));
    if (n == "TX") return reply_text(ndi::encode_tx(data), true);
    return reply_bytes(ndi::encode_binary_reply(ndi::encode_bx_body(data)), true);
  }

  // Everything below configures port handles: not while tracking, not before INIT.
  const bool known = n == "PHSR" || n == "PHRQ" || n == "PHF" || n == "PINIT" || n == "PENA" ||
                     n == "PDIS" || n == "TSTART";
  if (!known) return reply_error(err::kInvalidCommand);
  if (!initialized) return reply_error(err::kSystemNotInitialized);
  if (tracking) return reply_error(err::kInvalidMode);

  if (n == "TSTART") {
    if (!p.empty() && p != "80") return reply_error(err::kParameterOutOfRange);
    if (p == "80") {
      // Option 80 restarts frame numbering.
      double t = clock();
      if (!std::isfinite(t) || t < 0.0) t = 0.0;
      frame_offset = static_cast<std::int64_t>(std::floor(t * opt.frame_rate_hz + 1e-9));
    }
    tracking = true;
    return reply_text("OKAY");
  }
  if (n == "PHSR") {
    int option = ndi::phsr::kAll;
    if (!p.empty() && (p.size() != 2 || !parse_hex_exact(p, 0, 2, &option)))
      return reply_error(err::kWrongParameterCount);
    if (option > ndi::phsr::kEnabled) return reply_error(err::kParameterOutOfRange);
    std::vector<ndi::PortHandleInfo> list;
    for (const auto& t : tools) {
      if (t.handle == 0) continue;
      bool include = false;
      switch (option) {
        case ndi::phsr::kAll: include = true; break;
        case ndi::phsr::kToBeFreed: include = false; break;  // tools never unplug here
        case ndi::phsr::kNotInitialized: include = !t.initialized; break;
        case ndi::phsr::kNotEnabled: include = t.initialized && !t.enabled; break;
        case ndi::phsr::kEnabled: include = t.enabled; break;
      }
      if (!include) continue;
      std::uint32_t st = ndi::port_status::kOccupied;
      if (t.initialized) st |= ndi::port_status::kInitialized;
      if (t.enabled) st |= ndi::port_status::kEnabled;
      list.push_back({t.handle, st});
    }
    return reply_text(ndi::encode_phsr(list));
  }
  if (n == "PHRQ") {
    // <device: 8><system type: 1><tool type: 1><port: 2><channel: 2>
    if (p.size() != 14) return reply_error(err::kWrongParameterCount);
    const std::string port = p.substr(10, 2);
    Tool* chosen = nullptr;
    if (port == "**") {
      for (auto& t : tools)
        if (t.handle == 0) {
          chosen = &t;
          break;
        }
      if (!chosen) return reply_error(err::kAllHandlesAllocated);
    } else {
      if (port[0] < '0' || port[0] > '9' || port[1] < '0' || port[1] > '9')
        return reply_error(err::kInvalidPortDescription);
      const int number = (port[0] - '0') * 10 + (port[1] - '0');
      for (auto& t : tools)
        if (t.port == number) chosen = &t;
      if (!chosen) return reply_error(err::kInvalidPortDescription);
      if (chosen->handle != 0) return reply_error(err::kPortAlreadyAssigned);
    }
    int next = kFirstHandle;
    for (bool taken = true; taken;) {
      taken = find_handle(next) != nullptr;
      if (taken) ++next;
    }
    chosen->handle = next;
    chosen->initialized = chosen->enabled = false;
    return reply_text(ndi::handle_hex(next));
  }

  // PHF, PINIT, PENA, PDIS: <handle: 2 hex>[...]
  int handle = 0;
  const std::size_t want = n == "PENA" ? 3 : 2;
  if (p.size() != want || !parse_hex_exact(p, 0, 2, &handle)) return reply_error(err::kWrongParameterCount);
  Tool* tool = find_handle(handle);
  if (!tool) return reply_error(err::kInvalidPortHandle);
  if (n == "PHF") {
    tool->handle = 0;
    tool->initialized = tool->enabled = false;
    return reply_text("OKAY");
  }
  if (n == "PINIT") {
    tool->initialized = true;
    tool->cached_frame = -1;
    return reply_text("OKAY");
  }
  if (n == "PENA") {
    const char prio = p[2];
    if (prio != 'S' && prio != 'D' && prio != 'B') return reply_error(err::kInvalidPriority);
    if (!tool->initialized) return reply_error(err::kHandleNotInitialized);
    tool->enabled = true;
    return reply_text("OKAY");
  }
  // PDIS
  if (!tool->enabled) return reply_error(err::kHandleNotEnabled);
  tool->enabled = false;
  reply_text("OKAY");
}

// ---------------------------------------------------------------------------------------

AuroraEmulator::AuroraEmulator(AuroraEmulatorOptions options, PoseProvider poses, TimeSource clock,
                               TimeRuns clock_runs)
    : impl_(std::make_unique<Impl>()) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("AuroraEmulatorOptions: " + why);
  if (!poses) throw std::invalid_argument("AuroraEmulator: pose provider is empty");
  Impl& m = *impl_;
  m.opt = std::move(options);
  m.poses = std::move(poses);
  m.clock_runs = std::move(clock_runs);
  if (clock) {
    m.clock = std::move(clock);
  } else {
    const auto t0 = std::chrono::steady_clock::now();
    m.clock = [t0] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  }
  for (int i = 0; i < m.opt.num_tools; ++i)
    m.models.emplace_back(m.opt, m.opt.seed + 7919u * static_cast<std::uint64_t>(i));
  m.tools.resize(static_cast<std::size_t>(m.opt.num_tools));
  for (int i = 0; i < m.opt.num_tools; ++i) m.tools[static_cast<std::size_t>(i)].port = i + 1;
  m.create_pty();
  try {
    m.create_symlink();
  } catch (...) {
    m.close_fds();
    ::close(m.wake[0]);
    ::close(m.wake[1]);
    throw;
  }
  m.thread = std::thread([&m] { m.run(); });
}

AuroraEmulator::~AuroraEmulator() {
  Impl& m = *impl_;
  m.running = false;
  m.wakeup();
  if (m.thread.joinable()) m.thread.join();
  m.close_fds();
  if (m.wake[0] >= 0) ::close(m.wake[0]);
  if (m.wake[1] >= 0) ::close(m.wake[1]);
}

const std::string& AuroraEmulator::slave_path() const { return impl_->slave_path; }
const std::string& AuroraEmulator::device_path() const { return impl_->device_path; }
bool AuroraEmulator::is_open() const { return impl_->open; }

void AuroraEmulator::garble_next_replies(int n) {
  std::lock_guard<std::mutex> lock(impl_->mu);
  impl_->garble += std::max(0, n);
}

void AuroraEmulator::truncate_next_replies(int n) {
  std::lock_guard<std::mutex> lock(impl_->mu);
  impl_->truncate += std::max(0, n);
}

void AuroraEmulator::stall_for(std::chrono::milliseconds d) {
  std::lock_guard<std::mutex> lock(impl_->mu);
  impl_->stall_until = std::chrono::steady_clock::now() + d;
}

void AuroraEmulator::close_pty() {
  Impl& m = *impl_;
  std::unique_lock<std::mutex> lock(m.mu);
  if (!m.open) return;
  m.close_requested = true;
  m.wakeup();
  // Synchronous, so that a caller can rely on clients seeing the hang-up from now on.
  m.cv.wait_for(lock, std::chrono::seconds(2), [&m] { return !m.open.load(); });
}

AuroraEmulator::Stats AuroraEmulator::stats() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->stats;
}

bool AuroraEmulator::tracking() const { return impl_->tracking; }
int AuroraEmulator::device_baud() const { return impl_->baud; }

}  // namespace pliant::hwsim
