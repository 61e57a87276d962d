// NDI Combined API wire format: CRC, commands, framing, TX/BX, PHSR, COMM, 5-DOF.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "sensing/magnetic_tracker/ndi_protocol.hpp"

using namespace pliant::ndi;

namespace {

std::vector<std::uint8_t> bytes(const std::string& s) { return {s.begin(), s.end()}; }

struct Framed {
  std::vector<Reply> replies;
  std::vector<DropReason> drops;
};

Framed frame_all(ReplyFramer& f) {
  Framed out;
  for (;;) {
    Reply r;
    DropReason why{};
    const auto res = f.next(&r, &why);
    if (res == ReplyFramer::Result::kNone) break;
    if (res == ReplyFramer::Result::kReply) out.replies.push_back(r);
    else out.drops.push_back(why);
  }
  return out;
}

TrackingData sample_data() {
  TrackingData d;
  ToolFrame a;
  a.handle = 0x0A;
  a.status = ToolStatus::kValid;
  a.rotation = {0.7071, -0.7071, 0.0, 0.0};
  a.position_mm[0] = 12.34;
  a.position_mm[1] = -56.78;
  a.position_mm[2] = -150.0;
  a.rms_error = 0.0123;
  a.port_status = 0x31;
  a.frame_number = 0x1F;
  ToolFrame b;
  b.handle = 0x0B;
  b.status = ToolStatus::kMissing;
  b.port_status = 0x71;
  b.frame_number = 0xDEADBEEF;
  ToolFrame c;
  c.handle = 0x0C;
  c.status = ToolStatus::kDisabled;
  d.tools = {a, b, c};
  d.system_status = 0x0020;
  return d;
}

}  // namespace

// ---- CRC -------------------------------------------------------------------------------

TEST(NdiCrc, KnownVectorsFromRealDeviceTraffic) {
  EXPECT_EQ(crc16("OKAY"), 0xA896);     // "OKAYA896\r"
  EXPECT_EQ(crc16("RESET"), 0xBE6F);    // "RESETBE6F\r" after a serial break
  EXPECT_EQ(crc16("INIT:"), 0xE3A5);    // "INIT:E3A5\r"
  EXPECT_EQ(crc16("GETINFO:Features.Firmware.Version"), 0x0492);
  EXPECT_EQ(crc16("123456789"), 0xBB3D);  // CRC-16/ARC check value
  EXPECT_EQ(crc16(""), 0x0000);
  EXPECT_EQ(crc16_hex("OKAY"), "A896");
}

TEST(NdiCrc, RunningCrcAndResidue) {
  const std::string s = "TX:0001";
  EXPECT_EQ(crc16("0001", crc16("TX:")), crc16(s));
  // Appending the CRC little-endian gives a zero residue: why one CRC over a whole BX frame
  // (header, header CRC, body) equals the body CRC.
  const std::uint16_t c = crc16(s);
  std::vector<std::uint8_t> b(s.begin(), s.end());
  b.push_back(c & 0xFF);
  b.push_back(c >> 8);
  EXPECT_EQ(crc16(b.data(), b.size()), 0);
}

// ---- commands --------------------------------------------------------------------------

TEST(NdiCommand, FormatsBothForms) {
  EXPECT_EQ(format_command("INIT", "", CommandForm::kCrc), "INIT:E3A5\r");
  EXPECT_EQ(format_command("TX", "0001", CommandForm::kCrc), "TX:0001031A\r");
  EXPECT_EQ(format_command("PINIT", "0A", CommandForm::kCrc), "PINIT:0AD5EB\r");
  EXPECT_EQ(format_command("PENA", "0AD", CommandForm::kCrc), "PENA:0ADAD1E\r");
  EXPECT_EQ(format_command("COMM", "50000", CommandForm::kCrc), "COMM:500000048\r");
  EXPECT_EQ(format_command("TX", "0001", CommandForm::kPlain), "TX 0001\r");
  EXPECT_EQ(format_command("INIT", "", CommandForm::kPlain), "INIT \r");
}

