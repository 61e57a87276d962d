#include "hwsim/foam_bench/netft_emulator.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace pliant::hwsim {

bool NetFtEmulatorOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& s) {
    if (why) *why = s;
    return false;
  };
  in_addr a{};
  if (inet_pton(AF_INET, host.c_str(), &a) != 1) return fail("host '" + host + "' is not a numeric IPv4 address");
  std::string cw;
  if (!calibration.IsValid(&cw)) return fail("calibration: " + cw);
  if (!(internal_rate_hz > 0)) return fail("internal_rate_hz must be > 0");
  if (force_noise < 0 || torque_noise < 0 || force_offset < 0 || torque_offset < 0 || force_drift < 0 ||
      torque_drift < 0)
    return fail("noise, offset and drift levels must be >= 0");
  if (latency_samples < 0 || latency_samples > 100) return fail("latency_samples must be in [0, 100]");
  if (!(force_range > 0) || !(torque_range > 0)) return fail("ranges must be > 0");
  if (fault_stall_at < 0 || fault_stall_duration < 0) return fail("fault_stall_at and fault_stall_duration must be >= 0");
  return true;
}

namespace {
int bind_socket(int type, const std::string& host, std::uint16_t port, std::uint16_t* bound) {
  const int fd = ::socket(AF_INET, type | SOCK_CLOEXEC | (type == SOCK_DGRAM ? SOCK_NONBLOCK : 0), 0);
  if (fd < 0) throw std::runtime_error(std::string("Net F/T emulator: socket(): ") + std::strerror(errno));
  int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  inet_pton(AF_INET, host.c_str(), &a.sin_addr);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    const std::string e = std::strerror(errno);
    ::close(fd);
    throw std::runtime_error("Net F/T emulator: cannot bind " + std::string(type == SOCK_DGRAM ? "UDP " : "TCP ") +
                             host + ":" + std::to_string(port) + ": " + e);
  }
  socklen_t len = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  *bound = ntohs(a.sin_port);
  return fd;
}
}  // namespace

NetFtEmulator::NetFtEmulator(const NetFtEmulatorOptions& o) : o_(o), rng_(o.seed) {
  std::string why;
  if (!o_.IsValid(&why)) throw std::invalid_argument("NetFtEmulator: " + why);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 6; ++i) offset_(i) = u(rng_) * (i < 3 ? o_.force_offset : o_.torque_offset);
  last_reading_.setZero();
  udp_fd_ = bind_socket(SOCK_DGRAM, o_.host, o_.rdt_port, &rdt_port_);
  if (o_.serve_calibration) {
    try {
      tcp_fd_ = bind_socket(SOCK_STREAM, o_.host, o_.tcp_port, &tcp_port_);
      if (::listen(tcp_fd_, 4) != 0) throw std::runtime_error("Net F/T emulator: listen() failed");
    } catch (...) {
      ::close(udp_fd_);
      if (tcp_fd_ >= 0) ::close(tcp_fd_);
      throw;
    }
    tcp_thread_ = std::thread([this] { tcp_loop(); });
  }
}

NetFtEmulator::~NetFtEmulator() {
  stop_ = true;
  if (tcp_thread_.joinable()) tcp_thread_.join();
  if (tcp_fd_ >= 0) ::close(tcp_fd_);
  if (udp_fd_ >= 0) ::close(udp_fd_);
}

