#pragma once
// Pure pieces of the needle_ekf component (no DDS): measurement timing against the filter
// clock, initial states (from a parameter or from a 5-DOF measurement), the noise profiles,
// the trial-reset detector on the insertion unit's depth, and the row-major covariance
// packing of estimation::NeedleState. Unit-tested in ekf_component_test.cpp.

#include <algorithm>
#include <array>
#include <limits>
#include <utility>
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
// A specification's orientation figure is the RMS of the TOTAL tilt angle; the filter's
// axis measurement has two perpendicular components, each with that / sqrt(2) (the Aurora
// emulator's convention, hwsim/needle_bench/aurora_emulator.hpp).
inline std::optional<NoiseProfile> noise_profile(const std::string& name) {
  if (name == "spec") return NoiseProfile{1e-3, 0.5 * kDegToRad / std::sqrt(2.0)};
  if (name == "paper") return NoiseProfile{3e-3, 1.5 * kDegToRad / std::sqrt(2.0)};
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

/// Insertion odometry from the unit's encoder positions. Predicting with the readback
/// *speeds* integrates a sampled, quantised derivative: every rotation-speed change the
/// filter sees 10 ms late (100 Hz readback) costs roll, and under closed-loop steering
/// the bevel's speed changes every control period, so the roll error random-walks far
/// beyond its process noise. The encoder *positions* carry the integral exactly (up to
/// one count), so predictions use (depth, angle) increments between the two times,
/// interpolated linearly between readbacks.
class EncoderOdometry {
 public:
  static constexpr int kCapacity = 64;  ///< readbacks kept (0.64 s at 100 Hz)

  /// Adds a readback at t_s (s). Non-finite values and times before the newest are
  /// dropped (returns false).
  bool add(double t_s, double depth_m, double angle_rad) {
    if (!std::isfinite(t_s) || !std::isfinite(depth_m) || !std::isfinite(angle_rad)) return false;
    if (size_ > 0 && t_s < newest().t) return false;
    if (size_ > 0 && t_s == newest().t) {
      at_index(size_ - 1) = {t_s, depth_m, angle_rad};
      return true;
    }
    if (size_ == kCapacity) {
      head_ = (head_ + 1) % kCapacity;
      --size_;
    }
    at_index(size_) = {t_s, depth_m, angle_rad};
    ++size_;
    return true;
  }
  void clear() { head_ = size_ = 0; }
  bool empty() const { return size_ == 0; }
  double newest_time() const { return size_ ? newest().t : -std::numeric_limits<double>::infinity(); }
  double oldest_time() const { return size_ ? samples_[head_].t : std::numeric_limits<double>::infinity(); }

  /// Mean speeds (m/s, rad/s) over [t0, t1] from the position increments, if the window
  /// covers both ends: t0 >= oldest readback and t1 <= newest readback + max_extrapolation_s
  /// (beyond the newest, positions continue at the last interval's speeds). nullopt
  /// otherwise, or for t1 <= t0.
  std::optional<std::pair<double, double>> mean_speeds(double t0, double t1, double max_extrapolation_s) const {
    if (!(t1 > t0) || size_ < 2 || t0 < oldest_time() || t1 > newest_time() + max_extrapolation_s)
      return std::nullopt;
    double d0, a0, d1, a1;
    position_at(t0, &d0, &a0);
    position_at(t1, &d1, &a1);
    const double dt = t1 - t0;
    return std::make_pair((d1 - d0) / dt, (a1 - a0) / dt);
  }

  /// Position (depth m, angle rad) at t_s, linear between readbacks and continued at the
  /// last interval's speeds up to max_extrapolation_s past the newest; false outside.
  bool position(double t_s, double max_extrapolation_s, double* depth_m, double* angle_rad) const {
    if (size_ < 2 || !(t_s >= oldest_time()) || t_s > newest_time() + max_extrapolation_s) return false;
    position_at(t_s, depth_m, angle_rad);
    return true;
  }

 private:
  struct Sample {
    double t, depth, angle;
  };
  Sample& at_index(int i) { return samples_[(head_ + i) % kCapacity]; }
  const Sample& at_index(int i) const { return samples_[(head_ + i) % kCapacity]; }
  const Sample& newest() const { return at_index(size_ - 1); }
  void position_at(double t, double* depth, double* angle) const {
    int i = size_ - 2;  // interval [i, i+1] holding t; the last one extrapolates
    while (i > 0 && at_index(i).t > t) --i;
    const Sample& a = at_index(i);
    const Sample& b = at_index(i + 1);
    const double w = b.t > a.t ? (t - a.t) / (b.t - a.t) : 1.0;
    *depth = a.depth + w * (b.depth - a.depth);
    *angle = a.angle + w * (b.angle - a.angle);
  }
  std::array<Sample, kCapacity> samples_{};
  int head_ = 0, size_ = 0;
};

/// The encoder position a filter has been predicted to, so that its predictions telescope.
/// A tracker sample usually falls between two readbacks (40 Hz against 100 Hz), so the end
/// of a prediction is often extrapolated past the newest readback. Taking the next
/// prediction's start from the readbacks again (EncoderOdometry::mean_speeds) drops the
/// extrapolation error instead of correcting it: under dithering rotation (the steering law
/// reverses the bevel at 30 rad/s^2 every few periods) those errors random-walk the
/// filter's roll away from the encoder angle, several degrees over an insertion, far
/// beyond the roll process noise (tools/needle_mc: roll e^2/P up to 80 with a small Q).
/// This starts each prediction where the last one ended.
class OdometryTrack {
 public:
  /// Mean speeds (m/s, rad/s) from the filter's encoder position at t0 to the interpolated
  /// one at t1: the start is the end of the last committed prediction if that ended at t0,
  /// else the readbacks' position at t0. commit: remember t1's position as the new start
  /// (predictions on a copy of the filter must not). nullopt if the readbacks do not cover
  /// the interval (then clear(): the caller predicts by another rule).
  std::optional<std::pair<double, double>> speeds(const EncoderOdometry& odometry, double t0, double t1,
                                                  double max_extrapolation_s, bool commit) {
    if (!(t1 > t0)) return std::nullopt;
    double d0 = 0.0, a0 = 0.0, d1 = 0.0, a1 = 0.0;
    if (have_ && t_ == t0) {
      d0 = depth_;
      a0 = angle_;
    } else if (!odometry.position(t0, max_extrapolation_s, &d0, &a0)) {
      return std::nullopt;
    }
    if (!odometry.position(t1, max_extrapolation_s, &d1, &a1)) return std::nullopt;
    if (commit) {
      have_ = true;
      t_ = t1;
      depth_ = d1;
      angle_ = a1;
    }
    const double dt = t1 - t0;
    return std::make_pair((d1 - d0) / dt, (a1 - a0) / dt);
  }
  void clear() { have_ = false; }

 private:
  bool have_ = false;
  double t_ = 0.0, depth_ = 0.0, angle_ = 0.0;
};

/// Encoder positions beyond the newest readback continue at its speeds for at most this
/// long (two readback periods at 100 Hz); longer gaps fall back to the readback speeds.
constexpr double kOdometryMaxExtrapolation_s = 0.02;

/// The speeds of one prediction from t0 to t1 (s): the encoder odometry's (track.speeds)
/// when the readbacks cover the interval, else `fallback` (speeds_for_prediction's result),
/// after which, when committing, the track starts afresh. The needle_ekf component and the
/// Monte-Carlo closed loop (tools/needle_mc) predict by this one rule.
struct PredictionSpeeds {
  double u1 = 0.0;  ///< m/s
  double u2 = 0.0;  ///< rad/s
  bool from_odometry = false;
};
inline PredictionSpeeds prediction_speeds(OdometryTrack& track, const EncoderOdometry& odometry, double t0, double t1,
                                          bool commit, const Speeds& fallback) {
  if (const auto odo = track.speeds(odometry, t0, t1, kOdometryMaxExtrapolation_s, commit))
    return {odo->first, odo->second, true};
  if (commit) track.clear();
  return {fallback.u1, fallback.u2, false};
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
