#pragma once
// The tracker registration as a file: what needle_registration.xml measures (the
// needle_registration component writes it after its fit) and what the magnetic_tracker of
// the calibration and insertion deployments reads by default (its `registration_file`), so
// the chain knows the tracker-to-entry transform only as measured, never the bench's
// placement (docs/needle_insertion.md).
//
// Format (the curvature record's: `key value` lines, `#` comments, unknown keys ignored, a
// repeated key is an error):
//   x y z            mm   translation of T_tracker<-task   (required)
//   roll pitch yaw   deg  R = Rz(yaw) Ry(pitch) Rx(roll)  (required; the tracker's `registration`)
//   se_x se_y se_z   mm   standard errors of the translation
//   se_rx se_ry se_rz deg standard errors of small rotations about the tracker axes
//   position_rms_mm  axis_rms_deg   the fit's station residual RMS
//   stations         the stations fitted
#include <array>
#include <optional>
#include <string>

namespace pliant::needle_registration {

struct RegistrationRecord {
  std::array<double, 6> pose{};  ///< x y z mm, roll pitch yaw deg
  std::array<double, 3> translation_se_mm{};
  std::array<double, 3> rotation_se_deg{};
  double position_rms_mm = 0.0;
  double axis_rms_deg = 0.0;
  int stations = 0;
};

/// Atomic write; false and *why naming the path on an I/O error or a non-finite pose.
bool write_registration_record(const std::string& path, const RegistrationRecord& r, std::string* why);
/// std::nullopt and *why = "<path>:<line>: <what>" / "<path>: <what>" for an unreadable file,
/// a malformed line, a missing pose key or a non-finite pose value.
std::optional<RegistrationRecord> read_registration_record(const std::string& path, std::string* why);
/// What the tracker does with `registration_file` at configure: the record and a line saying
/// what was read. Throws std::invalid_argument("registration_file: <why>").
struct LoadedRegistrationRecord {
  RegistrationRecord record;
  std::string summary;
};
LoadedRegistrationRecord load_registration_record(const std::string& path);

}  // namespace pliant::needle_registration