TEST(NdiCommand, ParsesAsTheDeviceWould) {
  auto p = parse_command("TX:0001031A");
  ASSERT_TRUE(p.command);
  EXPECT_EQ(p.command->name, "TX");
  EXPECT_EQ(p.command->params, "0001");
  EXPECT_TRUE(p.command->had_crc);

  p = parse_command("PENA 0AD");
  ASSERT_TRUE(p.command);
  EXPECT_EQ(p.command->name, "PENA");
  EXPECT_EQ(p.command->params, "0AD");
  EXPECT_FALSE(p.command->had_crc);

  p = parse_command("INIT ");
  ASSERT_TRUE(p.command);
  EXPECT_EQ(p.command->params, "");

  EXPECT_EQ(parse_command("TX:0001031B").error, error::kBadCommandCrc);
  EXPECT_EQ(parse_command("TX:0001XYZW").error, error::kBadCommandCrc);
  EXPECT_EQ(parse_command("INIT:").error, error::kCommandTooShort);
  EXPECT_EQ(parse_command("INIT").error, error::kInvalidCommand);  // no separator
  EXPECT_EQ(parse_command("tx 0001").error, error::kInvalidCommand);
  EXPECT_EQ(parse_command("").error, error::kInvalidCommand);
  EXPECT_EQ(parse_command(std::string(2000, 'A')).error, error::kCommandTooLong);
  EXPECT_EQ(parse_command("TX \x01").error, error::kInvalidCommand);
}

// ---- framing ---------------------------------------------------------------------------

TEST(NdiFramer, ClassifiesReplies) {
  ReplyFramer f;
  const std::string wire = "OKAYA896\r" + encode_text_reply("ERROR0C") + "RESETBE6F\r" +
                           encode_text_reply("WARNING03") + encode_text_reply("020A0310B031");
  f.push(reinterpret_cast<const std::uint8_t*>(wire.data()), wire.size());
  const Framed got = frame_all(f);
  ASSERT_EQ(got.replies.size(), 5u);
  EXPECT_TRUE(got.drops.empty());
  EXPECT_EQ(got.replies[0].kind, ReplyKind::kOkay);
  EXPECT_EQ(got.replies[1].kind, ReplyKind::kError);
  EXPECT_EQ(got.replies[1].code, 0x0C);
  EXPECT_EQ(got.replies[2].kind, ReplyKind::kReset);
  EXPECT_EQ(got.replies[3].kind, ReplyKind::kWarning);
  EXPECT_EQ(got.replies[3].code, 0x03);
  EXPECT_EQ(got.replies[4].kind, ReplyKind::kText);
  EXPECT_EQ(got.replies[4].text, "020A0310B031");
  EXPECT_EQ(f.pending(), 0u);
}

TEST(NdiFramer, ReassemblesBytesSplitAcrossReads) {
  const std::string wire = encode_text_reply(encode_tx(sample_data()));
  const auto bin = encode_binary_reply(encode_bx_body(sample_data()));
  std::vector<std::uint8_t> all(wire.begin(), wire.end());
  all.insert(all.end(), bin.begin(), bin.end());
  all.insert(all.end(), {'O', 'K', 'A', 'Y', 'A', '8', '9', '6', '\r'});
  for (std::size_t chunk : {1u, 2u, 3u, 7u, 64u}) {
    ReplyFramer f;
    Framed got;
    for (std::size_t i = 0; i < all.size(); i += chunk) {
      f.push(all.data() + i, std::min(chunk, all.size() - i));
      const Framed part = frame_all(f);
      got.replies.insert(got.replies.end(), part.replies.begin(), part.replies.end());
      got.drops.insert(got.drops.end(), part.drops.begin(), part.drops.end());
    }
    ASSERT_EQ(got.replies.size(), 3u) << "chunk " << chunk;
    EXPECT_TRUE(got.drops.empty());
    EXPECT_EQ(got.replies[0].kind, ReplyKind::kText);
    EXPECT_EQ(got.replies[1].kind, ReplyKind::kBinary);
    EXPECT_EQ(got.replies[1].body, encode_bx_body(sample_data()));
    EXPECT_EQ(got.replies[2].kind, ReplyKind::kOkay);
  }
}

