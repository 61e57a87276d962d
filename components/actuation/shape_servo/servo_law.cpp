#include "actuation/shape_servo/servo_law.hpp"
#include "estimation/interaction_matrix/rest_pairs.hpp"

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pliant::dlo {

namespace {
Pose6 scale_down(Pose6 v, double l) {  // SI -> scaled
  v(0) /= l;
  v(1) /= l;
  v(3) /= l;
  v(4) /= l;
  return v;
}
Pose6 scale_up(Pose6 v, double l) {  // scaled -> SI
  v(0) *= l;
  v(1) *= l;
  v(3) *= l;
  v(4) *= l;
  return v;
}
}  // namespace

const char* to_string(ServoPhase phase) {
  switch (phase) {
    case ServoPhase::kWaiting: return "WAITING";
    case ServoPhase::kInitialising: return "INITIALISING";
    case ServoPhase::kServoing: return "SERVOING";
    case ServoPhase::kConverged: return "CONVERGED";
    case ServoPhase::kFailed: return "FAILED";
  }
  return "?";
}

bool ShapeServoOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(gain > 0.0 && gain <= 2.0)) return fail("gain must be in (0, 2]");
  if (!(r_max > 0.0 && std::isfinite(r_max))) return fail("r_max must be > 0");
  if (!(length_scale > 0.0 && std::isfinite(length_scale))) return fail("length_scale must be > 0");
  if (!(pinv_rcond > 0.0 && pinv_rcond < 1.0)) return fail("pinv_rcond must be in (0, 1)");
  if (!(termination_px > 0.0)) return fail("termination_px must be > 0");
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (init_motions < 0 || max_init_motions < init_motions) return fail("need 0 <= init_motions <= max_init_motions");
  if (!(init_translation_fraction >= 0.0 && init_translation_fraction < 1.0))
    return fail("init_translation_fraction must be in [0, 1)");
  if (!(init_rotation >= 0.0 && init_rotation < M_PI)) return fail("init_rotation must be in [0, pi)");
  if (!(max_gripper_distance >= 0.0)) return fail("max_gripper_distance must be >= 0");
  if (!(stall_motion >= 0.0)) return fail("stall_motion must be >= 0");
  if (!(excitation_fraction >= 0.0 && excitation_fraction <= 1.0)) return fail("excitation_fraction must be in [0, 1]");
  return true;
}

Pose6 servo_increment(const Eigen::MatrixXd& L, const Eigen::VectorXd& e, const ShapeServoOptions& o,
                      bool* saturated) {
  if (L.cols() != 6 || L.rows() == 0 || L.rows() != e.size())
    throw std::invalid_argument("servo_increment: L must be m x 6 with m = |e| > 0 (got " + std::to_string(L.rows()) +
                                " x " + std::to_string(L.cols()) + ", |e| = " + std::to_string(e.size()) + ")");
  if (!L.allFinite() || !e.allFinite()) throw std::invalid_argument("servo_increment: non-finite L or error");
  Eigen::MatrixXd Ls = L;
  for (int c : {0, 1, 3, 4}) Ls.col(c) *= o.length_scale;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Ls, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd& sv = svd.singularValues();
  Eigen::VectorXd inv = Eigen::VectorXd::Zero(sv.size());
  for (Eigen::Index j = 0; j < sv.size(); ++j)
    if (sv(j) > o.pinv_rcond * sv(0) && sv(j) > 0) inv(j) = 1.0 / sv(j);
  Pose6 drs = o.gain * (svd.matrixV() * inv.asDiagonal() * svd.matrixU().transpose() * e);
  const double n = drs.norm();
  bool sat = false;
  if (n >= o.r_max) {
    drs *= o.r_max / n;
    sat = true;
  }
  if (saturated) *saturated = sat;
  return scale_up(drs, o.length_scale);
}

ShapeServo::ShapeServo(const ShapeServoOptions& options) : options_(options), rng_(options.seed) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("ShapeServoOptions: " + why);
}

void ShapeServo::reset(const Pose6& start_pose) {
  if (!start_pose.allFinite()) throw std::invalid_argument("ShapeServo::reset: non-finite start pose");
  start_ = start_pose;
  rng_.seed(options_.seed);
  iterations_ = 0;
  init_done_ = 0;
  excitations_ = 0;
  phase_ = options_.init_motions > 0 ? ServoPhase::kInitialising : ServoPhase::kServoing;
}

Pose6 ShapeServo::random_offset(double fraction) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double t = fraction * options_.init_translation_fraction * options_.length_scale;
  const double a = fraction * options_.init_rotation;
  Pose6 offset;
  offset << t * u(rng_), t * u(rng_), a * u(rng_), t * u(rng_), t * u(rng_), a * u(rng_);
  return offset;
}

Pose6 ShapeServo::limit_distance(const Pose6& pose, const Pose6& inc, bool* shortened) const {
  if (options_.max_gripper_distance <= 0.0) return inc;
  Pose6 d = inc;
  for (int k = 0; k < 20; ++k) {
    const Pose6 g = pose + d;
    if (std::hypot(g(3) - g(0), g(4) - g(1)) <= options_.max_gripper_distance) return d;
    d *= 0.5;
    *shortened = true;
  }
  // Even a tiny step is too long: only allow motions that bring the grippers closer.
  const double now = std::hypot(pose(3) - pose(0), pose(4) - pose(1));
  const Pose6 g = pose + d;
  if (std::hypot(g(3) - g(0), g(4) - g(1)) <= now) return d;
  return Pose6::Zero();
}

