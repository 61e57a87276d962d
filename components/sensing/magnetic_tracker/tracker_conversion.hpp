#pragma once
// Pure pieces of the magnetic_tracker component (no DDS): the registration of the task
// frame in the tracker frame, the conversion of one device ToolFrame (mm, field generator
// frame, coil centre) into a task-frame tip measurement (m), the tool-handle parameter,
// duplicate-frame suppression and log rate limiting. Unit-tested in
// tests/test_tracker_conversion.cpp.
//
// Conventions
//  - registration = (x, y, z [mm], roll, pitch, yaw [deg]) is the pose of the task frame in
//    the tracker frame: p_tracker = R p_task + t, with R = Rz(yaw) Ry(pitch) Rx(roll)
//    (fixed-axis roll about x, then pitch about y, then yaw about z: the URDF / ROS "rpy"
//    convention). The needle bench's `entry_in_tracker` uses the same six numbers.
//  - The tip lies `tip_offset` metres ahead of the coil centre along the coil axis (the
//    sensor's +z, which points along the needle towards the tip), as an NDI tool
//    definition's tip offset gives it.
//  - Everything returned is SI: metres, unit vectors, the coil quaternion (w, x, y, z)
//    rotated into the task frame.

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sensing/magnetic_tracker/ndi_protocol.hpp"

