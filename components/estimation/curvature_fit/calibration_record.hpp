#pragma once
// The needle's identified curvature as a file: what needle_calibration.xml measures
// (curvature_fit writes it after every accepted insertion) and what needle_insertion.xml's
// filter and controller use by default (their `curvature_file` parameter). The chain then
// knows only what it measured, never the bench's mean (docs/needle_insertion.md).
//
// Format: UTF-8 text, one `key value` per line, `#` starts a comment line:
//   curvature     <1/m>   identified kappa = 1 / mean radius
//   curvature_se  <1/m>   its standard error
//   radius        <m>     mean radius of the accepted insertions
//   radius_se     <m>     standard error of that mean
//   radius_sd     <m>     run-to-run SD (nan below 2 insertions)
//   insertions    <n>     accepted insertions
// Unknown keys are ignored (later additions stay readable); a repeated key is an error.
#include <map>
#include <optional>
#include <string>

namespace pliant::curvature_fit {

// The file mechanics every needle record shares (this curvature record and the tracker
// registration record, components/estimation/needle_registration/registration_record.hpp).

/// Writes `text` to `path` atomically (temporary file in the same directory, then rename).
/// False and *why naming the path and the failing step on an I/O error.
bool write_record_file(const std::string& path, const std::string& text, std::string* why);

/// Reads a `key value` file (one per line, `#` comment lines, values numbers). std::nullopt
/// and *why = "<path>:<line>: <what>" for a malformed line, a non-number or a repeated key;
/// "<path>: cannot open (...): <missing_hint>" for an unreadable file.
std::optional<std::map<std::string, double>> read_record_values(const std::string& path,
                                                                const std::string& missing_hint,
                                                                std::string* why);

struct CurvatureRecord {
  double curvature = 0.0;
  double curvature_se = 0.0;
  double radius = 0.0;
  double radius_se = 0.0;
  double radius_sd = 0.0;
  int insertions = 0;
};

/// Writes `r` to `path` atomically (a temporary file in the same directory, then rename), so
/// a reader never sees half a record. False and *why (naming the path and the failing
/// step) on any I/O error or a record that is not finite and positive where required.
bool write_curvature_record(const std::string& path, const CurvatureRecord& r, std::string* why);

/// Reads a record. std::nullopt and *why = "<path>:<line>: <what>" (or "<path>: <what>" for
/// a missing file or a missing key) when it cannot be used: unreadable, a malformed line,
/// a duplicate key, a missing required key (curvature, curvature_se, insertions), or a
/// curvature that is not finite and > 0.
std::optional<CurvatureRecord> read_curvature_record(const std::string& path, std::string* why);

/// What a chain component (needle_ekf, needle_steering) does with its `curvature_file`
/// parameter at configure: the record, a line to log saying what was read, and a warning
/// ("" when none) for a record of fewer than 3 insertions (the protocol uses 10).
struct LoadedCurvatureRecord {
  CurvatureRecord record;
  std::string summary;
  std::string warning;
};
/// Throws std::invalid_argument("curvature_file: <why>") when the record cannot be used.
LoadedCurvatureRecord load_curvature_record(const std::string& path);

}  // namespace pliant::curvature_fit