TEST(NdiFramer, DropsGarbledFramesAndRecovers) {
  ReplyFramer f;
  std::string bad = encode_text_reply("OKAY");
  bad[1] ^= 0x01;  // "OJAY": CRC mismatch
  const std::string wire = bad + "xy\r" + "OKAYZZZZ\r" + encode_text_reply("OKAY");
  f.push(reinterpret_cast<const std::uint8_t*>(wire.data()), wire.size());
  const Framed got = frame_all(f);
  ASSERT_EQ(got.drops.size(), 3u);
  EXPECT_EQ(got.drops[0], DropReason::kBadCrc);
  EXPECT_EQ(got.drops[1], DropReason::kMalformed);  // too short for a CRC
  EXPECT_EQ(got.drops[2], DropReason::kMalformed);  // CRC not hex
  ASSERT_EQ(got.replies.size(), 1u);
  EXPECT_EQ(got.replies[0].kind, ReplyKind::kOkay);
}

TEST(NdiFramer, DropsBadBinaryFramesAndResynchronises) {
  auto body = encode_bx_body(sample_data());
  auto good = encode_binary_reply(body);
  auto bad_body = good;
  bad_body[10] ^= 0x40;
  auto bad_header = good;
  bad_header[2] ^= 0x01;  // length corrupted: header CRC catches it
  ReplyFramer f;
  f.push(bad_body.data(), bad_body.size());
  Framed got = frame_all(f);
  ASSERT_EQ(got.drops.size(), 1u);
  EXPECT_EQ(got.drops[0], DropReason::kBadCrc);
  EXPECT_TRUE(got.replies.empty());

  f.clear();
  f.push(bad_header.data(), bad_header.size());
  got = frame_all(f);
  ASSERT_GE(got.drops.size(), 1u);
  EXPECT_EQ(got.drops[0], DropReason::kBadCrc);
  f.clear();  // what the driver does before the next command
  f.push(good.data(), good.size());
  got = frame_all(f);
  ASSERT_EQ(got.replies.size(), 1u);
  EXPECT_EQ(got.replies[0].body, body);
}

TEST(NdiFramer, SkipsLineNoiseAndBoundsFrameLength) {
  ReplyFramer f(64);
  const std::vector<std::uint8_t> noise = {0x00, 0xFF, 0x0A, 0xC4, 0x00};
  f.push(noise.data(), noise.size());
  const auto ok = bytes("RESETBE6F\r");
  f.push(ok.data(), ok.size());
  Framed got = frame_all(f);
  ASSERT_EQ(got.replies.size(), 1u);
  EXPECT_EQ(got.replies[0].kind, ReplyKind::kReset);
  EXPECT_EQ(f.skipped_bytes(), noise.size());

  const std::string endless(100, 'A');
  f.push(reinterpret_cast<const std::uint8_t*>(endless.data()), endless.size());
  got = frame_all(f);
  ASSERT_EQ(got.drops.size(), 1u);
  EXPECT_EQ(got.drops[0], DropReason::kOverflow);
  EXPECT_EQ(f.pending(), 0u);
}

TEST(NdiFramer, RandomBytesNeverCrashOrPassAsTracking) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> byte(0, 255);
  ReplyFramer f(512);
  std::size_t decoded = 0;
  for (int i = 0; i < 20000; ++i) {
    std::uint8_t b = static_cast<std::uint8_t>(byte(rng));
    if (i % 37 == 0) b = '\r';
    f.push(&b, 1);
    Reply r;
    DropReason why;
    if (f.next(&r, &why) == ReplyFramer::Result::kReply) {
      TrackingData d;
      if (decode_tx(r.text, &d) || decode_bx(r.body, &d)) ++decoded;
    }
  }
  EXPECT_EQ(decoded, 0u);
}

