#include "actuation/needle_steering/steering_law.hpp"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace pliant::needle {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Closer than this to beta = +-pi/2 the Euler-angle model is numerically singular.
constexpr double kMinCosBeta = 1e-6;

bool fail(std::string* why, const std::string& msg) {
  if (why != nullptr) *why = msg;
  return false;
}

bool finite_positive(double x) { return std::isfinite(x) && x > 0.0; }
bool finite_nonnegative(double x) { return std::isfinite(x) && x >= 0.0; }

}  // namespace

bool SteeringOptions::IsValid(std::string* why) const {
  if (!finite_positive(k1)) return fail(why, "k1 must be finite and > 0");
  if (!std::isfinite(k2)) return fail(why, "k2 must be finite");
  if (!finite_positive(k3)) return fail(why, "k3 must be finite and > 0");
  // Routh-Hurwitz for s^3 + k3 s^2 + k2 s + k1.
  if (!(k2 * k3 > k1)) {
    std::ostringstream os;
    os << "k1, k2, k3: s^3 + k3 s^2 + k2 s + k1 is not Hurwitz (need k2*k3 > k1, got "
       << k2 * k3 << " <= " << k1 << ")";
    return fail(why, os.str());
  }
  if (!(k2 * k2 < 2.0 * k1 * k3)) {
    std::ostringstream os;
    os << "k1, k2, k3: need k2^2 < 2*k1*k3 (got " << k2 * k2 << " >= " << 2.0 * k1 * k3
       << "): v would turn positive on a straight approach and steer away from the target";
    return fail(why, os.str());
  }
  if (!finite_positive(max_insertion_speed))
    return fail(why, "max_insertion_speed must be finite and > 0");
  if (!finite_positive(insertion_speed) || insertion_speed > max_insertion_speed)
    return fail(why, "insertion_speed must be in (0, max_insertion_speed]");
  if (!finite_positive(max_rotation_speed))
    return fail(why, "max_rotation_speed must be finite and > 0");
  if (!finite_positive(rho_min)) return fail(why, "rho_min must be finite and > 0");
  if (!finite_nonnegative(kappa_uncertainty) || kappa_uncertainty >= 1.0)
    return fail(why, "kappa_uncertainty must be in [0, 1)");
  if (!finite_positive(robust_lambda)) return fail(why, "robust_lambda must be finite and > 0");
  if (robust) {
    if (lyapunov_q_matched) {
      Eigen::Matrix3d Q;
      if (!matched_lyapunov_q(k1, k2, k3, &Q))
        return fail(why,
                    "lyapunov_q_matched: k1, k2, k3 do not make K(sI-A+BK)^-1 B strictly "
                    "positive real; set lyapunov_q_matched = false and lyapunov_q_diag");
    } else if (!lyapunov_q_diag.allFinite() || !(lyapunov_q_diag.minCoeff() > 0.0)) {
      return fail(why, "lyapunov_q_diag must be finite and > 0");
    }
  }
  if (!finite_nonnegative(stop_lead)) return fail(why, "stop_lead must be finite and >= 0");
  if (!finite_nonnegative(stop_hysteresis))
    return fail(why, "stop_hysteresis must be finite and >= 0");
  if (stop_window < 1) return fail(why, "stop_window must be >= 1");
  if (!finite_nonnegative(stop_arming_depth)) return fail(why, "stop_arming_depth must be finite and >= 0");
  if (!finite_nonnegative(depth_margin))
    return fail(why, "depth_margin must be finite and >= 0");
  if (!finite_positive(max_arc_length)) return fail(why, "max_arc_length must be finite and > 0");
  return true;
}

void SteeringOptions::set_poles(double c, double omega0, double zeta) {
  // (s + c)(s^2 + 2 zeta w s + w^2)
  k3 = c + 2.0 * zeta * omega0;
  k2 = 2.0 * zeta * omega0 * c + omega0 * omega0;
  k1 = c * omega0 * omega0;
}

OutputDerivatives output_derivatives(const State& q, const Eigen::Vector3d& target,
                                     double kappa) {
  const Eigen::Matrix3d R = rotation(q);
  const Eigen::Vector3d e = q.head<3>() - target;
  OutputDerivatives d;
  d.h = 0.5 * e.squaredNorm();
  d.h1 = e.dot(R.col(2));
  d.h2 = 1.0 - kappa * e.dot(R.col(1));
  d.rho = kappa * e.dot(R.col(0));
  d.psi = -kappa * kappa * d.h1;
  return d;
}

