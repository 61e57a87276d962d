#pragma once
// ATI Net F/T wire formats (no sockets, no DDS): shared by the force_observer's client and the
// foam bench's emulator.
//
// RDT (Raw Data Transfer), UDP port 49152 on the device:
//   request, 8 bytes, big-endian: uint16 command_header = 0x1234, uint16 command,
//                                 uint32 sample_count (0 = stream until stopped)
//   commands: 0x0000 stop, 0x0002 start real-time streaming, 0x0003 start buffered streaming,
//             0x0004 start multi-unit streaming, 0x0041 reset threshold latch,
//             0x0042 set software bias (the device subtracts the current reading from now on)
//   record, 36 bytes, big-endian: uint32 rdt_sequence (1, 2, ... per stream request),
//             uint32 ft_sequence (internal sample counter, never reset by a request),
//             uint32 status (0 = healthy), int32 Fx Fy Fz Tx Ty Tz (counts)
// Calibration, TCP port 49151 ("TCP interface" of the Net F/T manual): the 20-byte
//   READCALINFO command (byte 0 = 1, 19 zero bytes) is answered with 24 bytes, big-endian:
//   uint16 header 0x1234, uint8 forceUnits, uint8 torqueUnits, uint32 countsPerForce,
//   uint32 countsPerTorque, uint16 scaleFactors[6]. Unit codes: force 2 = N, torque 3 = N*m.
//   This is the mechanism pliant uses to read counts per unit (the device also serves them in
//   netftapi2.xml over HTTP; one mechanism is enough and the TCP one needs no XML parser).
//
// Decoders never throw on bad input: they return false and say why (the caller counts it).
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

namespace pliant::netft {

constexpr std::uint16_t kCommandHeader = 0x1234;
constexpr std::size_t kRequestSize = 8;
constexpr std::size_t kRecordSize = 36;
constexpr std::size_t kCalInfoCommandSize = 20;
constexpr std::size_t kCalInfoResponseSize = 24;
constexpr std::uint16_t kDefaultRdtPort = 49152;
constexpr std::uint16_t kDefaultTcpPort = 49151;
constexpr std::uint8_t kReadCalInfo = 1;
constexpr std::uint8_t kForceUnitNewton = 2;
constexpr std::uint8_t kTorqueUnitNewtonMetre = 3;

enum class Command : std::uint16_t {
  kStop = 0x0000,
  kStartRealtime = 0x0002,
  kStartBuffered = 0x0003,
  kStartMultiUnit = 0x0004,
  kResetThresholdLatch = 0x0041,
  kSetSoftwareBias = 0x0042,
};
/// True for the command codes above.
bool is_known_command(std::uint16_t code);
const char* to_string(Command c);

struct Request {
  Command command = Command::kStop;
  std::uint32_t sample_count = 0;  // 0: stream until a stop
};

struct Record {
  std::uint32_t rdt_sequence = 0;
  std::uint32_t ft_sequence = 0;
  std::uint32_t status = 0;
  std::array<std::int32_t, 6> counts{};  // Fx Fy Fz Tx Ty Tz
};

struct Calibration {
  std::uint8_t force_units = kForceUnitNewton;
  std::uint8_t torque_units = kTorqueUnitNewtonMetre;
  std::uint32_t counts_per_force = 1000000;   // counts per N
  std::uint32_t counts_per_torque = 1000000;  // counts per N*m
  std::array<std::uint16_t, 6> scale_factors{{1, 1, 1, 1, 1, 1}};
  /// False (with why) unless both counts are > 0 and the units are N and N*m (the only ones
  /// this code converts; a device set to other units is refused, not silently mis-scaled).
  bool IsValid(std::string* why = nullptr) const;
};

std::array<std::uint8_t, kRequestSize> encode_request(const Request& r);
/// False with a reason for a wrong size, header or unknown command.
bool decode_request(const std::uint8_t* data, std::size_t size, Request* out, std::string* why = nullptr);

std::array<std::uint8_t, kRecordSize> encode_record(const Record& r);
/// False with a reason unless size == 36 (the device sends one record per datagram here).
bool decode_record(const std::uint8_t* data, std::size_t size, Record* out, std::string* why = nullptr);

std::array<std::uint8_t, kCalInfoCommandSize> encode_calinfo_command();
/// True for a 20-byte READCALINFO command.
bool is_calinfo_command(const std::uint8_t* data, std::size_t size);
std::array<std::uint8_t, kCalInfoResponseSize> encode_calinfo_response(const Calibration& c);
bool decode_calinfo_response(const std::uint8_t* data, std::size_t size, Calibration* out, std::string* why = nullptr);

/// Counts <-> SI with the calibration (N, N*m). to_counts rounds to nearest and saturates at
/// the int32 range (a saturated axis is what the device reports at overload).
std::array<double, 6> to_si(const std::array<std::int32_t, 6>& counts, const Calibration& c);
std::array<std::int32_t, 6> to_counts(const std::array<double, 6>& si, const Calibration& c);

/// Wrap-aware sequence difference b - a for uint32 counters (1 = consecutive).
inline std::int64_t sequence_step(std::uint32_t a, std::uint32_t b) {
  return static_cast<std::int64_t>(static_cast<std::int32_t>(b - a));
}

}  // namespace pliant::netft
