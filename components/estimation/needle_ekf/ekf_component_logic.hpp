#pragma once
// Pure pieces of the needle_ekf component (no DDS): measurement timing against the filter
// clock, initial states (from a parameter or from a 5-DOF measurement), the noise profiles,
// the trial-reset detector on the insertion unit's depth, and the row-major covariance
// packing of estimation::NeedleState. Unit-tested in ekf_component_test.cpp.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "estimation/needle_ekf/ekf.hpp"

namespace pliant::estimation::ekf_component {

/// Tracker noise a profile stands for (measurement standard deviations).
struct NoiseProfile {
  double position_sigma_m = 1e-3;
  double axis_sigma_rad = 0.5 * kDegToRad;
};

/// "spec": the NDI Aurora 5-DOF specification, 1 mm / 0.5 deg RMS. "paper": the
/// dissertation's simulations, 3 mm / 1.5 deg. Anything else: nullopt.
inline std::optional<NoiseProfile> noise_profile(const std::string& name) {
  if (name == "spec") return NoiseProfile{1e-3, 0.5 * kDegToRad};
  if (name == "paper") return NoiseProfile{3e-3, 1.5 * kDegToRad};
  return std::nullopt;
}

/// State from the `initial_state` parameter: x y z in mm, alpha beta gamma in deg.
inline State state_from_parameter(const std::vector<double>& v) {
  State q = State::Zero();
  for (int i = 0; i < 6 && i < static_cast<int>(v.size()); ++i) q[i] = v[i] * (i < 3 ? 1e-3 : kDegToRad);
  return q;
}

/// State whose position is `p` (m) and whose heading R e3 = [s_b, -s_a c_b, c_a c_b] is the
/// unit vector `axis`: beta = asin(a_x), alpha = atan2(-a_y, a_z). Roll does not show in a
/// 5-DOF measurement: it is taken from `gamma` (rad).
inline State state_from_position_axis(const Eigen::Vector3d& p, const Eigen::Vector3d& axis, double gamma) {
  const Eigen::Vector3d a = axis.normalized();
  State q;
  q.head<3>() = p;
  q[3] = std::atan2(-a.y(), a.z());
  q[4] = std::asin(std::clamp(a.x(), -1.0, 1.0));
  q[5] = gamma;
  return q;
}

/// What to do with a measurement stamped `stamp_ns`, the filter being at `filter_ns`.
enum class StepAction {
  kInitialise,      ///< the filter has no state yet: start it from this sample
  kPredictUpdate,   ///< predict by dt_s (may be 0: same instant), then update
  kDropOutOfOrder,  ///< older than the filter time: it cannot be fused any more
  kReinitialise,    ///< gap longer than the filter will predict across: restart from it
};
struct StepPlan {
  StepAction action = StepAction::kInitialise;
  double dt_s = 0.0;
};

inline StepPlan plan_measurement(bool initialised, std::int64_t filter_ns, std::int64_t stamp_ns,
                                 double max_prediction_s) {
  if (!initialised) return {StepAction::kInitialise, 0.0};
  const double dt = static_cast<double>(stamp_ns - filter_ns) * 1e-9;
  if (stamp_ns < filter_ns) return {StepAction::kDropOutOfOrder, dt};
  if (dt > max_prediction_s) return {StepAction::kReinitialise, dt};
  return {StepAction::kPredictUpdate, dt};
}

/// Insertion speeds for a prediction: the latest unit readback while it is fresh; zero
/// (and stale) without a readback or when it is older than `timeout_s`, so that a silent
/// unit does not make the filter extrapolate an insertion that may have stopped.
struct Speeds {
  double u1 = 0.0;  ///< m/s
  double u2 = 0.0;  ///< rad/s
  bool stale = true;
};
inline Speeds speeds_for_prediction(bool has_unit_state, double age_s, double timeout_s, double insertion_speed,
                                    double rotation_speed) {
  if (!has_unit_state || !(age_s <= timeout_s) || !std::isfinite(insertion_speed) || !std::isfinite(rotation_speed))
    return {};
  return {insertion_speed, rotation_speed, false};
}

/// A new trial: the insertion unit's depth went back to about zero (the bench / the unit
/// returned to the entry point) after having been deeper than `armed_depth_m`.
class DepthResetDetector {
 public:
  DepthResetDetector(double zero_depth_m = 0.5e-3, double armed_depth_m = 2e-3)
      : zero_(zero_depth_m), armed_depth_(armed_depth_m) {}
  /// Feeds one depth reading (m); true when it completes a reset. Non-finite readings are
  /// ignored.
  bool update(double depth_m) {
    if (!std::isfinite(depth_m)) return false;
    if (depth_m > armed_depth_) armed_ = true;
    if (armed_ && depth_m <= zero_) {
      armed_ = false;
      return true;
    }
    return false;
  }

 private:
  double zero_;
  double armed_depth_;
  bool armed_ = false;
};

/// P into NeedleState::covariance: out[6 i + j] = P(i, j).
inline void pack_row_major(const Covariance& P, double* out) {
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) out[6 * i + j] = P(i, j);
}

/// Diagonal from a real_vector parameter (all entries > 0 and finite), else nullopt.
inline std::optional<Vector6d> positive_diagonal(const std::vector<double>& v) {
  if (v.size() != 6) return std::nullopt;
  Vector6d d;
  for (int i = 0; i < 6; ++i) {
    if (!std::isfinite(v[i]) || !(v[i] > 0.0)) return std::nullopt;
    d[i] = v[i];
  }
  return d;
}

/// Logs the 1st, 2nd, 4th, 8th, ... occurrence of a recurring event (rate limiting that does
/// not depend on the event rate or the clock).
inline bool log_this_occurrence(std::uint64_t count) { return count != 0 && (count & (count - 1)) == 0; }

}  // namespace pliant::estimation::ekf_component
