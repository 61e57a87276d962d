#include "sensing/magnetic_tracker/ndi_protocol.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

namespace pliant::ndi {

namespace {

// Floats go on the wire as IEEE-754 single precision; anything else would need conversion.
static_assert(std::numeric_limits<float>::is_iec559, "BX needs IEEE-754 floats");

constexpr std::uint8_t kBxStart0 = 0xC4;  // 0xA5C4 written little endian
constexpr std::uint8_t kBxStart1 = 0xA5;
constexpr std::size_t kBxHeader = 6;

std::uint16_t crc_table_entry(std::uint8_t index) {
  std::uint16_t c = index;
  for (int k = 0; k < 8; ++k) c = (c & 1) ? static_cast<std::uint16_t>((c >> 1) ^ 0xA001) : (c >> 1);
  return c;
}

struct CrcTable {
  std::uint16_t t[256];
  CrcTable() {
    for (int i = 0; i < 256; ++i) t[i] = crc_table_entry(static_cast<std::uint8_t>(i));
  }
};
const CrcTable& crc_table() {
  static const CrcTable table;
  return table;
}

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

bool parse_hex(std::string_view s, std::uint32_t* out) {
  if (s.empty() || s.size() > 8) return false;
  std::uint32_t v = 0;
  for (char c : s) {
    const int d = hex_value(c);
    if (d < 0) return false;
    v = (v << 4) | static_cast<std::uint32_t>(d);
  }
  *out = v;
  return true;
}

bool is_upper_alnum(char c) { return (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9'); }

void put_hex(std::string* s, std::uint32_t v, int width) {
  static const char* digits = "0123456789ABCDEF";
  for (int i = width - 1; i >= 0; --i) s->push_back(digits[(v >> (4 * i)) & 0xF]);
}

// Sign + (width - 1) digits of round(value * scale), clamped to the field's range.
void put_signed(std::string* s, double value, double scale, int width) {
  double max = 1.0;
  for (int i = 1; i < width; ++i) max *= 10.0;
  max -= 1.0;
  double scaled = std::nearbyint(value * scale);
  scaled = std::clamp(scaled, -max, max);
  const long long n = static_cast<long long>(scaled);
  s->push_back(n < 0 ? '-' : '+');
  char digits[24];
  std::snprintf(digits, sizeof digits, "%0*lld", width - 1, n < 0 ? -n : n);
  s->append(digits);
}

// Cursor over a reply text with strict fixed-width field readers.
class TextCursor {
 public:
  explicit TextCursor(std::string_view s) : s_(s) {}
  std::size_t pos() const { return pos_; }
  bool at_end() const { return pos_ == s_.size(); }
  bool starts_with(std::string_view w) const { return s_.substr(pos_, w.size()) == w; }
  void skip(std::size_t n) { pos_ += n; }
  bool hex(int width, std::uint32_t* v) {
    if (s_.size() - pos_ < static_cast<std::size_t>(width)) return false;
    if (!parse_hex(s_.substr(pos_, width), v)) return false;
    pos_ += width;
    return true;
  }
  bool signed_field(int width, double scale, double* v) {
    if (s_.size() - pos_ < static_cast<std::size_t>(width)) return false;
    const char sign = s_[pos_];
    if (sign != '+' && sign != '-') return false;
    long long n = 0;
    for (int i = 1; i < width; ++i) {
      const char c = s_[pos_ + i];
      if (c < '0' || c > '9') return false;
      n = n * 10 + (c - '0');
    }
    *v = (sign == '-' ? -static_cast<double>(n) : static_cast<double>(n)) / scale;
    pos_ += width;
    return true;
  }
  bool literal(char c) {
    if (pos_ >= s_.size() || s_[pos_] != c) return false;
    ++pos_;
    return true;
  }

 private:
  std::string_view s_;
  std::size_t pos_ = 0;
};

bool fail(std::string* why, std::string msg) {
  if (why) *why = std::move(msg);
  return false;
}

std::string at(const char* what, std::size_t pos) {
  return std::string(what) + " at offset " + std::to_string(pos);
}

void set_pose_nan(ToolFrame* f) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  f->rotation = {nan, nan, nan, nan};
  f->position_mm[0] = f->position_mm[1] = f->position_mm[2] = nan;
  f->rms_error = nan;
}

bool frame_is_finite(const ToolFrame& f) {
  const double v[] = {f.rotation.w,    f.rotation.x,    f.rotation.y,    f.rotation.z,
                      f.position_mm[0], f.position_mm[1], f.position_mm[2], f.rms_error};
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

void put_u16(std::vector<std::uint8_t>* b, std::uint16_t v) {
  b->push_back(static_cast<std::uint8_t>(v & 0xFF));
  b->push_back(static_cast<std::uint8_t>(v >> 8));
}
void put_u32(std::vector<std::uint8_t>* b, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b->push_back(static_cast<std::uint8_t>((v >> (8 * i)) & 0xFF));
}
void put_f32(std::vector<std::uint8_t>* b, double v) {
  const float f = static_cast<float>(v);
  std::uint32_t u;
  std::memcpy(&u, &f, 4);
  put_u32(b, u);
}
std::uint16_t get_u16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
std::uint32_t get_u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}
double get_f32(const std::uint8_t* p) {
  const std::uint32_t u = get_u32(p);
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}

constexpr std::uint8_t kBxValid = 0x01;
constexpr std::uint8_t kBxMissing = 0x02;
constexpr std::uint8_t kBxDisabled = 0x04;

}  // namespace

// ---------------------------------------------------------------------------------------

std::uint16_t crc16(const std::uint8_t* data, std::size_t n, std::uint16_t crc) {
  const auto& t = crc_table().t;
  for (std::size_t i = 0; i < n; ++i) crc = static_cast<std::uint16_t>((crc >> 8) ^ t[(crc ^ data[i]) & 0xFF]);
  return crc;
}

std::uint16_t crc16(std::string_view text, std::uint16_t crc) {
  return crc16(reinterpret_cast<const std::uint8_t*>(text.data()), text.size(), crc);
}

std::string crc16_hex(std::string_view text) {
  std::string s;
  put_hex(&s, crc16(text), 4);
  return s;
}

const char* error_description(int code) {
  switch (code) {
    case 0x01: return "Invalid command";
    case 0x02: return "Command too long";
    case 0x03: return "Command too short";
    case 0x04: return "Invalid CRC calculated for command";
    case 0x05: return "Time-out on command execution";
    case 0x06: return "Unable to set up new communication parameters";
    case 0x07: return "Incorrect number of command parameters";
    case 0x08: return "Invalid port handle selected";
    case 0x09: return "Invalid tracking priority selected (must be S, D or B)";
    case 0x0A: return "Invalid LED selected";
    case 0x0B: return "Invalid LED state selected";
    case 0x0C: return "Command is invalid while in the current mode";
    case 0x0D: return "No tool assigned to the selected port handle";
    case 0x0E: return "Selected port handle not initialized";
    case 0x0F: return "Selected port handle not enabled";
    case 0x10: return "System not initialized";
    case 0x11: return "Unable to stop tracking";
    case 0x12: return "Unable to start tracking";
    case 0x13: return "Unable to initialize Tool-in-Port";
    case 0x14: return "Invalid Position Sensor or Field Generator characterization parameters";
    case 0x15: return "Unable to initialize the Measurement System";
    case 0x19: return "Unable to read device's firmware version information";
    case 0x1A: return "Internal Measurement System error";
    case 0x1E: return "Unable to read SROM data";
    case 0x23: return "Command parameter out of range";
    case 0x28: return "SCU hardware has changed state";
    case 0x2A: return "No memory available for dynamic allocation";
    case 0x2B: return "Requested handle has not been allocated";
    case 0x2C: return "Requested handle has become unoccupied";
    case 0x2D: return "All handles have been allocated";
    case 0x2E: return "Invalid port description";
    case 0x2F: return "Requested port already assigned to a port handle";
    case 0x30: return "Invalid input or output state";
    default: return "Unrecognised error code";
  }
}

// ---------------------------------------------------------------------------------------

std::string format_command(std::string_view name, std::string_view params, CommandForm form) {
  std::string s(name);
  if (form == CommandForm::kCrc) {
    s.push_back(':');
    s.append(params);
    s.append(crc16_hex(s));
  } else {
    // The space is required even without parameters ("INIT \r"): it is what tells the
    // device that no CRC follows.
    s.push_back(' ');
    s.append(params);
  }
  s.push_back('\r');
  return s;
}

CommandParse parse_command(std::string_view line) {
  CommandParse r;
  if (line.size() > kMaxCommandLength) {
    r.error = error::kCommandTooLong;
    return r;
  }
  std::size_t i = 0;
  while (i < line.size() && is_upper_alnum(line[i])) ++i;
  if (i == 0 || i == line.size() || (line[i] != ':' && line[i] != ' ')) {
    r.error = error::kInvalidCommand;
    return r;
  }
  Command c;
  c.name = std::string(line.substr(0, i));
  std::string_view rest = line.substr(i + 1);
  if (line[i] == ':') {
    if (rest.size() < 4) {
      r.error = error::kCommandTooShort;
      return r;
    }
    std::uint32_t sent = 0;
    if (!parse_hex(rest.substr(rest.size() - 4), &sent) ||
        sent != crc16(line.substr(0, line.size() - 4))) {
      r.error = error::kBadCommandCrc;
      return r;
    }
    c.params = std::string(rest.substr(0, rest.size() - 4));
    c.had_crc = true;
  } else {
    c.params = std::string(rest);
  }
  for (char ch : c.params) {
    if (ch < 0x20 || ch > 0x7E) {
      r.error = error::kInvalidCommand;
      return r;
    }
  }
  r.command = std::move(c);
  return r;
}

// ---------------------------------------------------------------------------------------

std::string encode_text_reply(std::string_view text) {
  std::string s(text);
  s.append(crc16_hex(text));
  s.push_back('\r');
  return s;
}

std::vector<std::uint8_t> encode_binary_reply(const std::vector<std::uint8_t>& body) {
  std::vector<std::uint8_t> out;
  out.reserve(body.size() + kBxHeader + 2);
  out.push_back(kBxStart0);
  out.push_back(kBxStart1);
  put_u16(&out, static_cast<std::uint16_t>(body.size()));
  put_u16(&out, crc16(out.data(), 4));
  out.insert(out.end(), body.begin(), body.end());
  put_u16(&out, crc16(body.data(), body.size()));
  return out;
}

const char* drop_reason_name(DropReason r) {
  switch (r) {
    case DropReason::kBadCrc: return "bad CRC";
    case DropReason::kMalformed: return "malformed";
    case DropReason::kOverflow: return "overflow";
  }
  return "?";
}

ReplyFramer::ReplyFramer(std::size_t max_frame) : max_frame_(std::max<std::size_t>(max_frame, 16)) {}

void ReplyFramer::push(const std::uint8_t* data, std::size_t n) {
  buf_.insert(buf_.end(), data, data + n);
}

std::size_t ReplyFramer::clear() {
  const std::size_t n = buf_.size();
  buf_.clear();
  return n;
}

ReplyFramer::Result ReplyFramer::next(Reply* reply, DropReason* why) {
  auto consume = [this](std::size_t n) { buf_.erase(buf_.begin(), buf_.begin() + static_cast<long>(n)); };

  // Skip inter-frame noise. A text reply always starts with a printable character.
  std::size_t skip = 0;
  while (skip < buf_.size()) {
    const std::uint8_t b = buf_[skip];
    if (b == kBxStart0) {
      if (skip + 1 >= buf_.size() || buf_[skip + 1] == kBxStart1) break;
    } else if (b >= 0x20 && b <= 0x7E) {
      break;
    }
    ++skip;
  }
  if (skip) {
    skipped_ += skip;
    consume(skip);
  }
  if (buf_.empty()) return Result::kNone;

  if (buf_[0] == kBxStart0) {
    if (buf_.size() < kBxHeader) return Result::kNone;
    const std::uint16_t len = get_u16(&buf_[2]);
    if (get_u16(&buf_[4]) != crc16(buf_.data(), 4)) {
      // The length cannot be trusted: drop only the start sequence and resynchronise.
      consume(2);
      *why = DropReason::kBadCrc;
      return Result::kDropped;
    }
    if (len + kBxHeader + 2 > max_frame_) {
      consume(2);
      *why = DropReason::kMalformed;
      return Result::kDropped;
    }
    const std::size_t total = kBxHeader + len + 2;
    if (buf_.size() < total) return Result::kNone;
    const std::uint8_t* body = buf_.data() + kBxHeader;
    if (get_u16(body + len) != crc16(body, len)) {
      consume(total);
      *why = DropReason::kBadCrc;
      return Result::kDropped;
    }
    reply->kind = ReplyKind::kBinary;
    reply->text.clear();
    reply->code = 0;
    reply->body.assign(body, body + len);
    consume(total);
    return Result::kReply;
  }

  const auto cr = std::find(buf_.begin(), buf_.end(), static_cast<std::uint8_t>('\r'));
  if (cr == buf_.end()) {
    if (buf_.size() > max_frame_) {
      buf_.clear();
      *why = DropReason::kOverflow;
      return Result::kDropped;
    }
    return Result::kNone;
  }
  const std::size_t len = static_cast<std::size_t>(cr - buf_.begin());
  std::string line(buf_.begin(), cr);
  consume(len + 1);
  if (len < 4) {
    *why = DropReason::kMalformed;
    return Result::kDropped;
  }
  std::uint32_t sent = 0;
  const std::string_view text(line.data(), len - 4);
  if (!parse_hex(std::string_view(line).substr(len - 4), &sent)) {
    *why = DropReason::kMalformed;
    return Result::kDropped;
  }
  if (sent != crc16(text)) {
    *why = DropReason::kBadCrc;
    return Result::kDropped;
  }
  reply->body.clear();
  reply->code = 0;
  reply->text = std::string(text);
  std::uint32_t code = 0;
  if (text == "OKAY") {
    reply->kind = ReplyKind::kOkay;
  } else if (text == "RESET") {
    reply->kind = ReplyKind::kReset;
  } else if (text.size() == 7 && text.substr(0, 5) == "ERROR" && parse_hex(text.substr(5), &code)) {
    reply->kind = ReplyKind::kError;
    reply->code = static_cast<int>(code);
  } else if (text.size() == 9 && text.substr(0, 7) == "WARNING" && parse_hex(text.substr(7), &code)) {
    reply->kind = ReplyKind::kWarning;
    reply->code = static_cast<int>(code);
  } else {
    reply->kind = ReplyKind::kText;
  }
  return Result::kReply;
}

// ---------------------------------------------------------------------------------------

const char* tool_status_name(ToolStatus s) {
  switch (s) {
    case ToolStatus::kValid: return "valid";
    case ToolStatus::kMissing: return "missing";
    case ToolStatus::kDisabled: return "disabled";
    case ToolStatus::kUnoccupied: return "unoccupied";
  }
  return "?";
}

std::string encode_tx(const TrackingData& data) {
  std::string s;
  const std::size_t n = std::min<std::size_t>(data.tools.size(), 0xFF);
  s.reserve(4 + n * 72);
  put_hex(&s, static_cast<std::uint32_t>(n), 2);
  for (std::size_t i = 0; i < n; ++i) {
    const ToolFrame& f = data.tools[i];
    put_hex(&s, static_cast<std::uint32_t>(f.handle & 0xFF), 2);
    ToolStatus st = f.status;
    if (st == ToolStatus::kValid && !frame_is_finite(f)) st = ToolStatus::kMissing;
    switch (st) {
      case ToolStatus::kValid:
        put_signed(&s, f.rotation.w, 1e4, 6);
        put_signed(&s, f.rotation.x, 1e4, 6);
        put_signed(&s, f.rotation.y, 1e4, 6);
        put_signed(&s, f.rotation.z, 1e4, 6);
        for (double p : f.position_mm) put_signed(&s, p, 1e2, 7);
        put_signed(&s, f.rms_error, 1e4, 6);
        break;
      case ToolStatus::kMissing: s.append("MISSING"); break;
      case ToolStatus::kDisabled: s.append("DISABLED"); break;
      case ToolStatus::kUnoccupied: s.append("UNOCCUPIED"); break;
    }
    if (st == ToolStatus::kValid || st == ToolStatus::kMissing) {
      put_hex(&s, f.port_status, 8);
      put_hex(&s, f.frame_number, 8);
    }
    s.push_back('\n');
  }
  put_hex(&s, data.system_status, 4);
  return s;
}

bool decode_tx(std::string_view text, TrackingData* out, std::string* why) {
  TextCursor c(text);
  std::uint32_t n = 0;
  if (!c.hex(2, &n)) return fail(why, "handle count missing");
  out->tools.clear();
  out->tools.reserve(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    ToolFrame f;
    std::uint32_t h = 0;
    if (!c.hex(2, &h)) return fail(why, at("handle expected", c.pos()));
    f.handle = static_cast<int>(h);
    bool has_status = true;
    if (c.starts_with("MISSING")) {
      c.skip(7);
      f.status = ToolStatus::kMissing;
      set_pose_nan(&f);
    } else if (c.starts_with("DISABLED")) {
      c.skip(8);
      f.status = ToolStatus::kDisabled;
      set_pose_nan(&f);
      has_status = false;
    } else if (c.starts_with("UNOCCUPIED")) {
      c.skip(10);
      f.status = ToolStatus::kUnoccupied;
      set_pose_nan(&f);
      has_status = false;
    } else {
      f.status = ToolStatus::kValid;
      bool ok = c.signed_field(6, 1e4, &f.rotation.w) && c.signed_field(6, 1e4, &f.rotation.x) &&
                c.signed_field(6, 1e4, &f.rotation.y) && c.signed_field(6, 1e4, &f.rotation.z);
      for (double& p : f.position_mm) ok = ok && c.signed_field(7, 1e2, &p);
      ok = ok && c.signed_field(6, 1e4, &f.rms_error);
      if (!ok) return fail(why, at("bad transform field", c.pos()));
    }
    if (has_status) {
      if (!c.hex(8, &f.port_status)) return fail(why, at("bad port status", c.pos()));
      if (!c.hex(8, &f.frame_number)) return fail(why, at("bad frame number", c.pos()));
    } else if (!c.starts_with("\n")) {
      // Some firmware may still append status and frame to DISABLED; accept and keep them.
      if (!c.hex(8, &f.port_status) || !c.hex(8, &f.frame_number))
        return fail(why, at("bad port status", c.pos()));
    }
    if (!c.literal('\n')) return fail(why, at("LF expected", c.pos()));
    out->tools.push_back(f);
  }
  std::uint32_t sys = 0;
  if (!c.hex(4, &sys)) return fail(why, at("bad system status", c.pos()));
  if (!c.at_end()) return fail(why, at("trailing characters", c.pos()));
  out->system_status = static_cast<std::uint16_t>(sys);
  return true;
}

std::vector<std::uint8_t> encode_bx_body(const TrackingData& data) {
  std::vector<std::uint8_t> b;
  const std::size_t n = std::min<std::size_t>(data.tools.size(), 0xFF);
  b.reserve(3 + n * 42);
  b.push_back(static_cast<std::uint8_t>(n));
  for (std::size_t i = 0; i < n; ++i) {
    const ToolFrame& f = data.tools[i];
    b.push_back(static_cast<std::uint8_t>(f.handle & 0xFF));
    ToolStatus st = f.status;
    if (st == ToolStatus::kValid && !frame_is_finite(f)) st = ToolStatus::kMissing;
    if (st == ToolStatus::kDisabled || st == ToolStatus::kUnoccupied) {
      b.push_back(kBxDisabled);
      continue;
    }
    b.push_back(st == ToolStatus::kValid ? kBxValid : kBxMissing);
    if (st == ToolStatus::kValid) {
      put_f32(&b, f.rotation.w);
      put_f32(&b, f.rotation.x);
      put_f32(&b, f.rotation.y);
      put_f32(&b, f.rotation.z);
      for (double p : f.position_mm) put_f32(&b, p);
      put_f32(&b, f.rms_error);
    }
    put_u32(&b, f.port_status);
    put_u32(&b, f.frame_number);
  }
  put_u16(&b, data.system_status);
  return b;
}

bool decode_bx(const std::vector<std::uint8_t>& body, TrackingData* out, std::string* why) {
  const std::size_t size = body.size();
  std::size_t p = 0;
  if (size < 1) return fail(why, "empty BX body");
  const std::size_t n = body[p++];
  out->tools.clear();
  out->tools.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (size - p < 2) return fail(why, at("BX handle truncated", p));
    ToolFrame f;
    f.handle = body[p++];
    const std::uint8_t st = body[p++];
    if (st == kBxDisabled) {
      f.status = ToolStatus::kDisabled;
      set_pose_nan(&f);
      out->tools.push_back(f);
      continue;
    }
    if (st == kBxValid) {
      if (size - p < 32) return fail(why, at("BX transform truncated", p));
      f.status = ToolStatus::kValid;
      f.rotation.w = get_f32(&body[p]);
      f.rotation.x = get_f32(&body[p + 4]);
      f.rotation.y = get_f32(&body[p + 8]);
      f.rotation.z = get_f32(&body[p + 12]);
      for (int k = 0; k < 3; ++k) f.position_mm[k] = get_f32(&body[p + 16 + 4 * k]);
      f.rms_error = get_f32(&body[p + 28]);
      p += 32;
      if (!frame_is_finite(f)) return fail(why, at("BX transform not finite", p));
    } else if (st == kBxMissing) {
      f.status = ToolStatus::kMissing;
      set_pose_nan(&f);
    } else {
      return fail(why, at("unknown BX handle status", p - 1));
    }
    if (size - p < 8) return fail(why, at("BX status truncated", p));
    f.port_status = get_u32(&body[p]);
    f.frame_number = get_u32(&body[p + 4]);
    p += 8;
    out->tools.push_back(f);
  }
  if (size - p != 2) return fail(why, at("BX system status expected as the last 2 bytes", p));
  out->system_status = get_u16(&body[p]);
  return true;
}

// ---------------------------------------------------------------------------------------

std::string handle_hex(int handle) {
  std::string s;
  put_hex(&s, static_cast<std::uint32_t>(handle & 0xFF), 2);
  return s;
}

std::string encode_phsr(const std::vector<PortHandleInfo>& handles) {
  std::string s;
  const std::size_t n = std::min<std::size_t>(handles.size(), 0xFF);
  put_hex(&s, static_cast<std::uint32_t>(n), 2);
  for (std::size_t i = 0; i < n; ++i) {
    put_hex(&s, static_cast<std::uint32_t>(handles[i].handle & 0xFF), 2);
    put_hex(&s, handles[i].status & 0xFFF, 3);
  }
  return s;
}

bool decode_phsr(std::string_view text, std::vector<PortHandleInfo>* out, std::string* why) {
  TextCursor c(text);
  std::uint32_t n = 0;
  if (!c.hex(2, &n)) return fail(why, "PHSR handle count missing");
  out->clear();
  for (std::uint32_t i = 0; i < n; ++i) {
    std::uint32_t h = 0, st = 0;
    if (!c.hex(2, &h) || !c.hex(3, &st)) return fail(why, at("bad PHSR entry", c.pos()));
    out->push_back({static_cast<int>(h), st});
  }
  if (!c.at_end()) return fail(why, at("trailing characters in PHSR reply", c.pos()));
  return true;
}

// ---------------------------------------------------------------------------------------

std::optional<char> comm_baud_code(int baud) {
  switch (baud) {
    case 9600: return '0';
    case 14400: return '1';
    case 19200: return '2';
    case 38400: return '3';
    case 57600: return '4';
    case 115200: return '5';
    case 921600: return '6';
    case 1228739: return '7';
    case 230400: return 'A';
    default: return std::nullopt;
  }
}

std::optional<int> comm_baud_rate(char code) {
  switch (code) {
    case '0': return 9600;
    case '1': return 14400;
    case '2': return 19200;
    case '3': return 38400;
    case '4': return 57600;
    case '5': return 115200;
    case '6': return 921600;
    case '7': return 1228739;
    case 'A': return 230400;
    default: return std::nullopt;
  }
}

std::string comm_params_8n1(int baud) {
  const auto code = comm_baud_code(baud);
  if (!code) return {};
  return std::string(1, *code) + "0000";
}

// ---------------------------------------------------------------------------------------

Quaternion quaternion_from_axis(double ax, double ay, double az) {
  const double norm = std::sqrt(ax * ax + ay * ay + az * az);
  if (!(norm > 0.0) || !std::isfinite(norm)) return {};
  ax /= norm;
  ay /= norm;
  az /= norm;
  // Shortest arc from e_z to a: q = (1 + e_z.a, e_z x a) normalised, e_z x a = (-ay, ax, 0).
  const double w = 1.0 + az;
  if (w < 1e-12) return {0.0, 1.0, 0.0, 0.0};
  const double qn = std::sqrt(w * w + ay * ay + ax * ax);
  return {w / qn, -ay / qn, ax / qn, 0.0};
}

void axis_from_quaternion(const Quaternion& q, double axis[3]) {
  const double n2 = q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z;
  if (!(n2 > 0.0)) {
    axis[0] = axis[1] = 0.0;
    axis[2] = 1.0;
    return;
  }
  // Third column of the rotation matrix of q / |q|.
  double x = 2.0 * (q.x * q.z + q.w * q.y) / n2;
  double y = 2.0 * (q.y * q.z - q.w * q.x) / n2;
  double z = 1.0 - 2.0 * (q.x * q.x + q.y * q.y) / n2;
  const double n = std::sqrt(x * x + y * y + z * z);
  axis[0] = x / n;
  axis[1] = y / n;
  axis[2] = z / n;
}

}  // namespace pliant::ndi
