#pragma once
// Pure pieces of the curvature_fit component (no DDS): cutting the insertion unit's
// readback into calibration insertions, the depth of a tracker sample, and the summary the
// component publishes. Unit-tested in test/insertion_segmenter_test.cpp.
//
// An insertion (for CurvatureCalibration) begins when the depth leaves ~0 (the entry point)
// and ends when
//   - the depth returns to ~0 (the bench / unit went back to the entry: a new trial), or
//   - the needle is retracted by more than `retract_depth` from the deepest point, or
//   - the unit has stood still (|speed| < stop_speed) for stop_time at depth.
// It is aborted (not fitted) when the shaft turns by more than max_rotation: the protocol
// inserts without rotation. After an end by stop, retraction or abort, the next insertion
// needs the depth back at ~0 first: an insertion that does not start at the entry point is
// not a calibration insertion.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "estimation/curvature_fit/calibration.hpp"

namespace pliant::curvature_fit {

struct SegmenterOptions {
  double zero_depth = 0.5e-3;    ///< m: at or below, the needle is at the entry point
  double stop_speed = 1e-5;      ///< m/s: below, the unit is standing still
  double stop_time = 1.0;        ///< s standing still at depth that ends an insertion
  double retract_depth = 2e-3;   ///< m of retraction from the deepest point that ends it
  double max_rotation = 0.05;    ///< rad of shaft rotation that aborts it

  bool IsValid(std::string* why = nullptr) const {
    auto bad = [why](const char* m) {
      if (why) *why = m;
      return false;
    };
    if (!(zero_depth >= 0.0) || !std::isfinite(zero_depth)) return bad("zero_depth must be finite and >= 0");
    if (!(stop_speed > 0.0) || !std::isfinite(stop_speed)) return bad("stop_speed must be finite and > 0");
    if (!(stop_time > 0.0) || !std::isfinite(stop_time)) return bad("stop_time must be finite and > 0");
    if (!(retract_depth > 0.0)) return bad("retract_depth must be > 0");
    if (!(max_rotation > 0.0)) return bad("max_rotation must be > 0");
    return true;
  }
};

class InsertionSegmenter {
 public:
  enum class Event { kNone, kBegin, kEnd, kAbort };
  struct Update {
    Event event = Event::kNone;
    std::string reason;  ///< why it ended or was aborted
  };

  explicit InsertionSegmenter(const SegmenterOptions& o = SegmenterOptions()) : o_(o) {}

  /// One unit readback: stamp (s, deployment clock), depth (m), speed (m/s), shaft angle
  /// (rad, unwrapped). Non-finite readings are ignored.
  Update update(double t_s, double depth, double speed, double angle) {
    Update u;
    if (!std::isfinite(t_s) || !std::isfinite(depth) || !std::isfinite(speed) || !std::isfinite(angle)) return u;
    moving_ = std::abs(speed) >= o_.stop_speed;
    switch (state_) {
      case State::kWaitForEntry:
        if (depth <= o_.zero_depth) state_ = State::kAtEntry;
        break;
      case State::kAtEntry:
        if (depth > o_.zero_depth) {
          state_ = State::kInserting;
          start_angle_ = angle;
          max_depth_ = depth;
          still_since_ = moving_ ? NAN : t_s;
          u.event = Event::kBegin;
        }
        break;
      case State::kInserting:
        max_depth_ = std::max(max_depth_, depth);
        if (depth <= o_.zero_depth) {
          state_ = State::kAtEntry;
          return end(u, Event::kEnd, "depth back at the entry point");
        }
        if (std::abs(angle - start_angle_) > o_.max_rotation) {
          state_ = State::kWaitForEntry;
          return end(u, Event::kAbort, "the shaft rotated by " + fmt(std::abs(angle - start_angle_)) +
                                           " rad (calibration insertions are without rotation)");
        }
        if (depth < max_depth_ - o_.retract_depth) {
          state_ = State::kWaitForEntry;
          return end(u, Event::kEnd, "needle retracted from " + fmt(max_depth_ * 1e3) + " mm");
        }
        if (moving_) {
          still_since_ = NAN;
        } else {
          if (std::isnan(still_since_)) still_since_ = t_s;
          if (t_s - still_since_ >= o_.stop_time) {
            state_ = State::kWaitForEntry;
            return end(u, Event::kEnd, "unit stopped at " + fmt(depth * 1e3) + " mm");
          }
        }
        break;
    }
    return u;
  }

  /// Inside an insertion (between kBegin and its end).
  bool inserting() const { return state_ == State::kInserting; }
  /// The latest readback had |speed| >= stop_speed (samples taken while standing still
  /// would weight one point of the arc many times).
  bool moving() const { return moving_; }
  const SegmenterOptions& options() const { return o_; }

 private:
  enum class State { kWaitForEntry, kAtEntry, kInserting };
  static std::string fmt(double x) {
    char b[32];
    std::snprintf(b, sizeof b, "%.3g", x);
    return b;
  }
  Update end(Update u, Event e, std::string why) {
    u.event = e;
    u.reason = std::move(why);
    return u;
  }

  SegmenterOptions o_;
  State state_ = State::kWaitForEntry;
  bool moving_ = false;
  double start_angle_ = 0.0;
  double max_depth_ = 0.0;
  double still_since_ = NAN;
};

/// Depth (m) at a tracker stamp from the latest unit readback (depth at unit_t_s, speed):
/// extrapolated by at most `max_extrapolation_s` either way.
inline double depth_at(double t_s, double unit_t_s, double unit_depth, double unit_speed,
                       double max_extrapolation_s = 0.1) {
  double dt = t_s - unit_t_s;
  if (!std::isfinite(dt)) return unit_depth;
  dt = std::max(-max_extrapolation_s, std::min(max_extrapolation_s, dt));
  return unit_depth + unit_speed * dt;
}

/// What the component publishes (estimation::NeedleCurvature fields), from the cumulative result.
struct CurvatureSummary {
  double curvature = NAN, curvature_se = NAN;  ///< 1/m
  double radius = NAN, radius_se = NAN, radius_sd = NAN;  ///< m
  double residual_rms = NAN;  ///< m, RMS over accepted insertions of their fit RMS residual
  int insertions = 0;         ///< accepted insertions used
};
inline CurvatureSummary summarize(const CalibrationResult& r) {
  CurvatureSummary s;
  s.curvature = r.curvature;
  s.curvature_se = r.curvature_se;
  s.radius = r.mean_radius;
  s.radius_se = r.radius_sem;
  s.radius_sd = r.radius_sd;
  s.insertions = r.num_accepted;
  double ss = 0.0;
  int n = 0;
  for (const auto& ins : r.insertions) {
    if (!ins.accepted) continue;
    ss += ins.fit.rms_residual * ins.fit.rms_residual;
    ++n;
  }
  if (n > 0) s.residual_rms = std::sqrt(ss / n);
  return s;
}

/// "none" | "huber" | "cauchy" -> RobustLoss; false for anything else.
inline bool parse_loss(const std::string& name, RobustLoss* out) {
  if (name == "none") *out = RobustLoss::kNone;
  else if (name == "huber") *out = RobustLoss::kHuber;
  else if (name == "cauchy") *out = RobustLoss::kCauchy;
  else return false;
  return true;
}

}  // namespace pliant::curvature_fit
