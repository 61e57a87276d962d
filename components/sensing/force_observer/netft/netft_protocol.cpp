#include "sensing/force_observer/netft/netft_protocol.hpp"

#include <cmath>
#include <limits>

namespace pliant::netft {

namespace {
void put16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v >> 8);
  p[1] = static_cast<std::uint8_t>(v);
}
void put32(std::uint8_t* p, std::uint32_t v) {
  p[0] = static_cast<std::uint8_t>(v >> 24);
  p[1] = static_cast<std::uint8_t>(v >> 16);
  p[2] = static_cast<std::uint8_t>(v >> 8);
  p[3] = static_cast<std::uint8_t>(v);
}
std::uint16_t get16(const std::uint8_t* p) { return static_cast<std::uint16_t>((p[0] << 8) | p[1]); }
std::uint32_t get32(const std::uint8_t* p) {
  return (static_cast<std::uint32_t>(p[0]) << 24) | (static_cast<std::uint32_t>(p[1]) << 16) |
         (static_cast<std::uint32_t>(p[2]) << 8) | static_cast<std::uint32_t>(p[3]);
}
bool fail(std::string* why, std::string text) {
  if (why) *why = std::move(text);
  return false;
}
}  // namespace

bool is_known_command(std::uint16_t code) {
  switch (code) {
    case 0x0000: case 0x0002: case 0x0003: case 0x0004: case 0x0041: case 0x0042: return true;
    default: return false;
  }
}

const char* to_string(Command c) {
  switch (c) {
    case Command::kStop: return "stop";
    case Command::kStartRealtime: return "start realtime";
    case Command::kStartBuffered: return "start buffered";
    case Command::kStartMultiUnit: return "start multi-unit";
    case Command::kResetThresholdLatch: return "reset threshold latch";
    case Command::kSetSoftwareBias: return "set software bias";
  }
  return "unknown";
}

bool Calibration::IsValid(std::string* why) const {
  if (counts_per_force == 0 || counts_per_torque == 0)
    return fail(why, "counts per force / torque must be > 0");
  if (force_units != kForceUnitNewton || torque_units != kTorqueUnitNewtonMetre)
    return fail(why, "force/torque units " + std::to_string(force_units) + "/" + std::to_string(torque_units) +
                         ": only N (2) and N*m (3) are supported");
  return true;
}

std::array<std::uint8_t, kRequestSize> encode_request(const Request& r) {
  std::array<std::uint8_t, kRequestSize> b{};
  put16(&b[0], kCommandHeader);
  put16(&b[2], static_cast<std::uint16_t>(r.command));
  put32(&b[4], r.sample_count);
  return b;
}

bool decode_request(const std::uint8_t* data, std::size_t size, Request* out, std::string* why) {
  if (size != kRequestSize) return fail(why, "RDT request of " + std::to_string(size) + " bytes (expected 8)");
  if (get16(data) != kCommandHeader) return fail(why, "RDT request header is not 0x1234");
  const std::uint16_t code = get16(data + 2);
  if (!is_known_command(code)) return fail(why, "unknown RDT command " + std::to_string(code));
  out->command = static_cast<Command>(code);
  out->sample_count = get32(data + 4);
  return true;
}

std::array<std::uint8_t, kRecordSize> encode_record(const Record& r) {
  std::array<std::uint8_t, kRecordSize> b{};
  put32(&b[0], r.rdt_sequence);
  put32(&b[4], r.ft_sequence);
  put32(&b[8], r.status);
  for (int i = 0; i < 6; ++i) put32(&b[12 + 4 * i], static_cast<std::uint32_t>(r.counts[i]));
  return b;
}

bool decode_record(const std::uint8_t* data, std::size_t size, Record* out, std::string* why) {
  if (size != kRecordSize) return fail(why, "RDT record of " + std::to_string(size) + " bytes (expected 36)");
  out->rdt_sequence = get32(data);
  out->ft_sequence = get32(data + 4);
  out->status = get32(data + 8);
  for (int i = 0; i < 6; ++i) out->counts[i] = static_cast<std::int32_t>(get32(data + 12 + 4 * i));
  return true;
}

std::array<std::uint8_t, kCalInfoCommandSize> encode_calinfo_command() {
  std::array<std::uint8_t, kCalInfoCommandSize> b{};
  b[0] = kReadCalInfo;
  return b;
}

bool is_calinfo_command(const std::uint8_t* data, std::size_t size) {
  return size == kCalInfoCommandSize && data[0] == kReadCalInfo;
}

std::array<std::uint8_t, kCalInfoResponseSize> encode_calinfo_response(const Calibration& c) {
  std::array<std::uint8_t, kCalInfoResponseSize> b{};
  put16(&b[0], kCommandHeader);
  b[2] = c.force_units;
  b[3] = c.torque_units;
  put32(&b[4], c.counts_per_force);
  put32(&b[8], c.counts_per_torque);
  for (int i = 0; i < 6; ++i) put16(&b[12 + 2 * i], c.scale_factors[i]);
  return b;
}

bool decode_calinfo_response(const std::uint8_t* data, std::size_t size, Calibration* out, std::string* why) {
  if (size != kCalInfoResponseSize)
    return fail(why, "calibration response of " + std::to_string(size) + " bytes (expected 24)");
  if (get16(data) != kCommandHeader) return fail(why, "calibration response header is not 0x1234");
  Calibration c;
  c.force_units = data[2];
  c.torque_units = data[3];
  c.counts_per_force = get32(data + 4);
  c.counts_per_torque = get32(data + 8);
  for (int i = 0; i < 6; ++i) c.scale_factors[i] = get16(data + 12 + 2 * i);
  std::string reason;
  if (!c.IsValid(&reason)) return fail(why, "calibration response: " + reason);
  *out = c;
  return true;
}

std::array<double, 6> to_si(const std::array<std::int32_t, 6>& counts, const Calibration& c) {
  std::array<double, 6> si{};
  for (int i = 0; i < 6; ++i)
    si[i] = static_cast<double>(counts[i]) / static_cast<double>(i < 3 ? c.counts_per_force : c.counts_per_torque);
  return si;
}

std::array<std::int32_t, 6> to_counts(const std::array<double, 6>& si, const Calibration& c) {
  std::array<std::int32_t, 6> out{};
  constexpr double lo = std::numeric_limits<std::int32_t>::min();
  constexpr double hi = std::numeric_limits<std::int32_t>::max();
  for (int i = 0; i < 6; ++i) {
    double v = std::round(si[i] * static_cast<double>(i < 3 ? c.counts_per_force : c.counts_per_torque));
    if (!std::isfinite(v)) v = 0.0;
    out[i] = static_cast<std::int32_t>(v < lo ? lo : (v > hi ? hi : v));
  }
  return out;
}

}  // namespace pliant::netft
