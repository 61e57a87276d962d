// The Net F/T emulator against the force observer's RDT client, on loopback (ephemeral ports).
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include "hwsim/foam_bench/netft_emulator.hpp"
#include "sensing/force_observer/netft/netft_client.hpp"

using namespace pliant;

namespace {
hwsim::NetFtEmulatorOptions quiet() {
  hwsim::NetFtEmulatorOptions o;
  o.rdt_port = 0;
  o.tcp_port = 0;
  o.force_noise = o.torque_noise = o.force_drift = o.torque_drift = 0.0;
  o.force_offset = o.torque_offset = 0.0;
  o.latency_samples = 0;
  o.calibration.counts_per_torque = 2000000;
  return o;
}
}  // namespace

TEST(NetFtEmulator, CalibrationStreamingBiasAndStop) {
  hwsim::NetFtEmulator emu(quiet());
  netft::ClientOptions co;
  co.rdt_port = emu.rdt_port();
  co.tcp_port = emu.tcp_port();
  netft::Client client(co);
  const netft::Calibration cal = client.read_calibration();
  EXPECT_EQ(cal.counts_per_force, 1000000u);
  EXPECT_EQ(cal.counts_per_torque, 2000000u);
  ASSERT_TRUE(client.send(netft::Command::kStartRealtime));
  Eigen::Matrix<double, 6, 1> load;
  load << 1.0, -2.0, 3.5, 0.1, -0.2, 0.05;
  std::vector<netft::Record> got;
  for (int i = 0; i < 50; ++i) {
    emu.tick(0.002 * i, load);
    client.poll([&](const netft::Record& r) { got.push_back(r); }, 100, 0.05);
  }
  ASSERT_EQ(got.size(), 50u);
  EXPECT_EQ(got.front().rdt_sequence, 1u);
  EXPECT_EQ(got.back().rdt_sequence, 50u);
  EXPECT_EQ(got[1].ft_sequence - got[0].ft_sequence, 14u);  // 7000 Hz internal / 500 Hz
  const auto si = netft::to_si(got.back().counts, cal);
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(si[k], load(k), 1e-6);
  EXPECT_EQ(client.counters().lost, 0u);
  // Software bias: the device tares on its current reading.
  ASSERT_TRUE(client.send(netft::Command::kSetSoftwareBias));
  got.clear();
  for (int i = 50; i < 60; ++i) {
    emu.tick(0.002 * i, load);
    client.poll([&](const netft::Record& r) { got.push_back(r); }, 100, 0.05);
  }
  ASSERT_FALSE(got.empty());
  EXPECT_NEAR(netft::to_si(got.back().counts, cal)[2], 0.0, 1e-6);
  EXPECT_EQ(emu.counters().bias_commands, 1u);
  // Stop: no more records.
  ASSERT_TRUE(client.send(netft::Command::kStop));
  for (int i = 60; i < 65; ++i) emu.tick(0.002 * i, load);
  int after = 0;
  client.poll([&](const netft::Record&) { ++after; }, 100, 0.02);
  EXPECT_LE(after, 1);  // at most the record sent before the stop arrived
  EXPECT_FALSE(emu.streaming());
}

TEST(NetFtClient, CountsMalformedGapsAndOutOfOrderDatagrams) {
  // A fake device: a plain UDP socket the client talks to.
  const int dev = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = 0;
  inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
  ASSERT_EQ(::bind(dev, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  socklen_t len = sizeof a;
  ::getsockname(dev, reinterpret_cast<sockaddr*>(&a), &len);
  netft::ClientOptions co;
  co.rdt_port = ntohs(a.sin_port);
  netft::Client client(co);
  ASSERT_TRUE(client.send(netft::Command::kStartRealtime));
  sockaddr_in peer{};
  len = sizeof peer;
  std::uint8_t req[16];
  ASSERT_EQ(::recvfrom(dev, req, sizeof req, 0, reinterpret_cast<sockaddr*>(&peer), &len), 8);
  auto send_rec = [&](std::uint32_t seq, std::size_t size = netft::kRecordSize) {
    netft::Record r;
    r.rdt_sequence = seq;
    const auto b = netft::encode_record(r);
    ::sendto(dev, b.data(), size, 0, reinterpret_cast<sockaddr*>(&peer), len);
  };
  send_rec(1);
  send_rec(2);
  send_rec(3, 20);  // short datagram
  send_rec(6);      // 3, 4, 5 lost
  send_rec(5);      // late: out of order
  send_rec(7);
  std::uint8_t junk[40] = {};
  ::sendto(dev, junk, sizeof junk, 0, reinterpret_cast<sockaddr*>(&peer), len);  // too long
  int delivered = 0;
  for (int i = 0; i < 5 && delivered < 4; ++i) delivered += client.poll([](const netft::Record&) {}, 100, 0.05);
  client.poll([](const netft::Record&) {}, 100, 0.02);
  EXPECT_EQ(delivered, 4);  // 1 2 6 7
  EXPECT_EQ(client.counters().malformed, 2u);
  EXPECT_EQ(client.counters().gaps, 1u);
  EXPECT_EQ(client.counters().lost, 3u);
  EXPECT_EQ(client.counters().out_of_order, 1u);
  EXPECT_NE(client.last_malformed().find("40 bytes"), std::string::npos) << client.last_malformed();
  ::close(dev);
}

TEST(NetFtClient, CalibrationQueryWithoutADeviceNamesTheAddress) {
  netft::ClientOptions co;
  co.rdt_port = 1;
  co.tcp_port = 1;  // nothing listens on port 1
  co.tcp_timeout_s = 0.2;
  netft::Client client(co);
  try {
    client.read_calibration();
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("127.0.0.1:1"), std::string::npos) << e.what();
  }
}
