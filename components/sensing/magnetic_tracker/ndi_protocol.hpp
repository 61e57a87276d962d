#pragma once
// Wire format of the NDI Combined API (Aurora, Polaris) over a serial line: CRC, command
// formatting and parsing, reply framing, and the TX / BX tracking replies.
//
// Shared by the Aurora driver (decoding) and the Aurora emulator in hwsim/ (encoding), so
// both sides agree on every byte; nothing here does I/O, allocates threads or knows DDS.
//
// Summary of the wire format (see README.md beside this file for the full subset):
//  - Commands: "NAME:params<CRC16 as 4 hex><CR>" or "NAME params<CR>" (no CRC).
//  - Text replies: "<text><CRC16 as 4 hex><CR>", the CRC covering <text>. "OKAY", "RESET",
//    "ERRORxx", "WARNINGxx" or command data.
//  - BX replies (binary, little endian): C4 A5 <body length u16> <header CRC u16 over the
//    first 4 bytes> <body> <body CRC u16 over the body>.
//
// Units follow the device: positions in mm, quaternion components unitless, in the field
// generator frame. Converting to SI is the caller's job.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace pliant::ndi {

// ---------------------------------------------------------------------------------------
// CRC

/// CRC-16 of the Combined API: CRC-16/ARC (polynomial x^16 + x^15 + x^2 + 1, processed
/// LSB first, i.e. 0xA001 reflected; initial value 0; no final XOR). Pass a previous result
/// as `crc` to continue a running CRC. Known values: "OKAY" -> 0xA896, "RESET" -> 0xBE6F,
/// "INIT:" -> 0xE3A5, "123456789" -> 0xBB3D.
std::uint16_t crc16(const std::uint8_t* data, std::size_t n, std::uint16_t crc = 0);
std::uint16_t crc16(std::string_view text, std::uint16_t crc = 0);
/// The CRC as the device writes it in text: 4 upper-case hex digits.
std::string crc16_hex(std::string_view text);

// ---------------------------------------------------------------------------------------
// Codes and bit fields

/// Error codes carried by "ERRORxx" replies (subset used by the driver and the emulator).
namespace error {
constexpr int kInvalidCommand = 0x01;
constexpr int kCommandTooLong = 0x02;
constexpr int kCommandTooShort = 0x03;
constexpr int kBadCommandCrc = 0x04;
constexpr int kCommTimeout = 0x05;
constexpr int kCommParamsFailed = 0x06;
constexpr int kWrongParameterCount = 0x07;
constexpr int kInvalidPortHandle = 0x08;
constexpr int kInvalidPriority = 0x09;
constexpr int kInvalidMode = 0x0C;
constexpr int kNoToolOnHandle = 0x0D;
constexpr int kHandleNotInitialized = 0x0E;
constexpr int kHandleNotEnabled = 0x0F;
constexpr int kSystemNotInitialized = 0x10;
constexpr int kParameterOutOfRange = 0x23;
constexpr int kHandleNotAllocated = 0x2B;
constexpr int kAllHandlesAllocated = 0x2D;
constexpr int kInvalidPortDescription = 0x2E;
constexpr int kPortAlreadyAssigned = 0x2F;
}  // namespace error

/// Human-readable text of a device error code ("Invalid command", ...).
const char* error_description(int code);

/// Port status bits of TX/BX replies (32 bits; PHSR reports the low 12 bits).
namespace port_status {
constexpr std::uint32_t kOccupied = 0x0001;
constexpr std::uint32_t kSwitch1 = 0x0002;  ///< or GPIO line 1 on the Aurora
constexpr std::uint32_t kSwitch2 = 0x0004;
constexpr std::uint32_t kSwitch3 = 0x0008;
constexpr std::uint32_t kInitialized = 0x0010;
constexpr std::uint32_t kEnabled = 0x0020;
constexpr std::uint32_t kOutOfVolume = 0x0040;
constexpr std::uint32_t kPartiallyOutOfVolume = 0x0080;
constexpr std::uint32_t kSensorCoilBroken = 0x0100;  ///< Aurora
constexpr std::uint32_t kProcessingException = 0x1000;
}  // namespace port_status

/// System status bits of TX/BX replies.
namespace system_status {
constexpr std::uint16_t kCommSyncError = 0x0001;
constexpr std::uint16_t kCommCrcError = 0x0004;
constexpr std::uint16_t kRecoverableException = 0x0008;
constexpr std::uint16_t kHardwareFailure = 0x0010;
constexpr std::uint16_t kHardwareChange = 0x0020;  ///< Aurora: field generator disconnected
constexpr std::uint16_t kPortOccupied = 0x0040;
constexpr std::uint16_t kPortUnoccupied = 0x0080;
}  // namespace system_status

/// TX/BX reply options understood by this module. Other options change the reply layout
/// and are not supported (decode would misread them, so the driver never requests them).
namespace reply_option {
constexpr std::uint16_t kTransforms = 0x0001;           ///< transform, port status, frame
constexpr std::uint16_t kNotNormallyReported = 0x0800;  ///< out-of-volume transforms too
constexpr std::uint16_t kSupportedMask = kTransforms | kNotNormallyReported;
}  // namespace reply_option