void NetFtEmulator::tcp_loop() {
  while (!stop_) {
    pollfd p{tcp_fd_, POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) continue;
    const int c = ::accept4(tcp_fd_, nullptr, nullptr, SOCK_CLOEXEC);
    if (c < 0) continue;
    timeval tv{0, 500000};
    ::setsockopt(c, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    std::uint8_t buf[netft::kCalInfoCommandSize];
    std::size_t got = 0;
    while (got < sizeof buf) {
      const ssize_t n = ::recv(c, buf + got, sizeof buf - got, 0);
      if (n <= 0) break;
      got += static_cast<std::size_t>(n);
    }
    if (netft::is_calinfo_command(buf, got)) {
      const auto r = netft::encode_calinfo_response(o_.calibration);
      ::send(c, r.data(), r.size(), MSG_NOSIGNAL);
      ++cal_queries_;
    }
    ::close(c);
  }
}

void NetFtEmulator::handle_requests() {
  std::uint8_t buf[64];
  for (int i = 0; i < 64; ++i) {
    sockaddr_in from{};
    socklen_t len = sizeof from;
    const ssize_t n = ::recvfrom(udp_fd_, buf, sizeof buf, 0, reinterpret_cast<sockaddr*>(&from), &len);
    if (n < 0) return;
    netft::Request r;
    if (!netft::decode_request(buf, static_cast<std::size_t>(n), &r)) {
      ++counters_.bad_requests;
      continue;
    }
    ++counters_.requests;
    switch (r.command) {
      case netft::Command::kStartRealtime:
      case netft::Command::kStartBuffered:
      case netft::Command::kStartMultiUnit:
        std::memcpy(peer_, &from, sizeof from);
        streaming_ = true;
        rdt_seq_ = 0;
        counted_ = r.sample_count > 0;
        remaining_ = r.sample_count;
        break;
      case netft::Command::kStop:
        streaming_ = false;
        break;
      case netft::Command::kSetSoftwareBias:
        soft_bias_ = last_reading_;  // the device tares on its current reading
        ++counters_.bias_commands;
        break;
      case netft::Command::kResetThresholdLatch:
        break;
    }
  }
}

void NetFtEmulator::tick(double t_s, const Eigen::Matrix<double, 6, 1>& load) {
  handle_requests();
  // Offset drift (random walk) over the elapsed time.
  const double dt = last_t_ < 0 ? 0.0 : std::max(0.0, t_s - last_t_);
  last_t_ = t_s;
  std::normal_distribution<double> n01(0.0, 1.0);
  for (int i = 0; i < 6; ++i) offset_(i) += std::sqrt(dt) * (i < 3 ? o_.force_drift : o_.torque_drift) * n01(rng_);
  // Latency: the record carries the load of latency_samples ticks ago.
  delay_.push_back(load);
  while (static_cast<int>(delay_.size()) > o_.latency_samples + 1) delay_.pop_front();
  Eigen::Matrix<double, 6, 1> reading = delay_.front() + offset_;
  for (int i = 0; i < 6; ++i) {
    reading(i) += (i < 3 ? o_.force_noise : o_.torque_noise) * n01(rng_);
    const double range = i < 3 ? o_.force_range : o_.torque_range;
    reading(i) = std::max(-range, std::min(range, reading(i)));
  }
  last_reading_ = reading;
  if (!streaming_) return;
  if (o_.fault_stall_duration > 0 && t_s >= o_.fault_stall_at && t_s < o_.fault_stall_at + o_.fault_stall_duration) {
    ++counters_.faults_stalled;
    return;
  }
  netft::Record rec;
  rec.rdt_sequence = ++rdt_seq_;
  if (o_.fault_gap_every > 0 && rec.rdt_sequence % o_.fault_gap_every == 0) {
    ++counters_.faults_gap;  // this record is lost on the way
    return;
  }
  rec.ft_sequence = static_cast<std::uint32_t>(std::llround(t_s * o_.internal_rate_hz));
  rec.status = 0;
  std::array<double, 6> si{};
  for (int i = 0; i < 6; ++i) si[i] = reading(i) - soft_bias_(i);
  rec.counts = netft::to_counts(si, o_.calibration);
  const auto b = netft::encode_record(rec);
  std::size_t size = b.size();
  if (o_.fault_short_every > 0 && rec.rdt_sequence % o_.fault_short_every == 0) {
    size = 20;
    ++counters_.faults_short;
  }
  if (::sendto(udp_fd_, b.data(), size, 0, reinterpret_cast<const sockaddr*>(peer_), sizeof(sockaddr_in)) !=
      static_cast<ssize_t>(b.size()))
    ++counters_.send_failures;
  else
    ++counters_.records_sent;
  if (counted_ && --remaining_ == 0) streaming_ = false;
}

}  // namespace pliant::hwsim
