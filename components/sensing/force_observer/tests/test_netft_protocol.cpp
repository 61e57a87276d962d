#include <gtest/gtest.h>

#include "sensing/force_observer/netft/netft_protocol.hpp"

using namespace pliant::netft;

TEST(NetFtProtocol, RequestRoundTripIsBigEndian) {
  const auto b = encode_request({Command::kStartRealtime, 0x01020304});
  const std::array<std::uint8_t, 8> expect{{0x12, 0x34, 0x00, 0x02, 0x01, 0x02, 0x03, 0x04}};
  EXPECT_EQ(b, expect);
  Request r;
  ASSERT_TRUE(decode_request(b.data(), b.size(), &r));
  EXPECT_EQ(r.command, Command::kStartRealtime);
  EXPECT_EQ(r.sample_count, 0x01020304u);
  const auto bias = encode_request({Command::kSetSoftwareBias, 0});
  EXPECT_EQ(bias[2], 0x00);
  EXPECT_EQ(bias[3], 0x42);
}

TEST(NetFtProtocol, RecordRoundTripKeepsNegativeCounts) {
  Record r;
  r.rdt_sequence = 0xFFFFFFFFu;
  r.ft_sequence = 123456789;
  r.status = 0x80000000u;
  r.counts = {{-1, 2, -2147483647 - 1, 2147483647, -40000000, 7}};
  const auto b = encode_record(r);
  EXPECT_EQ(b[0], 0xFF);
  EXPECT_EQ(b[12], 0xFF);  // Fx = -1, big-endian
  EXPECT_EQ(b[15], 0xFF);
  Record d;
  ASSERT_TRUE(decode_record(b.data(), b.size(), &d));
  EXPECT_EQ(d.rdt_sequence, r.rdt_sequence);
  EXPECT_EQ(d.ft_sequence, r.ft_sequence);
  EXPECT_EQ(d.status, r.status);
  EXPECT_EQ(d.counts, r.counts);
}

TEST(NetFtProtocol, MalformedDatagramsAreRefusedWithAReason) {
  const auto b = encode_record(Record{});
  Record d;
  std::string why;
  int refused = 0;
  for (std::size_t n : {0u, 1u, 8u, 35u, 37u, 72u}) {
    std::vector<std::uint8_t> buf(n, 0);
    if (!decode_record(buf.data(), n, &d, &why)) ++refused;
  }
  EXPECT_EQ(refused, 6);
  EXPECT_NE(why.find("72 bytes"), std::string::npos) << why;
  EXPECT_TRUE(decode_record(b.data(), b.size(), &d));

  Request r;
  auto q = encode_request({Command::kStop, 0});
  q[0] = 0x43;
  EXPECT_FALSE(decode_request(q.data(), q.size(), &r, &why));
  EXPECT_NE(why.find("0x1234"), std::string::npos);
  q = encode_request({Command::kStop, 0});
  q[3] = 0x07;  // unknown command code
  EXPECT_FALSE(decode_request(q.data(), q.size(), &r, &why));
  EXPECT_FALSE(decode_request(q.data(), 7, &r, &why));
}

TEST(NetFtProtocol, CalibrationRoundTripAndUnits) {
  Calibration c;
  c.counts_per_force = 1000000;
  c.counts_per_torque = 1000000000;
  c.scale_factors = {{1, 2, 3, 4, 5, 6}};
  const auto cmd = encode_calinfo_command();
  EXPECT_TRUE(is_calinfo_command(cmd.data(), cmd.size()));
  EXPECT_FALSE(is_calinfo_command(cmd.data(), 19));
  const auto b = encode_calinfo_response(c);
  Calibration d;
  ASSERT_TRUE(decode_calinfo_response(b.data(), b.size(), &d));
  EXPECT_EQ(d.counts_per_force, c.counts_per_force);
  EXPECT_EQ(d.counts_per_torque, c.counts_per_torque);
  EXPECT_EQ(d.scale_factors, c.scale_factors);
  std::string why;
  EXPECT_FALSE(decode_calinfo_response(b.data(), 23, &d, &why));
  Calibration lbf = c;
  lbf.force_units = 1;  // pound: refused rather than mis-scaled
  const auto bl = encode_calinfo_response(lbf);
  EXPECT_FALSE(decode_calinfo_response(bl.data(), bl.size(), &d, &why));
  EXPECT_NE(why.find("units"), std::string::npos) << why;
}

TEST(NetFtProtocol, CountsConversionRoundsAndSaturates) {
  Calibration c;  // 1e6 counts per N and per N*m
  const std::array<double, 6> si{{1.2345678, -0.5, 0.0, 1e-7, -3000.0, 0.25}};
  const auto n = to_counts(si, c);
  EXPECT_EQ(n[0], 1234568);
  EXPECT_EQ(n[1], -500000);
  EXPECT_EQ(n[4], -2147483647 - 1);  // saturated
  const auto back = to_si(n, c);
  EXPECT_NEAR(back[0], si[0], 0.5e-6);
  EXPECT_NEAR(back[5], 0.25, 1e-12);
}

TEST(NetFtProtocol, SequenceStepWraps) {
  EXPECT_EQ(sequence_step(5, 6), 1);
  EXPECT_EQ(sequence_step(0xFFFFFFFFu, 0), 1);
  EXPECT_EQ(sequence_step(0xFFFFFFFEu, 2), 4);
  EXPECT_EQ(sequence_step(10, 9), -1);
}
