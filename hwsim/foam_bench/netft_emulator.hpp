#pragma once
// An ATI Net F/T on loopback: answers RDT requests on a UDP port (start real-time streaming,
// stop, set software bias; records go to the requester's address) and the READCALINFO query
// on a TCP port (its own thread). The bench drives it on its clock: tick() is called once per
// sensor sample (500 Hz sim time) with the true load on the sensor, and the emulator adds
// what a strain-gauge sensor adds: an offset and its drift, noise, one sample of latency,
// counts quantisation and saturation. Formats: components/sensing/force_observer/netft.
#include <Eigen/Core>

#include <atomic>
#include <cstdint>
#include <deque>
#include <random>
#include <string>
#include <thread>

#include "sensing/force_observer/netft/netft_protocol.hpp"

namespace pliant::hwsim {

struct NetFtEmulatorOptions {
  std::string host = "127.0.0.1";       // bind address (loopback)
  std::uint16_t rdt_port = netft::kDefaultRdtPort;  // 0: any free port (tests)
  std::uint16_t tcp_port = netft::kDefaultTcpPort;  // 0: any free port (tests)
  bool serve_calibration = true;        // the TCP READCALINFO server
  netft::Calibration calibration;       // ATI Gamma on a Net F/T: 1e6 counts per N and per N*m
  double internal_rate_hz = 7000.0;     // ft_sequence increments at this rate
  double force_noise = 0.03;            // N, SD per axis per sample
  double torque_noise = 0.0015;         // N*m
  double force_offset = 1.5;            // N, bound of the uniform power-on offset per axis
  double torque_offset = 0.05;          // N*m
  double force_drift = 0.003;           // N/sqrt(s), random-walk drift of the offset
  double torque_drift = 1e-4;           // N*m/sqrt(s)
  int latency_samples = 1;              // records report the load this many ticks old
  double force_range = 130.0;           // N, saturation (ATI Gamma SI-130-10: Fx/Fy 130 N)
  double torque_range = 10.0;           // N*m (SI-130-10: 10 N*m; a 4.3 kg hand 0.13 m off-axis loads ~5.5)
  std::uint64_t seed = 1;
  // Faults (0: off), for the client's bad-input paths: every n-th record goes out as a short
  // 20-byte datagram; every n-th record is skipped (an rdt_sequence jump of 2); from stall_at
  // (s) the device sends nothing for stall_duration (s).
  std::uint32_t fault_short_every = 0;
  std::uint32_t fault_gap_every = 0;
  double fault_stall_at = 0.0, fault_stall_duration = 0.0;
  bool IsValid(std::string* why = nullptr) const;
};

struct NetFtEmulatorCounters {
  std::uint64_t records_sent = 0, requests = 0, bad_requests = 0, bias_commands = 0, calibration_queries = 0,
                send_failures = 0, faults_short = 0, faults_gap = 0, faults_stalled = 0;
};

class NetFtEmulator {
 public:
  /// Binds both ports; throws std::runtime_error naming the address on failure.
  explicit NetFtEmulator(const NetFtEmulatorOptions& o);
  ~NetFtEmulator();
  NetFtEmulator(const NetFtEmulator&) = delete;
  NetFtEmulator& operator=(const NetFtEmulator&) = delete;

  /// One sensor sample at time t_s: the true wrench on the sensor [F; T] (sensor frame; the
  /// load the tool side applies). Handles waiting requests first, then sends a record if a
  /// client is streaming.
  void tick(double t_s, const Eigen::Matrix<double, 6, 1>& load);
  bool streaming() const { return streaming_; }
  std::uint16_t rdt_port() const { return rdt_port_; }
  std::uint16_t tcp_port() const { return tcp_port_; }
  const NetFtEmulatorCounters& counters() const { return counters_; }
  std::uint64_t calibration_queries() const { return cal_queries_.load(); }

 private:
  void handle_requests();
  void tcp_loop();

  NetFtEmulatorOptions o_;
  int udp_fd_ = -1, tcp_fd_ = -1;
  std::uint16_t rdt_port_ = 0, tcp_port_ = 0;
  std::thread tcp_thread_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> cal_queries_{0};
  // Streaming state (tick thread only).
  bool streaming_ = false;
  std::uint32_t rdt_seq_ = 0, remaining_ = 0;
  bool counted_ = false;
  unsigned char peer_[16] = {};  // sockaddr_in of the requester
  std::mt19937_64 rng_;
  Eigen::Matrix<double, 6, 1> offset_, soft_bias_ = Eigen::Matrix<double, 6, 1>::Zero(), last_reading_;
  std::deque<Eigen::Matrix<double, 6, 1>> delay_;
  double last_t_ = -1.0;
  NetFtEmulatorCounters counters_;
};

}  // namespace pliant::hwsim
