#pragma once
// A client of an ATI Net F/T device (or the foam bench's emulator): RDT streaming over UDP and
// the calibration query over TCP (formats: netft_protocol.hpp). No DDS, no clock: the caller
// polls and timestamps. Not thread-safe: one thread owns a client.
#include <cstdint>
#include <functional>
#include <string>

#include "sensing/force_observer/netft/netft_protocol.hpp"

namespace pliant::netft {

struct ClientOptions {
  std::string host = "127.0.0.1";        // device address (numeric IPv4)
  std::uint16_t rdt_port = kDefaultRdtPort;
  std::uint16_t tcp_port = kDefaultTcpPort;
  double tcp_timeout_s = 2.0;            // calibration query: connect + reply
  bool IsValid(std::string* why = nullptr) const;
};

struct ClientCounters {
  std::uint64_t records = 0;          // decoded, in-order records delivered
  std::uint64_t malformed = 0;        // datagrams of the wrong size (dropped)
  std::uint64_t lost = 0;             // records missing from rdt_sequence jumps
  std::uint64_t gaps = 0;             // jumps (each may lose several records)
  std::uint64_t out_of_order = 0;     // repeated or older rdt_sequence (dropped)
  std::uint64_t bad_status = 0;       // records with status != 0 (delivered, flagged)
  std::uint64_t requests_sent = 0;
};

class Client {
 public:
  /// Opens a UDP socket connected to host:rdt_port. Throws std::runtime_error naming the
  /// address on failure and std::invalid_argument for invalid options.
  explicit Client(const ClientOptions& options);
  ~Client();
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  /// READCALINFO over TCP (blocking, bounded by tcp_timeout_s). Throws std::runtime_error
  /// naming host:tcp_port and the reason (refused, timeout, short or malformed reply).
  Calibration read_calibration();

  /// Sends an RDT request. A new start request restarts rdt_sequence at 1 (the client
  /// expects it). Returns false (errno text in last_error()) if the send failed.
  bool send(Command command, std::uint32_t sample_count = 0);

  /// Drains waiting datagrams without blocking (at most max), calls on_record for each valid,
  /// in-order record; returns how many were delivered. With wait_s > 0 waits up to that long
  /// for the first datagram.
  int poll(const std::function<void(const Record&)>& on_record, int max = 1000, double wait_s = 0.0);

  const ClientCounters& counters() const { return counters_; }
  const std::string& last_error() const { return last_error_; }
  const std::string& last_malformed() const { return last_malformed_; }

 private:
  ClientOptions options_;
  int fd_ = -1;
  bool have_seq_ = false;
  bool expect_restart_ = false;
  std::uint32_t last_seq_ = 0;
  ClientCounters counters_;
  std::string last_error_, last_malformed_;
};

}  // namespace pliant::netft