bool matched_lyapunov_q(double k1, double k2, double k3, Eigen::Matrix3d* Q) {
  // P = [[2 k1 k2, b, k1], [b, 2 k2 k3 - k1, k2], [k1, k2, k3]] has P e3 = K' and gives
  // Q = -(Ac'P + P Ac) = [[2k1^2, 0, 2k1k3 - b], [0, 2k2^2 - 2b, 0], [2k1k3 - b, 0, 2k3^2 - 2k2]].
  // Q > 0 iff b < k2^2, k3^2 > k2 and |2 k1 k3 - b| < 2 k1 sqrt(k3^2 - k2); b is put in the
  // middle of that interval. Q > 0 with Ac Hurwitz then makes P > 0.
  if (!(k3 * k3 > k2) || !(k1 > 0.0)) return false;
  const double r = 2.0 * k1 * std::sqrt(k3 * k3 - k2);
  const double lo = 2.0 * k1 * k3 - r;
  const double hi = std::min(k2 * k2, 2.0 * k1 * k3 + r);
  if (!(lo < hi)) return false;
  const double b = 0.5 * (lo + hi);
  Eigen::Matrix3d q;
  q << 2.0 * k1 * k1, 0.0, 2.0 * k1 * k3 - b,  //
      0.0, 2.0 * k2 * k2 - 2.0 * b, 0.0,        //
      2.0 * k1 * k3 - b, 0.0, 2.0 * k3 * k3 - 2.0 * k2;
  *Q = q;
  return true;
}

Eigen::Matrix3d solve_chain_lyapunov(double k1, double k2, double k3, const Eigen::Matrix3d& Qm) {
  Eigen::Matrix3d Ac;
  Ac << 0.0, 1.0, 0.0,  //
      0.0, 0.0, 1.0,    //
      -k1, -k2, -k3;
  // Column-major vec: vec(Ac' P + P Ac) = (I kron Ac' + Ac' kron I) vec(P).
  const Eigen::Matrix3d At = Ac.transpose();
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  Eigen::Matrix<double, 9, 9> L;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      L.block<3, 3>(3 * i, 3 * j) = I(i, j) * At + At(i, j) * I;
    }
  }
  Eigen::Matrix<double, 9, 1> rhs;
  Eigen::Map<Eigen::Matrix3d>(rhs.data()) = -Qm;
  const Eigen::Matrix<double, 9, 1> x = L.fullPivLu().solve(rhs);
  Eigen::Matrix3d P = Eigen::Map<const Eigen::Matrix3d>(x.data());
  return 0.5 * (P + P.transpose());  // remove round-off asymmetry
}

SteeringLaw::SteeringLaw(const SteeringOptions& options) : options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("SteeringOptions: " + why);
  Eigen::Matrix3d Q = options_.lyapunov_q_diag.asDiagonal();
  if (options_.lyapunov_q_matched && !matched_lyapunov_q(options_.k1, options_.k2, options_.k3, &Q)) {
    Q = options_.lyapunov_q_diag.asDiagonal();  // only reachable with robust = false
  }
  P_ = solve_chain_lyapunov(options_.k1, options_.k2, options_.k3, Q);
}

void SteeringLaw::reset(const Eigen::Vector3d& target) {
  target_ = target;
  status_ = SteeringStatus::kInserting;
  stop_reason_ = SteeringReason::kNone;
  have_entry_ = false;
  min_error_ = kInf;
  stop_count_ = 0;
}

Command SteeringLaw::stopped(SteeringReason reason, double error) {
  status_ = SteeringStatus::kStopped;
  stop_reason_ = reason;
  Command c;
  c.stop = true;
  c.reason = reason;
  c.error = error;
  return c;
}

Command SteeringLaw::step(const State& q, double kappa) {
  return step(q, kappa, std::numeric_limits<double>::quiet_NaN());
}

