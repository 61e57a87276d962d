#pragma once
// Rest detection and pair formation for the interaction-matrix window (seed 001 ch. 4.3.4:
// "execute delta_r, observe s, form (delta_s, delta_r)"). Pure Eigen, no DDS. Shared by the
// interaction_matrix component (pairs) and the shape_features component (the learned
// subspace is fitted to the contours of the same rest points: "from the same data").
//
// The servo moves the grippers in discrete motions separated by rests. A feature sample is a
// rest sample when (a) every gripper-state sample since time t0 stayed within the tolerances
// of the pose at t0, (b) the sample's stamp is >= t0 + settle_s (the frame shows the settled
// shape) and (c) a gripper-state sample at least as new as the frame has been seen (the pose
// is known to cover the frame's exposure). Poses are [x1 y1 theta1 x2 y2 theta2] (m, rad).
//
// (c) must not depend on which stream a component happens to take first: a frame usually
// reaches a component before the gripper state that covers it (the frame's features come
// through camera_contours and shape_features; on the lockstep clock the bench's 33.3 Hz camera,
// period 29 999 999 ns, even fires 1 ns ahead of the 100 Hz state of the same instant, so its
// features arrive a grant before that state exists). A frame-derived sample therefore waits in
// an AwaitCoverage queue until a state at least as new has been seen, and is judged then.
//
// Thread-safety: plain values; one per thread.

#include "estimation/interaction_matrix/interaction_estimator.hpp"

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <utility>

namespace pliant::dlo {

struct RestOptions {
  double settle_s = 0.1;                   // s, >= 0: stationary time before a frame counts as rest
  double translation_tolerance_m = 2e-5;   // m, > 0: |dx|, |dy| per gripper counted as no motion
  double rotation_tolerance_rad = 1e-4;    // rad, > 0
  double stamp_tolerance_s = 1e-3;         // s, >= 0: a frame may be this much newer than the state
  bool IsValid(std::string* why = nullptr) const;
};

/// Wraps an angle to (-pi, pi].
double wrap_angle(double a);
/// pose_b - pose_a with the two angle differences wrapped.
Vector6 pose_difference(const Vector6& pose_b, const Vector6& pose_a);

class RestDetector {
 public:
  /// Throws std::invalid_argument if !options.IsValid().
  explicit RestDetector(const RestOptions& options = {});
  /// A gripper-state sample (stamp ns on the deployment clock). Non-finite poses reset the
  /// detector (no rest until the state is sane again); returns false for them.
  bool add_state(std::int64_t stamp_ns, const Vector6& pose);
  /// The rest pose if a frame stamped stamp_ns is a rest sample, else nullopt.
  std::optional<Vector6> rest_pose_at(std::int64_t stamp_ns) const;
  /// True once a state at least as new as stamp_ns (less the stamp tolerance) has been seen:
  /// rest_pose_at(stamp_ns) is then final (until more states come).
  bool covers(std::int64_t stamp_ns) const {
    return last_ >= 0 && stamp_ns <= last_ + static_cast<std::int64_t>(options_.stamp_tolerance_s * 1e9);
  }
  /// Start (ns) of the current stationary period; -1 before any state.
  std::int64_t stationary_since_ns() const { return t0_; }
  void reset();

 private:
  RestOptions options_;
  std::int64_t t0_ = -1, last_ = -1;
  Vector6 anchor_ = Vector6::Zero(), latest_ = Vector6::Zero();
};

/// Frame-derived samples waiting for the gripper state that covers them (test (c) above), so
/// that a component judges them in stamp order, each as soon as it is covered, whichever of
/// the two streams it was delivered first:
///
///   on a frame sample:  waiting_.offer(stamp, sample, *rest_, [&](Sample& s) { judge(s); });
///   on a state sample:  rest_->add_state(...); waiting_.release(*rest_, [&](Sample& s) { judge(s); });
///
/// A sample goes through at once when it is covered and nothing older waits. Beyond `capacity`
/// waiting samples (no state arrives) the oldest is dropped, counted in dropped().
template <class Sample>
class AwaitCoverage {
 public:
  explicit AwaitCoverage(std::size_t capacity = 32) : capacity_(capacity < 1 ? 1 : capacity) {}

  /// Runs process(sample) now if `detector` covers stamp_ns and nothing waits; else queues it.
  /// Returns the number of samples dropped by this call (0 or 1).
  template <class Process>
  std::size_t offer(std::int64_t stamp_ns, Sample sample, const RestDetector& detector, Process&& process) {
    if (waiting_.empty() && detector.covers(stamp_ns)) {
      process(sample);
      return 0;
    }
    waiting_.emplace_back(stamp_ns, std::move(sample));
    if (waiting_.size() <= capacity_) return 0;
    waiting_.pop_front();
    ++dropped_;
    return 1;
  }
  /// Runs process() on every waiting sample `detector` now covers, oldest first (it stops at
  /// the first one still uncovered: the queue keeps arrival order).
  template <class Process>
  void release(const RestDetector& detector, Process&& process) {
    while (!waiting_.empty() && detector.covers(waiting_.front().first)) {
      Sample s = std::move(waiting_.front().second);
      waiting_.pop_front();
      process(s);
    }
  }
  std::size_t waiting() const { return waiting_.size(); }
  std::uint64_t dropped() const { return dropped_; }
  void clear() { waiting_.clear(); }

 private:
  std::size_t capacity_;
  std::deque<std::pair<std::int64_t, Sample>> waiting_;
  std::uint64_t dropped_ = 0;
};

/// Forms (delta_s, delta_r) pairs between consecutive rests and follows feature-model changes.
class PairTracker {
 public:
  enum class ModelAction { kSame, kRemapped, kReset };
  struct Pair {
    Eigen::VectorXd ds;
    Vector6 dr;
  };

  /// Call for every valid features sample before on_rest. A version different from the
  /// tracker's drops the reference (its features are in the old model) and re-expresses the
  /// estimator with T if previous_version is the tracker's version and T has the right shape
  /// (kRemapped); otherwise the estimator is reset (kReset, *why says why).
  ModelAction on_model(std::uint32_t version, std::uint32_t previous_version, const Eigen::MatrixXd& T,
                       InteractionEstimator* estimator, std::string* why = nullptr);
  /// A rest sample: the first one sets the reference; later ones whose pose differs from the
  /// reference by a scaled motion >= the estimator's min_motion close a pair (and become the
  /// reference); a sample at the same rest only refreshes the reference stamp.
  std::optional<Pair> on_rest(const Eigen::VectorXd& s, const Vector6& pose, std::int64_t stamp_ns,
                              const InteractionEstimator& estimator);

  bool has_reference() const { return has_reference_; }
  /// Stamp (ns) of the newest rest sample taken at the reference pose; -1 if none.
  std::int64_t reference_stamp_ns() const { return has_reference_ ? ref_stamp_ : -1; }
  /// Stamp of the sample that closed the newest pair; -1 if none.
  std::int64_t last_pair_stamp_ns() const { return last_pair_stamp_; }
  std::uint32_t version() const { return version_; }
  void reset();

 private:
  bool has_reference_ = false, has_version_ = false;
  std::uint32_t version_ = 0;
  Eigen::VectorXd ref_s_;
  Vector6 ref_pose_ = Vector6::Zero();
  std::int64_t ref_stamp_ = -1, last_pair_stamp_ = -1;
};

}  // namespace pliant::dlo