// ---- TX --------------------------------------------------------------------------------

TEST(NdiTx, EncodesTheDocumentedLayout) {
  TrackingData d;
  ToolFrame a;
  a.handle = 0x0A;
  a.status = ToolStatus::kValid;
  a.rotation = {1.0, 0.0, 0.0, 0.0};
  a.position_mm[0] = 12.34;
  a.position_mm[1] = -56.78;
  a.position_mm[2] = -150.0;
  a.rms_error = 0.0123;
  a.port_status = 0x31;
  a.frame_number = 0x1F;
  d.tools = {a};
  EXPECT_EQ(encode_tx(d),
            "01"
            "0A"
            "+10000+00000+00000+00000"
            "+001234-005678-015000"
            "+00123"
            "00000031"
            "0000001F"
            "\n"
            "0000");
  d.tools[0].status = ToolStatus::kMissing;
  d.tools[0].port_status = 0x71;
  EXPECT_EQ(encode_tx(d), "010AMISSING000000710000001F\n0000");
}

TEST(NdiTx, RoundTripsValidMissingDisabledAndNegatives) {
  const TrackingData in = sample_data();
  TrackingData out;
  std::string why;
  ASSERT_TRUE(decode_tx(encode_tx(in), &out, &why)) << why;
  ASSERT_EQ(out.tools.size(), 3u);
  EXPECT_EQ(out.system_status, 0x0020);
  const ToolFrame& a = out.tools[0];
  EXPECT_EQ(a.handle, 0x0A);
  EXPECT_EQ(a.status, ToolStatus::kValid);
  EXPECT_DOUBLE_EQ(a.rotation.w, 0.7071);
  EXPECT_DOUBLE_EQ(a.rotation.x, -0.7071);
  EXPECT_DOUBLE_EQ(a.position_mm[0], 12.34);
  EXPECT_DOUBLE_EQ(a.position_mm[1], -56.78);
  EXPECT_DOUBLE_EQ(a.position_mm[2], -150.0);
  EXPECT_DOUBLE_EQ(a.rms_error, 0.0123);
  EXPECT_EQ(a.port_status, 0x31u);
  EXPECT_EQ(a.frame_number, 0x1Fu);
  EXPECT_FALSE(a.out_of_volume());
  const ToolFrame& b = out.tools[1];
  EXPECT_EQ(b.status, ToolStatus::kMissing);
  EXPECT_TRUE(b.out_of_volume());
  EXPECT_EQ(b.frame_number, 0xDEADBEEFu);
  EXPECT_TRUE(std::isnan(b.position_mm[0]));
  EXPECT_EQ(out.tools[2].status, ToolStatus::kDisabled);
}

TEST(NdiTx, QuantisesAndClampsOnEncode) {
  TrackingData d;
  ToolFrame a;
  a.handle = 1;
  a.status = ToolStatus::kValid;
  a.rotation = {0.123456, -0.000049, 12.0, -0.99996};
  a.position_mm[0] = 1.23456;
  a.position_mm[1] = -0.004;
  a.position_mm[2] = 123456.0;
  d.tools = {a};
  TrackingData out;
  ASSERT_TRUE(decode_tx(encode_tx(d), &out));
  EXPECT_DOUBLE_EQ(out.tools[0].rotation.w, 0.1235);
  EXPECT_DOUBLE_EQ(out.tools[0].rotation.x, 0.0);
  EXPECT_DOUBLE_EQ(out.tools[0].rotation.y, 9.9999);  // field limit
  EXPECT_DOUBLE_EQ(out.tools[0].rotation.z, -1.0);
  EXPECT_DOUBLE_EQ(out.tools[0].position_mm[0], 1.23);
  EXPECT_DOUBLE_EQ(out.tools[0].position_mm[1], 0.0);
  EXPECT_DOUBLE_EQ(out.tools[0].position_mm[2], 9999.99);
  // A non-finite pose is never sent as a transform.
  d.tools[0].position_mm[0] = std::nan("");
  ASSERT_TRUE(decode_tx(encode_tx(d), &out));
  EXPECT_EQ(out.tools[0].status, ToolStatus::kMissing);
}