Command SteeringLaw::step(const State& q, double kappa, double inserted_length) {
  if (status_ == SteeringStatus::kIdle) {
    Command c;
    c.reason = SteeringReason::kNoTarget;
    return c;
  }
  if (status_ == SteeringStatus::kStopped) {
    Command c = stopped(stop_reason_, (q.head<3>() - target_).norm());
    return c;
  }
  if (!q.allFinite() || !finite_positive(kappa) || std::cos(q[4]) < kMinCosBeta ||
      std::isinf(inserted_length)) {
    status_ = SteeringStatus::kHolding;
    Command c;
    c.reason = SteeringReason::kInvalidInput;
    return c;
  }
  status_ = SteeringStatus::kInserting;

  const OutputDerivatives d = output_derivatives(q, target_, kappa);
  const double err = std::sqrt(2.0 * d.h);
  const Eigen::Vector3d p = q.head<3>();

  // --- Stop rule -----------------------------------------------------------------------
  if (!have_entry_) {
    have_entry_ = true;
    entry_position_ = p;
    entry_heading_ = heading(q);
    target_depth_ = entry_heading_.dot(target_ - entry_position_);
  }
  const double depth = entry_heading_.dot(p - entry_position_);
  if (depth > target_depth_ + options_.depth_margin) {
    return stopped(SteeringReason::kDepthPassed, err);
  }
  if (std::isfinite(inserted_length) && inserted_length > options_.max_arc_length) {
    return stopped(SteeringReason::kArcLengthLimit, err);
  }
  // h has a minimum along the path where h' crosses zero upwards; -h'/h'' is the Newton
  // estimate of the arc left to it (h'' = 1 - kappa e.Re2 > 0 whenever |e| < 1/kappa).
  const bool armed = options_.stop_arming_depth <= 0.0 || depth >= options_.stop_arming_depth;
  const bool closest = armed && (d.h1 >= 0.0 || (d.h2 > 0.0 && -d.h1 <= options_.stop_lead * d.h2));
  const bool rising = armed && err > min_error_ + options_.stop_hysteresis;
  if (armed) min_error_ = std::min(min_error_, err);
  stop_count_ = (closest || rising) ? stop_count_ + 1 : 0;
  if (stop_count_ >= options_.stop_window) {
    return stopped(closest ? SteeringReason::kClosestApproach : SteeringReason::kErrorRising,
                   err);
  }

  // --- Input-output linearisation ---------------------------------------------------------
  const Eigen::Vector3d xi(d.h, d.h1, d.h2);
  const Eigen::RowVector3d K(options_.k1, options_.k2, options_.k3);
  const double v0 = -K.dot(xi);
  double dv = 0.0;
  if (options_.robust) {
    // kappa_true = kappa (1 + eps), |eps| <= e_max  =>  rho/rho_hat = 1 + eps and
    // psi - psi_hat - (rho/rho_hat - 1) psi_hat = -kappa^2 h' (eps + eps^2).
    const double e_max = options_.kappa_uncertainty;
    const double delta1 = e_max * K.norm();
    const double delta2 = e_max;
    const double delta3 = kappa * kappa * std::abs(d.h1) * (e_max + e_max * e_max);
    const double mu = (delta1 * xi.norm() + delta3) / (1.0 - delta2);
    const double bpe = (P_ * xi)(2);  // B'P e with B = e3
    dv = -mu * mu * bpe / (mu * std::abs(bpe) + options_.robust_lambda);
  }
  const double v = v0 + dv;
  const double rho = std::abs(d.rho) >= options_.rho_min
                         ? d.rho
                         : std::copysign(options_.rho_min, d.rho == 0.0 ? 1.0 : d.rho);
  const double u = (v - d.psi) / rho;  // rad/m

  Command c;
  c.u1 = std::min(options_.insertion_speed, options_.max_insertion_speed);
  const double u2 = u * c.u1;
  c.u2 = std::clamp(u2, -options_.max_rotation_speed, options_.max_rotation_speed);
  c.saturated = c.u2 != u2;
  c.error = err;
  c.rho = d.rho;
  c.v = v;
  c.dv = dv;
  return c;
}

const char* to_string(SteeringReason r) {
  switch (r) {
    case SteeringReason::kNone: return "none";
    case SteeringReason::kNoTarget: return "no_target";
    case SteeringReason::kInvalidInput: return "invalid_input";
    case SteeringReason::kClosestApproach: return "closest_approach";
    case SteeringReason::kErrorRising: return "error_rising";
    case SteeringReason::kDepthPassed: return "depth_passed";
    case SteeringReason::kArcLengthLimit: return "arc_length_limit";
  }
  return "unknown";
}

const char* to_string(SteeringStatus s) {
  switch (s) {
    case SteeringStatus::kIdle: return "idle";
    case SteeringStatus::kInserting: return "inserting";
    case SteeringStatus::kHolding: return "holding";
    case SteeringStatus::kStopped: return "stopped";
  }
  return "unknown";
}

}  // namespace pliant::needle