ServoStep ShapeServo::step(const Pose6& pose, const Eigen::VectorXd& s, const Eigen::VectorXd& s_star, double ase_px,
                           const Eigen::MatrixXd& L) {
  if (phase_ == ServoPhase::kWaiting) throw std::logic_error("ShapeServo::step before reset()");
  if (!pose.allFinite()) throw std::invalid_argument("ShapeServo::step: non-finite pose");
  if (L.size() > 0 && (s.size() != L.rows() || s_star.size() != L.rows()))
    throw std::invalid_argument("ShapeServo::step: s (" + std::to_string(s.size()) + ") and s* (" +
                                std::to_string(s_star.size()) + ") must have L's " + std::to_string(L.rows()) +
                                " rows");
  ServoStep out;
  out.feature_error = s.size() == s_star.size() && s.size() > 0 ? (s_star - s).norm() : 0.0;
  if (phase_ == ServoPhase::kConverged || phase_ == ServoPhase::kFailed) {
    out.phase = phase_;
    return out;
  }
  if (std::isfinite(ase_px) && ase_px <= options_.termination_px &&
      (phase_ == ServoPhase::kServoing || init_done_ == 0)) {
    phase_ = ServoPhase::kConverged;
    out.phase = phase_;
    out.reason = "average shape error " + std::to_string(ase_px) + " px <= " + std::to_string(options_.termination_px);
    return out;
  }
  if (phase_ == ServoPhase::kInitialising) {
    const bool enough = init_done_ >= options_.init_motions && L.size() > 0;
    if (!enough) {
      if (init_done_ >= options_.max_init_motions) {
        phase_ = ServoPhase::kFailed;
        out.phase = phase_;
        out.reason = "no valid interaction matrix after " + std::to_string(init_done_) + " initialisation motions";
        return out;
      }
      bool shortened = false;
      out.increment = limit_distance(pose, pose_difference(start_ + random_offset(1.0), pose), &shortened);
      out.saturated = shortened;
      ++init_done_;
      out.phase = phase_;
      return out;
    }
    phase_ = ServoPhase::kServoing;
    out.reason = "interaction matrix valid after " + std::to_string(init_done_) + " initialisation motions";
  }
  // SERVOING
  if (L.size() == 0) {
    out.phase = phase_;
    out.reason = "no valid interaction matrix: holding";
    return out;
  }
  if (iterations_ >= options_.max_iterations) {
    phase_ = ServoPhase::kFailed;
    out.phase = phase_;
    out.reason = "not converged after " + std::to_string(iterations_) + " iterations (average shape error " +
                 std::to_string(ase_px) + " px)";
    return out;
  }
  bool sat = false, shortened = false;
  Pose6 inc = servo_increment(L, s_star - s, options_, &sat);
  if (options_.stall_motion > 0.0 && scale_down(inc, options_.length_scale).norm() < options_.stall_motion &&
      options_.excitation_fraction > 0.0) {
    inc = random_offset(options_.excitation_fraction);
    sat = false;
    ++excitations_;
    out.reason = "stalled (increment below stall_motion): excitation motion";
  }
  out.increment = limit_distance(pose, inc, &shortened);
  out.saturated = sat || shortened;
  ++iterations_;
  out.phase = phase_;
  return out;
}

bool MotionOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!(max_linear_speed > 0.0)) return fail("max_linear_speed must be > 0");
  if (!(max_angular_speed > 0.0)) return fail("max_angular_speed must be > 0");
  if (!(time_constant > 0.0)) return fail("time_constant must be > 0");
  if (!(done_fraction >= 0.0 && done_fraction < 1.0)) return fail("done_fraction must be in [0, 1)");
  if (!(translation_tolerance > 0.0) || !(rotation_tolerance > 0.0)) return fail("tolerances must be > 0");
  if (!(timeout > 0.0)) return fail("timeout must be > 0");
  if (!(length_scale > 0.0)) return fail("length_scale must be > 0");
  return true;
}

Pose6 saturate_velocity(const Pose6& v, double max_linear, double max_angular, bool* saturated) {
  double f = 1.0;
  for (int g = 0; g < 2; ++g) {
    const double lin = std::hypot(v(3 * g), v(3 * g + 1));
    if (lin > max_linear) f = std::min(f, max_linear / lin);
    const double ang = std::abs(v(3 * g + 2));
    if (ang > max_angular) f = std::min(f, max_angular / ang);
  }
  if (saturated) *saturated = f < 1.0;
  return v * f;
}

MotionExecutor::MotionExecutor(const MotionOptions& options) : options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("MotionOptions: " + why);
}

void MotionExecutor::start(const Pose6& pose, const Pose6& increment, double t) {
  goal_ = pose + increment;
  planned_ = scale_down(increment, options_.length_scale).norm();
  t_start_ = t;
  active_ = planned_ > 0.0;
  timed_out_ = false;
  saturated_ = false;
}

Pose6 MotionExecutor::velocity(const Pose6& pose, double t) {
  saturated_ = false;
  if (!active_) return Pose6::Zero();
  const Pose6 e = pose_difference(goal_, pose);
  const bool within_tol = std::abs(e(0)) <= options_.translation_tolerance &&
                          std::abs(e(1)) <= options_.translation_tolerance &&
                          std::abs(e(3)) <= options_.translation_tolerance &&
                          std::abs(e(4)) <= options_.translation_tolerance &&
                          std::abs(e(2)) <= options_.rotation_tolerance && std::abs(e(5)) <= options_.rotation_tolerance;
  if (within_tol || scale_down(e, options_.length_scale).norm() <= options_.done_fraction * planned_) {
    active_ = false;
    return Pose6::Zero();
  }
  if (t - t_start_ > options_.timeout) {
    active_ = false;
    timed_out_ = true;
    return Pose6::Zero();
  }
  return saturate_velocity(e / options_.time_constant, options_.max_linear_speed, options_.max_angular_speed,
                           &saturated_);
}

}  // namespace pliant::dlo
