#include "estimation/interaction_matrix/rest_pairs.hpp"

#include <cmath>
#include <stdexcept>

namespace pliant::dlo {

bool RestOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(settle_s >= 0.0)) return fail("settle_s must be >= 0");
  if (!(translation_tolerance_m > 0.0)) return fail("translation_tolerance_m must be > 0");
  if (!(rotation_tolerance_rad > 0.0)) return fail("rotation_tolerance_rad must be > 0");
  if (!(stamp_tolerance_s >= 0.0)) return fail("stamp_tolerance_s must be >= 0");
  return true;
}

double wrap_angle(double a) {
  a = std::remainder(a, 2.0 * M_PI);
  return a <= -M_PI ? a + 2.0 * M_PI : a;
}

Vector6 pose_difference(const Vector6& b, const Vector6& a) {
  Vector6 d = b - a;
  d(2) = wrap_angle(d(2));
  d(5) = wrap_angle(d(5));
  return d;
}

RestDetector::RestDetector(const RestOptions& options) : options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("RestOptions: " + why);
}

void RestDetector::reset() {
  t0_ = last_ = -1;
  anchor_.setZero();
  latest_.setZero();
}

bool RestDetector::add_state(std::int64_t stamp_ns, const Vector6& pose) {
  if (!pose.allFinite()) {
    reset();
    return false;
  }
  if (t0_ >= 0 && stamp_ns < last_) return true;  // out of order: ignore, keep the newer state
  const Vector6 d = pose_difference(pose, anchor_);
  const bool moved = t0_ < 0 || std::abs(d(0)) > options_.translation_tolerance_m ||
                     std::abs(d(1)) > options_.translation_tolerance_m ||
                     std::abs(d(3)) > options_.translation_tolerance_m ||
                     std::abs(d(4)) > options_.translation_tolerance_m ||
                     std::abs(d(2)) > options_.rotation_tolerance_rad ||
                     std::abs(d(5)) > options_.rotation_tolerance_rad;
  if (moved) {
    anchor_ = pose;
    t0_ = stamp_ns;
  }
  latest_ = pose;
  last_ = stamp_ns;
  return true;
}

std::optional<Vector6> RestDetector::rest_pose_at(std::int64_t stamp_ns) const {
  if (t0_ < 0) return std::nullopt;
  const auto settle = static_cast<std::int64_t>(options_.settle_s * 1e9);
  const auto slack = static_cast<std::int64_t>(options_.stamp_tolerance_s * 1e9);
  if (stamp_ns < t0_ + settle) return std::nullopt;
  if (stamp_ns > last_ + slack) return std::nullopt;
  return latest_;
}

void PairTracker::reset() {
  has_reference_ = false;
  has_version_ = false;
  version_ = 0;
  ref_s_.resize(0);
  ref_stamp_ = last_pair_stamp_ = -1;
}

PairTracker::ModelAction PairTracker::on_model(std::uint32_t version, std::uint32_t previous_version,
                                               const Eigen::MatrixXd& T, InteractionEstimator* estimator,
                                               std::string* why) {
  if (!has_version_) {
    has_version_ = true;
    version_ = version;
    return ModelAction::kSame;
  }
  if (version == version_) return ModelAction::kSame;
  has_reference_ = false;  // the reference's features are in the old model
  const std::uint32_t old = version_;
  version_ = version;
  if (previous_version == old && T.size() > 0 && (estimator->rows() == 0 || T.cols() == estimator->rows())) {
    estimator->remap(T);
    return ModelAction::kRemapped;
  }
  estimator->reset();
  if (why)
    *why = "feature model changed from version " + std::to_string(old) + " to " + std::to_string(version) +
           " without a usable transition (previous_version " + std::to_string(previous_version) + ", T " +
           std::to_string(T.rows()) + " x " + std::to_string(T.cols()) + "): interaction matrix reset";
  return ModelAction::kReset;
}

std::optional<PairTracker::Pair> PairTracker::on_rest(const Eigen::VectorXd& s, const Vector6& pose,
                                                      std::int64_t stamp_ns, const InteractionEstimator& estimator) {
  if (!s.allFinite() || !pose.allFinite()) return std::nullopt;
  if (!has_reference_ || ref_s_.size() != s.size()) {
    has_reference_ = true;
    ref_s_ = s;
    ref_pose_ = pose;
    ref_stamp_ = stamp_ns;
    return std::nullopt;
  }
  const Vector6 dr = pose_difference(pose, ref_pose_);
  if (estimator.scale(dr).norm() < estimator.options().min_motion || estimator.scale(dr).norm() == 0.0) {
    ref_stamp_ = stamp_ns;  // same rest
    return std::nullopt;
  }
  Pair p{s - ref_s_, dr};
  ref_s_ = s;
  ref_pose_ = pose;
  ref_stamp_ = stamp_ns;
  last_pair_stamp_ = stamp_ns;
  return p;
}

}  // namespace pliant::dlo
