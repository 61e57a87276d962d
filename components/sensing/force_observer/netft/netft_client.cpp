#include "sensing/force_observer/netft/netft_client.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <stdexcept>

namespace pliant::netft {

namespace {
sockaddr_in make_addr(const std::string& host, std::uint16_t port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  if (inet_pton(AF_INET, host.c_str(), &a.sin_addr) != 1)
    throw std::invalid_argument("Net F/T host '" + host + "' is not a numeric IPv4 address");
  return a;
}
std::string endpoint(const std::string& host, std::uint16_t port) { return host + ":" + std::to_string(port); }
}  // namespace

bool ClientOptions::IsValid(std::string* why) const {
  sockaddr_in a{};
  if (inet_pton(AF_INET, host.c_str(), &a.sin_addr) != 1) {
    if (why) *why = "host '" + host + "' is not a numeric IPv4 address";
    return false;
  }
  if (rdt_port == 0 || tcp_port == 0 || !(tcp_timeout_s > 0)) {
    if (why) *why = "ports must be > 0 and tcp_timeout_s > 0";
    return false;
  }
  return true;
}

Client::Client(const ClientOptions& options) : options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("Net F/T client: " + why);
  const sockaddr_in a = make_addr(options_.host, options_.rdt_port);
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw std::runtime_error(std::string("Net F/T: socket(): ") + std::strerror(errno));
  // A large receive buffer: a 500 Hz stream must survive a reader paused for a while.
  int rcv = 1 << 20;
  ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &rcv, sizeof rcv);
  if (::connect(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    const std::string e = std::strerror(errno);
    ::close(fd_);
    throw std::runtime_error("Net F/T: connect to " + endpoint(options_.host, options_.rdt_port) + ": " + e);
  }
}

Client::~Client() {
  if (fd_ >= 0) ::close(fd_);
}

Calibration Client::read_calibration() {
  const std::string where = endpoint(options_.host, options_.tcp_port);
  const sockaddr_in a = make_addr(options_.host, options_.tcp_port);
  const int s = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (s < 0) throw std::runtime_error("Net F/T calibration query: socket(): " + std::string(std::strerror(errno)));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{s};
  timeval tv{};
  tv.tv_sec = static_cast<long>(options_.tcp_timeout_s);
  tv.tv_usec = static_cast<long>((options_.tcp_timeout_s - static_cast<double>(tv.tv_sec)) * 1e6);
  ::setsockopt(s, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  ::setsockopt(s, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
  if (::connect(s, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0)
    throw std::runtime_error("Net F/T calibration query: connect to " + where + ": " + std::strerror(errno));
  const auto cmd = encode_calinfo_command();
  if (::send(s, cmd.data(), cmd.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(cmd.size()))
    throw std::runtime_error("Net F/T calibration query: send to " + where + " failed");
  std::array<std::uint8_t, kCalInfoResponseSize> buf{};
  std::size_t got = 0;
  while (got < buf.size()) {
    const ssize_t n = ::recv(s, buf.data() + got, buf.size() - got, 0);
    if (n <= 0)
      throw std::runtime_error("Net F/T calibration query: " + where + " answered " + std::to_string(got) +
                               " of 24 bytes" + (n < 0 ? std::string(" (") + std::strerror(errno) + ")" : ""));
    got += static_cast<std::size_t>(n);
  }
  Calibration c;
  std::string why;
  if (!decode_calinfo_response(buf.data(), buf.size(), &c, &why))
    throw std::runtime_error("Net F/T calibration query to " + where + ": " + why);
  return c;
}

bool Client::send(Command command, std::uint32_t sample_count) {
  const auto b = encode_request({command, sample_count});
  if (::send(fd_, b.data(), b.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(b.size())) {
    last_error_ = std::strerror(errno);
    return false;
  }
  ++counters_.requests_sent;
  if (command == Command::kStartRealtime || command == Command::kStartBuffered || command == Command::kStartMultiUnit)
    expect_restart_ = true;
  return true;
}

int Client::poll(const std::function<void(const Record&)>& on_record, int max, double wait_s) {
  if (wait_s > 0) {
    pollfd p{fd_, POLLIN, 0};
    ::poll(&p, 1, static_cast<int>(wait_s * 1e3));
  }
  int delivered = 0;
  std::uint8_t buf[512];
  for (int i = 0; i < max; ++i) {
    const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
    if (n < 0) {
      // ECONNREFUSED: nothing listens on the device port yet (ICMP); not a record.
      if (errno != EAGAIN && errno != EWOULDBLOCK && errno != ECONNREFUSED) last_error_ = std::strerror(errno);
      break;
    }
    Record r;
    std::string why;
    if (!decode_record(buf, static_cast<std::size_t>(n), &r, &why)) {
      ++counters_.malformed;
      last_malformed_ = why;
      continue;
    }
    if (expect_restart_ && r.rdt_sequence == 1) {
      // A new stream after our start request (rdt_sequence restarts at 1).
      have_seq_ = false;
      expect_restart_ = false;
    }
    if (have_seq_) {
      const std::int64_t step = sequence_step(last_seq_, r.rdt_sequence);
      if (step <= 0) {
        ++counters_.out_of_order;
        continue;
      }
      if (step > 1) {
        ++counters_.gaps;
        counters_.lost += static_cast<std::uint64_t>(step - 1);
      }
    }
    have_seq_ = true;
    last_seq_ = r.rdt_sequence;
    if (r.status != 0) ++counters_.bad_status;
    ++counters_.records;
    ++delivered;
    on_record(r);
  }
  return delivered;
}

}  // namespace pliant::netft
