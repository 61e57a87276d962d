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
// Thread-safety: plain values; one per thread.

#include "estimation/interaction_matrix/interaction_estimator.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <optional>
#include <string>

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
  /// Start (ns) of the current stationary period; -1 before any state.
  std::int64_t stationary_since_ns() const { return t0_; }
  void reset();

 private:
  RestOptions options_;
  std::int64_t t0_ = -1, last_ = -1;
  Vector6 anchor_ = Vector6::Zero(), latest_ = Vector6::Zero();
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