namespace pliant::sensing::tracker {

/// Pose of the task frame in the tracker frame: p_tracker = rotation * p_task + translation.
struct Registration {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();  ///< m
};

/// R = Rz(yaw) Ry(pitch) Rx(roll), angles in rad.
inline Eigen::Matrix3d rotation_from_rpy(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

/// From the six registration numbers (x y z mm, roll pitch yaw deg). Returns nullopt (and
/// *why) for a wrong size or a non-finite value.
inline std::optional<Registration> registration_from_parameter(const std::vector<double>& v,
                                                               std::string* why = nullptr) {
  if (v.size() != 6) {
    if (why) *why = "registration needs 6 numbers (x y z mm, roll pitch yaw deg), got " + std::to_string(v.size());
    return std::nullopt;
  }
  for (double x : v) {
    if (!std::isfinite(x)) {
      if (why) *why = "registration holds a non-finite value";
      return std::nullopt;
    }
  }
  constexpr double kDeg = 0.017453292519943295;
  Registration r;
  r.translation = Eigen::Vector3d(v[0], v[1], v[2]) * 1e-3;
  r.rotation = rotation_from_rpy(v[3] * kDeg, v[4] * kDeg, v[5] * kDeg);
  return r;
}

/// Status of a converted sample (mirrors sensing::TrackerToolStatus).
enum class SampleStatus { kOk, kMissing, kOutOfVolume, kDisabled };

/// One tool sample in the task frame, SI. Pose fields are NaN unless status == kOk.
struct TaskSample {
  SampleStatus status = SampleStatus::kMissing;
  int handle = 0;
  std::uint32_t frame_number = 0;
  std::uint32_t port_status = 0;
  Eigen::Vector3d tip_position = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());  ///< m
  Eigen::Vector3d axis = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());  ///< unit
  Eigen::Quaterniond orientation{std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN(),
                                 std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
  double rms_error = std::numeric_limits<double>::quiet_NaN();  ///< m
};

/// Converts one device frame. MISSING with the out-of-volume bit -> kOutOfVolume; MISSING
/// otherwise -> kMissing; DISABLED / UNOCCUPIED -> kDisabled. A VALID frame that carries the
/// out-of-volume bit (reply option 0x0800) is reported kOutOfVolume without a pose: the
/// device does not vouch for it. A VALID frame with a non-finite value or a zero quaternion
/// (garbage that passed the CRC) is reported kMissing.
inline TaskSample to_task_frame(const ndi::ToolFrame& f, const Registration& reg, double tip_offset_m) {
  TaskSample s;
  s.handle = f.handle;
  s.frame_number = f.frame_number;
  s.port_status = f.port_status;
  switch (f.status) {
    case ndi::ToolStatus::kDisabled:
    case ndi::ToolStatus::kUnoccupied:
      s.status = SampleStatus::kDisabled;
      return s;
    case ndi::ToolStatus::kMissing:
      s.status = f.out_of_volume() ? SampleStatus::kOutOfVolume : SampleStatus::kMissing;
      return s;
    case ndi::ToolStatus::kValid:
      break;
  }
  if (f.out_of_volume()) {
    s.status = SampleStatus::kOutOfVolume;
    return s;
  }
  const Eigen::Vector3d p_mm(f.position_mm[0], f.position_mm[1], f.position_mm[2]);
  Eigen::Quaterniond q(f.rotation.w, f.rotation.x, f.rotation.y, f.rotation.z);
  const double qn = q.norm();
  if (!p_mm.allFinite() || !std::isfinite(qn) || qn < 1e-6) {
    s.status = SampleStatus::kMissing;
    return s;
  }
  q.coeffs() /= qn;
  const Eigen::Vector3d axis_tracker = q * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d tip_tracker = p_mm * 1e-3 + tip_offset_m * axis_tracker;
  const Eigen::Matrix3d Rt = reg.rotation.transpose();
  s.status = SampleStatus::kOk;
  s.tip_position = Rt * (tip_tracker - reg.translation);
  const Eigen::Vector3d axis_task = Rt * axis_tracker;
  s.axis = axis_task / axis_task.norm();
  s.orientation = Eigen::Quaterniond(Rt) * q;
  s.orientation.normalize();
  s.rms_error = std::isfinite(f.rms_error) ? f.rms_error * 1e-3 : std::numeric_limits<double>::quiet_NaN();
  return s;
}

/// `tool_handle` parameter: "auto" (or empty) -> every handle the device reports (empty
/// list); otherwise one port handle in hex as the device prints it ("0A", "0x0A"), 01..FF.
/// Returns nullopt (and *why) on anything else.
inline std::optional<std::vector<int>> parse_tool_handle(const std::string& text, std::string* why = nullptr) {
  if (text.empty() || text == "auto") return std::vector<int>{};
  std::string hex = text;
  if (hex.size() > 2 && hex[0] == '0' && (hex[1] == 'x' || hex[1] == 'X')) hex = hex.substr(2);
  if (hex.empty() || hex.size() > 2) {
    if (why) *why = "tool_handle must be 'auto' or a hex port handle 01..FF (e.g. 0A), got '" + text + "'";
    return std::nullopt;
  }
  int value = 0;
  for (char c : hex) {
    int d;
    if (c >= '0' && c <= '9') d = c - '0';
    else if (c >= 'a' && c <= 'f') d = c - 'a' + 10;
    else if (c >= 'A' && c <= 'F') d = c - 'A' + 10;
    else {
      if (why) *why = "tool_handle must be 'auto' or a hex port handle 01..FF (e.g. 0A), got '" + text + "'";
      return std::nullopt;
    }
    value = value * 16 + d;
  }
  if (value < 1) {
    if (why) *why = "tool_handle 00 is not a port handle";
    return std::nullopt;
  }
  return std::vector<int>{value};
}

/// Polling at the device's frame rate aliases: two polls within one device frame return
/// the same frame number. Only a frame number different from the handle's previous one is
/// a new sample (!= rather than >: TSTART after a reconnect restarts the numbering).
class DuplicateFrameFilter {
 public:
  /// True if (handle, frame_number) is new; records it.
  bool is_new(int handle, std::uint32_t frame_number) {
    for (auto& e : seen_) {
      if (e.handle == handle) {
        if (e.frame == frame_number) return false;
        e.frame = frame_number;
        return true;
      }
    }
    seen_.push_back({handle, frame_number});
    return true;
  }
  void clear() { seen_.clear(); }

 private:
  struct Entry {
    int handle;
    std::uint32_t frame;
  };
  std::vector<Entry> seen_;
};

/// At most one event per `period_s` (any monotonic time base, seconds). The first is allowed.
class RateLimiter {
 public:
  explicit RateLimiter(double period_s) : period_s_(period_s) {}
  bool allow(double now_s) {
    if (has_last_ && now_s - last_s_ < period_s_) {
      ++suppressed_;
      return false;
    }
    has_last_ = true;
    last_s_ = now_s;
    return true;
  }
  /// Events refused since construction.
  std::uint64_t suppressed() const { return suppressed_; }

 private:
  double period_s_;
  double last_s_ = 0.0;
  bool has_last_ = false;
  std::uint64_t suppressed_ = 0;
};

}  // namespace pliant::sensing::tracker