/// PHSR reply options.
namespace phsr {
constexpr int kAll = 0x00;
constexpr int kToBeFreed = 0x01;
constexpr int kNotInitialized = 0x02;
constexpr int kNotEnabled = 0x03;
constexpr int kEnabled = 0x04;
}  // namespace phsr

// ---------------------------------------------------------------------------------------
// Commands

enum class CommandForm {
  kCrc,    ///< "NAME:params" + CRC16 + CR; the device checks the CRC (ERROR04 if wrong)
  kPlain,  ///< "NAME params" + CR; no CRC (accepted by the device, for manual use)
};

/// The exact bytes of a command. `name` is upper case (e.g. "TX"), `params` the parameter
/// characters without separator (e.g. "0001"; empty for "INIT"). Examples:
/// ("INIT", "", kCrc) -> "INIT:E3A5\r", ("TX", "0001", kPlain) -> "TX 0001\r".
std::string format_command(std::string_view name, std::string_view params, CommandForm form);

/// A command as the device reads it.
struct Command {
  std::string name;    ///< upper-case letters and digits
  std::string params;  ///< after the separator, CRC removed
  bool had_crc = false;
};

/// Result of parse_command: either a command, or the device error code it deserves.
struct CommandParse {
  std::optional<Command> command;
  int error = 0;  ///< error:: code when !command
};

/// Longest command line the emulator accepts (the real limit is firmware-specific).
constexpr std::size_t kMaxCommandLength = 1024;

/// Parses one command line as received by the device, without its terminating CR.
/// Colon form: the last 4 characters must be the CRC of everything before them
/// (ERROR03 if missing, ERROR04 if wrong). Unknown syntax gives ERROR01.
CommandParse parse_command(std::string_view line);

// ---------------------------------------------------------------------------------------
// Replies and framing

enum class ReplyKind {
  kOkay,     ///< "OKAY"
  kError,    ///< "ERRORxx", code in Reply::code
  kWarning,  ///< "WARNINGxx", code in Reply::code (command executed)
  kReset,    ///< "RESET": the device has just reset (serial break or power-up)
  kText,     ///< any other text reply (TX data, PHSR list, VER text, ...)
  kBinary,   ///< a BX frame; body in Reply::body
};

struct Reply {
  ReplyKind kind = ReplyKind::kText;
  std::string text;                ///< text replies: without CRC and CR
  std::vector<std::uint8_t> body;  ///< binary replies: the body without header and CRCs
  int code = 0;                    ///< kError / kWarning
};

/// Wire bytes of a text reply: text + CRC16 hex + CR.
std::string encode_text_reply(std::string_view text);
/// Wire bytes of a binary (BX) reply around `body`. Bodies above 65535 bytes are not
/// representable; the caller keeps them smaller (a BX body for 255 tools is ~10 KiB).
std::vector<std::uint8_t> encode_binary_reply(const std::vector<std::uint8_t>& body);

/// Why the framer dropped bytes that looked like a reply.
enum class DropReason {
  kBadCrc,     ///< complete frame, CRC mismatch
  kMalformed,  ///< complete frame that cannot be a reply (too short, CRC not hex, bad length)
  kOverflow,   ///< no terminator within the maximum frame length
};
const char* drop_reason_name(DropReason r);

/// Turns the byte stream from the device into replies. Accepts bytes in arbitrary chunks
/// (a reply split across reads is reassembled), verifies every CRC and drops garbled frames
/// with a reason instead of returning them. A frame starting with C4 A5 is a BX frame;
/// anything else is text up to CR. Non-printable bytes between frames (line noise, the NUL
/// some UARTs deliver around a break) are skipped without counting as a frame.
/// Not thread-safe; one framer per serial line.
class ReplyFramer {
 public:
  static constexpr std::size_t kDefaultMaxFrame = 16384;
  explicit ReplyFramer(std::size_t max_frame = kDefaultMaxFrame);

  void push(const std::uint8_t* data, std::size_t n);

  enum class Result { kNone, kReply, kDropped };
  /// Extracts the next complete frame: kReply fills *reply, kDropped fills *why (the bytes
  /// of the bad frame are consumed), kNone means more bytes are needed.
  Result next(Reply* reply, DropReason* why);

  /// Discards buffered bytes (an incomplete frame); returns how many.
  std::size_t clear();
  /// Bytes buffered that do not yet form a complete frame.
  std::size_t pending() const { return buf_.size(); }
  /// Non-frame bytes skipped so far (see class comment).
  std::uint64_t skipped_bytes() const { return skipped_; }

 private:
  std::size_t max_frame_;
  std::vector<std::uint8_t> buf_;
  std::uint64_t skipped_ = 0;
};

// ---------------------------------------------------------------------------------------
// Tracking data (TX / BX, reply option 0x0001, optionally with 0x0800)