TEST(NdiTx, AcceptsUnoccupiedAndRejectsMalformedText) {
  TrackingData out;
  ASSERT_TRUE(decode_tx("010BUNOCCUPIED\n0080", &out));
  EXPECT_EQ(out.tools[0].status, ToolStatus::kUnoccupied);
  EXPECT_EQ(out.system_status, 0x0080);

  const std::string good = encode_tx(sample_data());
  ASSERT_TRUE(decode_tx(good, &out));
  std::string why;
  EXPECT_FALSE(decode_tx(good.substr(0, good.size() - 1), &out, &why));  // truncated
  EXPECT_FALSE(why.empty());
  EXPECT_FALSE(decode_tx(good + "0", &out));  // trailing
  std::string no_lf = good;
  no_lf[no_lf.find('\n')] = 'X';
  EXPECT_FALSE(decode_tx(no_lf, &out));
  std::string bad_sign = good;
  bad_sign[4] = '*';
  EXPECT_FALSE(decode_tx(bad_sign, &out));
  std::string bad_digit = good;
  bad_digit[6] = 'A';
  EXPECT_FALSE(decode_tx(bad_digit, &out));
  std::string count = good;
  count[1] = '4';  // says 4 handles, carries 3
  EXPECT_FALSE(decode_tx(count, &out));
  EXPECT_FALSE(decode_tx("", &out));
  EXPECT_FALSE(decode_tx("OKAY", &out));

  // Every single-character corruption is either rejected or decodes to a sane structure.
  std::mt19937 rng(3);
  for (int i = 0; i < 5000; ++i) {
    std::string s = good;
    s[rng() % s.size()] = static_cast<char>(rng() % 256);
    if (decode_tx(s, &out)) {
      EXPECT_LE(out.tools.size(), 3u);
    }
  }
}

// ---- BX --------------------------------------------------------------------------------

TEST(NdiBx, EncodesTheDocumentedLayout) {
  const auto body = encode_bx_body(sample_data());
  // count, [handle, status, 8 floats, status, frame], [handle, status, status, frame],
  // [handle, status], system status
  ASSERT_EQ(body.size(), 1u + (2 + 32 + 8) + (2 + 8) + 2 + 2);
  EXPECT_EQ(body[0], 3);
  EXPECT_EQ(body[1], 0x0A);
  EXPECT_EQ(body[2], 0x01);
  EXPECT_EQ(body[43], 0x0B);
  EXPECT_EQ(body[44], 0x02);
  EXPECT_EQ(body[45], 0x71);  // port status, little endian
  EXPECT_EQ(body[49], 0xEF);  // frame 0xDEADBEEF, little endian
  EXPECT_EQ(body[53], 0x0C);
  EXPECT_EQ(body[54], 0x04);
  EXPECT_EQ(body[55], 0x20);
  EXPECT_EQ(body[56], 0x00);
  const auto wire = encode_binary_reply(body);
  EXPECT_EQ(wire[0], 0xC4);
  EXPECT_EQ(wire[1], 0xA5);
  EXPECT_EQ(wire[2] | (wire[3] << 8), static_cast<int>(body.size()));
  EXPECT_EQ(wire.size(), body.size() + 8);
  EXPECT_EQ(crc16(wire.data(), 6), 0);  // header + its CRC: zero residue
  EXPECT_EQ(crc16(wire.data(), wire.size()), 0);
}

