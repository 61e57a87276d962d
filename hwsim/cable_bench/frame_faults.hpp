#pragma once
// Camera fault injection of the cable bench (pure, no DDS): a schedule of garbage frames
// that a perception pipeline must reject, so tests can check that it does, with a reason,
// and that the servo downstream holds still meanwhile.
//
// Kinds (what a real rig produces):
//   black           all pixels 0: lens cap, lights off, a dropped frame from the grabber
//   blank           all pixels 255: overexposure, a blank frame from the grabber
//   no_cable        the table texture with sensor noise and no cable (occluded / out of view)
//   two_cables      the cable and a parallel copy displaced by 0.3 L across the image
//                   (a second cable in view: two candidates of cable size)
//   crossing_cable  the cable and a copy turned 90 deg about its middle point, crossing it
//                   (one connected region that branches)
//
// A schedule is a list of kinds, one per window of `duration_s`, the first starting
// `start_s` after the bench's activation: window i covers
// [start_s + i duration_s, start_s + (i + 1) duration_s). Frames outside every window are
// clean.

#include <Eigen/Core>

#include <string>
#include <vector>

namespace pliant::hwsim {

enum class FrameFault { kNone, kBlack, kBlank, kNoCable, kTwoCables, kCrossingCable };

/// "black" | "blank" | "no_cable" | "two_cables" | "crossing_cable"; anything else throws
/// std::invalid_argument naming the value and the accepted names.
FrameFault parse_frame_fault(const std::string& name);
const char* to_string(FrameFault f);

class FaultSchedule {
 public:
  FaultSchedule() = default;
  /// kinds: comma-separated kind names (spaces ignored; empty = no faults). start_s >= 0,
  /// duration_s > 0 (finite). Throws std::invalid_argument naming the offending entry.
  FaultSchedule(const std::string& kinds, double start_s, double duration_s);

  bool empty() const { return kinds_.empty(); }
  std::size_t size() const { return kinds_.size(); }
  /// Window index at time t (s since activation), or -1 outside every window.
  int window(double t) const;
  FrameFault kind(int window) const { return window < 0 ? FrameFault::kNone : kinds_.at(window); }
  double window_start(int window) const { return start_ + window * duration_; }
  double window_end(int window) const { return start_ + (window + 1) * duration_; }

 private:
  std::vector<FrameFault> kinds_;
  double start_ = 0.0, duration_ = 1.0;
};

/// The intruding second cable of kTwoCables / kCrossingCable, in the bench plane (m):
/// two_cables shifts the centreline by 0.3 x its length along the bench y axis, towards
/// y = 0 (the image centre row, roughly); crossing_cable rotates it by 90 deg about its
/// middle point. Needs >= 2 points; other kinds throw std::invalid_argument.
std::vector<Eigen::Vector2d> intruding_cable(const std::vector<Eigen::Vector2d>& centreline_m, FrameFault kind);

}  // namespace pliant::hwsim