enum class ToolStatus {
  kValid,       ///< transform present
  kMissing,     ///< "MISSING": no transform (out of volume, sensor not seen, ...)
  kDisabled,    ///< "DISABLED": handle not enabled for tracking
  kUnoccupied,  ///< "UNOCCUPIED" (TX only): the tool was unplugged
};
const char* tool_status_name(ToolStatus s);

/// Unit quaternion (w, x, y, z) as the device reports it (Q0, Qx, Qy, Qz): rotation from
/// the tool frame to the field generator frame.
struct Quaternion {
  double w = 1.0, x = 0.0, y = 0.0, z = 0.0;
};

/// One handle of a tracking reply. Pose fields are meaningful only for kValid (they are
/// NaN after decoding any other status).
struct ToolFrame {
  int handle = 0;  ///< port handle, 0x01..0xFF
  ToolStatus status = ToolStatus::kMissing;
  Quaternion rotation;
  double position_mm[3] = {0.0, 0.0, 0.0};
  double rms_error = 0.0;  ///< the device's fit error indicator (mm on the Aurora)
  std::uint32_t port_status = 0;
  std::uint32_t frame_number = 0;

  bool out_of_volume() const { return (port_status & port_status::kOutOfVolume) != 0; }
  bool partially_out_of_volume() const {
    return (port_status & port_status::kPartiallyOutOfVolume) != 0;
  }
};

struct TrackingData {
  std::vector<ToolFrame> tools;
  std::uint16_t system_status = 0;
};

/// TX reply text (without CRC/CR) for reply option 0x0001:
///   <n: 2 hex> then per handle <handle: 2 hex> followed by either
///   Q0 Qx Qy Qz (each sign + 5 digits, /10000), Tx Ty Tz (sign + 6 digits, /100 mm),
///   RMS error (sign + 5 digits, /10000), or "MISSING"; then port status (8 hex) and frame
///   number (8 hex); then LF. "DISABLED" and "UNOCCUPIED" handles carry nothing more than
///   the word and the LF. Finally the system status (4 hex).
/// Values are rounded to the field resolution and clamped to its range (+-9999.99 mm,
/// +-9.9999); a kValid frame with a non-finite value is written as MISSING.
std::string encode_tx(const TrackingData& data);
/// Decodes a TX reply text (option 0x0001, with or without 0x0800). Strict: every field
/// must have its exact width and character class. On failure returns false, *why says
/// where, and *out is left in an unspecified state.
bool decode_tx(std::string_view text, TrackingData* out, std::string* why = nullptr);

/// BX reply body for reply option 0x0001 (little endian):
///   <n: u8> then per handle <handle: u8> <status: u8, 1 valid / 2 missing / 4 disabled>,
///   for valid 8 float32 (Q0 Qx Qy Qz Tx Ty Tz error), for valid and missing
///   <port status: u32> <frame number: u32>; finally <system status: u16>.
/// kUnoccupied has no BX code and is written as disabled.
std::vector<std::uint8_t> encode_bx_body(const TrackingData& data);
bool decode_bx(const std::vector<std::uint8_t>& body, TrackingData* out,
               std::string* why = nullptr);

// ---------------------------------------------------------------------------------------
// Port handles

struct PortHandleInfo {
  int handle = 0;
  std::uint32_t status = 0;  ///< port_status bits (12 bits in PHSR)
};
/// PHSR reply: <n: 2 hex> then per handle <handle: 2 hex><status: 3 hex>.
std::string encode_phsr(const std::vector<PortHandleInfo>& handles);
bool decode_phsr(std::string_view text, std::vector<PortHandleInfo>* out,
                 std::string* why = nullptr);

/// 2-digit upper-case hex of a handle ("0A").
std::string handle_hex(int handle);

// ---------------------------------------------------------------------------------------
// COMM

/// Baud-rate code of the COMM command: 0 9600, 1 14400, 2 19200, 3 38400, 4 57600,
/// 5 115200, 6 921600, 7 1228739, A 230400.
std::optional<char> comm_baud_code(int baud);
std::optional<int> comm_baud_rate(char code);
/// COMM parameters for `baud`, 8 data bits, no parity, 1 stop bit, no handshake
/// (115200 -> "50000"). Empty if the rate has no code.
std::string comm_params_8n1(int baud);

// ---------------------------------------------------------------------------------------
// 5-DOF sensors

/// A 5-DOF coil measures its axis (the sensor's +z) but not the roll about it. The device
/// reports a full quaternion whose roll is arbitrary; this project fixes it to zero: the
/// quaternion is the shortest-arc rotation taking +z to the axis, so its z component is
/// always 0. For an axis of exactly -z the rotation is pi about +x. `axis` need not be
/// normalised; a zero axis gives the identity.
Quaternion quaternion_from_axis(double ax, double ay, double az);
/// The sensor axis R(q) * +z of a (not necessarily normalised) quaternion, normalised.
void axis_from_quaternion(const Quaternion& q, double axis[3]);

}  // namespace pliant::ndi