TEST(NdiBx, RoundTripsAndRejectsMalformedBodies) {
  const auto body = encode_bx_body(sample_data());
  TrackingData out;
  std::string why;
  ASSERT_TRUE(decode_bx(body, &out, &why)) << why;
  ASSERT_EQ(out.tools.size(), 3u);
  EXPECT_EQ(out.tools[0].status, ToolStatus::kValid);
  EXPECT_NEAR(out.tools[0].rotation.w, 0.7071, 1e-6);
  EXPECT_NEAR(out.tools[0].position_mm[1], -56.78, 1e-4);
  EXPECT_EQ(out.tools[0].frame_number, 0x1Fu);
  EXPECT_EQ(out.tools[1].status, ToolStatus::kMissing);
  EXPECT_EQ(out.tools[1].port_status, 0x71u);
  EXPECT_EQ(out.tools[2].status, ToolStatus::kDisabled);
  EXPECT_EQ(out.system_status, 0x0020);

  for (std::size_t cut = 0; cut < body.size(); ++cut) {
    std::vector<std::uint8_t> t(body.begin(), body.begin() + static_cast<long>(cut));
    EXPECT_FALSE(decode_bx(t, &out)) << "cut " << cut;
  }
  auto extra = body;
  extra.push_back(0);
  EXPECT_FALSE(decode_bx(extra, &out));
  auto bad_status = body;
  bad_status[2] = 0x08;
  EXPECT_FALSE(decode_bx(bad_status, &out));
}

// ---- PHSR, COMM, 5-DOF -----------------------------------------------------------------

TEST(NdiPhsr, RoundTrip) {
  const std::vector<PortHandleInfo> in = {{0x0A, 0x031}, {0x0B, 0x001}};
  EXPECT_EQ(encode_phsr(in), "020A0310B001");
  std::vector<PortHandleInfo> out;
  ASSERT_TRUE(decode_phsr("020A0310B001", &out));
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[1].handle, 0x0B);
  EXPECT_EQ(out[0].status, 0x031u);
  ASSERT_TRUE(decode_phsr("00", &out));
  EXPECT_TRUE(out.empty());
  EXPECT_FALSE(decode_phsr("020A031", &out));
  EXPECT_FALSE(decode_phsr("010A0311", &out));
}

TEST(NdiComm, BaudCodes) {
  EXPECT_EQ(comm_params_8n1(115200), "50000");
  EXPECT_EQ(comm_params_8n1(9600), "00000");
  EXPECT_EQ(comm_params_8n1(230400), "A0000");
  EXPECT_EQ(comm_params_8n1(12345), "");
  for (int b : {9600, 14400, 19200, 38400, 57600, 115200, 921600, 1228739, 230400})
    EXPECT_EQ(comm_baud_rate(*comm_baud_code(b)), b);
  EXPECT_FALSE(comm_baud_rate('9'));
}

TEST(Ndi5Dof, QuaternionFromAxisHasNoRollAndMapsZToAxis) {
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < 1000; ++i) {
    double a[3] = {n(rng), n(rng), n(rng)};
    const double norm = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
    const Quaternion q = quaternion_from_axis(a[0], a[1], a[2]);
    EXPECT_EQ(q.z, 0.0);
    EXPECT_NEAR(q.w * q.w + q.x * q.x + q.y * q.y, 1.0, 1e-12);
    EXPECT_GE(q.w, 0.0);
    double back[3];
    axis_from_quaternion(q, back);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(back[k], a[k] / norm, 1e-12);
  }
  const Quaternion down = quaternion_from_axis(0, 0, -2);
  EXPECT_EQ(down.x, 1.0);
  double back[3];
  axis_from_quaternion(down, back);
  EXPECT_NEAR(back[2], -1.0, 1e-12);
  const Quaternion id = quaternion_from_axis(0, 0, 0);
  EXPECT_EQ(id.w, 1.0);
}
