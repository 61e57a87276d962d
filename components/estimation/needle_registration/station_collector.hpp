#pragma once
// Cuts the registration procedure's streams into stations: the insertion unit's readback
// says when it stands still (both encoder speeds zero) and at which encoder pose; the
// tracked fixture frames stamped inside such a rest, after `settle` (the unit's last motion
// and the tracker's latency), are averaged into one Station. A station closes when the unit
// moves again or when it holds `frames_per_station` frames; one with fewer than
// `min_frames` frames is dropped (counted). Stamps are deployment-clock seconds; the two
// streams may arrive in any interleaving, a frame is kept by its stamp. Pure, no DDS.
#include <cmath>
#include <string>
#include <vector>

#include "estimation/needle_registration/registration_fit.hpp"

namespace pliant::needle_registration {

struct CollectorOptions {
  double settle = 0.3;               ///< s after the unit stopped before frames count
  double still_speed = 1e-6;         ///< m/s: |insertion speed| at or below is still
  double still_rotation_speed = 1e-4;  ///< rad/s
  int min_frames = 10;
  int frames_per_station = 40;
  bool IsValid(std::string* why = nullptr) const {
    auto bad = [why](const char* w) {
      if (why) *why = w;
      return false;
    };
    if (!(settle >= 0.0 && std::isfinite(settle))) return bad("settle must be finite and >= 0");
    if (!(still_speed >= 0.0 && still_rotation_speed >= 0.0)) return bad("still speeds must be >= 0");
    if (min_frames < 1) return bad("min_frames must be >= 1");
    if (frames_per_station < min_frames) return bad("frames_per_station must be >= min_frames");
    return true;
  }
};

class StationCollector {
 public:
  explicit StationCollector(CollectorOptions o = {}) : o_(o) {}

  /// One unit readback: encoder depth (m), its speed, shaft angle (rad), its speed.
  void on_unit(double t, double depth, double depth_speed, double angle, double angle_speed) {
    if (!(std::isfinite(t) && std::isfinite(depth) && std::isfinite(angle))) return;
    const bool still = std::abs(depth_speed) <= o_.still_speed && std::abs(angle_speed) <= o_.still_rotation_speed;
    if (still && !resting_) {
      resting_ = true;
      closed_ = false;
      rest_start_ = t;
      depth_ = depth;
      angle_ = angle;
      sum_p_.setZero();
      sum_a_.setZero();
      frames_ = 0;
    } else if (!still && resting_) {
      resting_ = false;
      rest_end_ = t;
      close();
    }
  }

  /// One tracked fixture frame (tracker frame, m / unit axis); `ok` false for a missing one.
  void on_frame(double t, bool ok, const Eigen::Vector3d& position, const Eigen::Vector3d& axis) {
    if (!ok || !position.allFinite() || !axis.allFinite()) return;
    if (!resting_ || closed_) {
      // A late frame of a rest that closed at the motion: too late for it (counted).
      if (t < rest_end_) ++late_frames_;
      return;
    }
    if (t < rest_start_ + o_.settle) return;
    sum_p_ += position;
    sum_a_ += axis.normalized();
    if (++frames_ >= o_.frames_per_station) close();
  }

  /// Closes the current rest (end of the procedure).
  void finish() {
    if (resting_ && !closed_) close();
  }

  const std::vector<Station>& stations() const { return stations_; }
  int dropped() const { return dropped_; }
  int late_frames() const { return late_frames_; }

 private:
  void close() {
    if (closed_) return;
    closed_ = true;
    if (frames_ < o_.min_frames) {
      if (frames_ > 0 || resting_) ++dropped_;
      return;
    }
    Station s;
    s.depth = depth_;
    s.angle = angle_;
    s.position = sum_p_ / frames_;
    s.axis = sum_a_ / frames_;  // not normalised: its length tells how well the frames agree
    s.frames = frames_;
    stations_.push_back(s);
  }

  CollectorOptions o_;
  bool resting_ = false, closed_ = true;
  double rest_start_ = 0.0, rest_end_ = -1e300;
  double depth_ = 0.0, angle_ = 0.0;
  Eigen::Vector3d sum_p_ = Eigen::Vector3d::Zero(), sum_a_ = Eigen::Vector3d::Zero();
  int frames_ = 0;
  std::vector<Station> stations_;
  int dropped_ = 0, late_frames_ = 0;
};

}  // namespace pliant::needle_registration
