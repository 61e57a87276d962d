#include "estimation/needle_ekf/ekf.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Cholesky>

#include "estimation/needle_ekf/chi_square.hpp"

namespace pliant::estimation {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kAlpha = 3;
constexpr int kBeta = 4;
constexpr int kGamma = 5;

using StateJacobian = needle::StateJacobian;

// Only alpha and gamma are wrapped in the state: beta lives in (-pi/2, pi/2) and
// crossing that is the Euler singularity, which wrapping cannot repair.
void wrap_state_angles(State* q) {
  (*q)[kAlpha] = needle::wrap_angle((*q)[kAlpha]);
  (*q)[kGamma] = needle::wrap_angle((*q)[kGamma]);
}

template <int N>
void symmetrise(Eigen::Matrix<double, N, N>* P) {
  *P = 0.5 * (*P + P->transpose()).eval();
}

// Right-hand side of the joint ODE for (q, P), N = 6 (pose) or 7 (pose + curvature error
// delta, constant in the mean: d delta/dt = w). `scale` = 1 + delta multiplies kappa. P
// stays symmetric through the RK4 stages (they are linear combinations of symmetric
// matrices), so P F^T = (F P)^T.
template <int N>
void joint_derivative(const State& q, const Eigen::Matrix<double, N, N>& P, double u1, double u2, double kappa,
                      double scale, const Eigen::Matrix<double, N, 1>& q_psd, State* dq,
                      Eigen::Matrix<double, N, N>* dP) {
  using Mat = Eigen::Matrix<double, N, N>;
  *dq = needle::g1(q, kappa * scale) * u1 + needle::g2() * u2;
  Mat F;
  if constexpr (N == 6) {
    F = u1 * needle::g1_jacobian(q, kappa * scale);
  } else {
    F.setZero();
    F.template topLeftCorner<6, 6>() = u1 * needle::g1_jacobian(q, kappa * scale);
    F.template block<6, 1>(0, 6) = u1 * g1_curvature_derivative(q, kappa);
  }
  const Mat FP = F * P;
  *dP = FP + FP.transpose();
  dP->diagonal() += q_psd;
}

template <int N>
void rk4_step(State* q, Eigen::Matrix<double, N, N>* P, double u1, double u2, double kappa, double scale,
              const Eigen::Matrix<double, N, 1>& q_psd, double h) {
  using Mat = Eigen::Matrix<double, N, N>;
  State k1q, k2q, k3q, k4q;
  Mat k1P, k2P, k3P, k4P;
  joint_derivative<N>(*q, *P, u1, u2, kappa, scale, q_psd, &k1q, &k1P);
  joint_derivative<N>(*q + 0.5 * h * k1q, *P + 0.5 * h * k1P, u1, u2, kappa, scale, q_psd, &k2q, &k2P);
  joint_derivative<N>(*q + 0.5 * h * k2q, *P + 0.5 * h * k2P, u1, u2, kappa, scale, q_psd, &k3q, &k3P);
  joint_derivative<N>(*q + h * k3q, *P + h * k3P, u1, u2, kappa, scale, q_psd, &k4q, &k4P);
  *q += (h / 6.0) * (k1q + 2.0 * k2q + 2.0 * k3q + k4q);
  *P += (h / 6.0) * (k1P + 2.0 * k2P + 2.0 * k3P + k4P);
}

// Shared by both measurement types and both state sizes; M is the measurement dimension,
// N the state dimension (6, or 7 with delta last), all fixed-size.
template <int M, int N>
UpdateResult kalman_update(const Eigen::Matrix<double, M, 1>& nu, const Eigen::Matrix<double, M, N>& H,
                           const Eigen::Matrix<double, M, 1>& r_diag, bool gate, double gate_threshold, State* q,
                           double* delta, Eigen::Matrix<double, N, N>* P) {
  using Mat = Eigen::Matrix<double, N, N>;
  UpdateResult result;
  result.dof = M;
  const Eigen::Matrix<double, N, M> PHt = (*P) * H.transpose();
  Eigen::Matrix<double, M, M> S = H * PHt;
  S.diagonal() += r_diag;
  const Eigen::LLT<Eigen::Matrix<double, M, M>> llt(S);
  if (llt.info() != Eigen::Success) {
    result.nis = std::numeric_limits<double>::quiet_NaN();
    result.reason = UpdateReason::kNumerical;
    return result;
  }
  result.nis = nu.dot(llt.solve(nu));
  if (!std::isfinite(result.nis)) {
    result.reason = UpdateReason::kNumerical;
    return result;
  }
  if (gate && result.nis > gate_threshold) {
    result.reason = UpdateReason::kGated;
    return result;
  }
  // K = P H^T S^-1, solved rather than inverted; S is symmetric so K^T = S^-1 (H P).
  const Eigen::Matrix<double, N, M> K = llt.solve(PHt.transpose()).transpose();
  const Eigen::Matrix<double, N, 1> dx = K * nu;
  *q += dx.template head<6>();
  if constexpr (N == 7) *delta += dx[6];
  wrap_state_angles(q);
  // Joseph form: stays symmetric PSD under round-off and for any gain, unlike (I - KH) P.
  const Mat IKH = Mat::Identity() - K * H;
  *P = IKH * (*P) * IKH.transpose() + K * r_diag.asDiagonal() * K.transpose();
  symmetrise<N>(P);
  result.accepted = true;
  result.reason = UpdateReason::kAccepted;
  return result;
}

bool is_spd(const Covariance& P) {
  if (!P.allFinite()) return false;
  const double scale = P.cwiseAbs().maxCoeff();
  if (!((P - P.transpose()).cwiseAbs().maxCoeff() <= 1e-9 * scale)) return false;
  return Eigen::LLT<Covariance>(P).info() == Eigen::Success;
}

}  // namespace

Measurement Measurement::PositionAxis(const Eigen::Vector3d& position,
                                      const Eigen::Vector3d& axis) {
  Measurement m;
  m.type = MeasurementType::kPositionAxis5Dof;
  m.position = position;
  m.axis = axis;
  return m;
}

Measurement Measurement::PositionEuler(const Eigen::Vector3d& position,
                                       const Eigen::Vector3d& angles) {
  Measurement m;
  m.type = MeasurementType::kPositionEuler6Dof;
  m.position = position;
  m.angles = angles;
  return m;
}

bool NeedleEkfOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& msg) {
    if (why) *why = msg;
    return false;
  };
  static const char* const kStateNames[6] = {"x", "y", "z", "alpha", "beta", "gamma"};
  for (int i = 0; i < 6; ++i) {
    if (!(std::isfinite(q_diag[i]) && q_diag[i] >= 0.0))
      return fail("q_diag[" + std::to_string(i) + "] (" + kStateNames[i] +
                  ") must be finite and >= 0 (process-noise PSD, unit^2/s)");
  }
  if (!(std::isfinite(reference_speed) && reference_speed >= 0.0))
    return fail("reference_speed must be finite and >= 0 m/s (0 disables speed scaling of Q)");
  for (int i = 0; i < 6; ++i) {
    if (!(std::isfinite(p0_diag[i]) && p0_diag[i] > 0.0))
      return fail("p0_diag[" + std::to_string(i) + "] (" + kStateNames[i] +
                  ") must be finite and > 0 (initial variance)");
  }
  if (!(std::isfinite(curvature_sd) && curvature_sd > 0.0 && curvature_sd < 1.0))
    return fail("curvature_sd must be in (0, 1) (prior SD of the relative curvature error)");
  if (!(std::isfinite(curvature_psd) && curvature_psd >= 0.0))
    return fail("curvature_psd must be finite and >= 0 (1/m: relative curvature variance per metre inserted)");
  if (!(std::isfinite(coil_offset) && coil_offset >= 0.0 && coil_offset <= 0.05))
    return fail("coil_offset must be in [0, 0.05] m (sensor coil behind the tip)");
  if (!(std::isfinite(position_sigma_m) && position_sigma_m > 0.0))
    return fail("position_sigma_m must be finite and > 0 (m)");
  if (!(std::isfinite(axis_sigma_rad) && axis_sigma_rad > 0.0 && axis_sigma_rad < 0.5 * kPi))
    return fail("axis_sigma_rad must be in (0, pi/2) rad");
  if (!(std::isfinite(angle_sigma_rad) && angle_sigma_rad > 0.0 && angle_sigma_rad < kPi))
    return fail("angle_sigma_rad must be in (0, pi) rad");
  if (gate_enabled && !(gate_probability > 0.0 && gate_probability < 1.0))
    return fail("gate_probability must be in (0, 1) when gate_enabled");
  if (!(std::isfinite(max_step_s) && max_step_s > 0.0))
    return fail("max_step_s must be finite and > 0 (s)");
  if (!(std::isfinite(max_prediction_s) && max_prediction_s >= max_step_s))
    return fail("max_prediction_s must be finite and >= max_step_s (s)");
  if (max_prediction_s / max_step_s > 1e7)
    return fail("max_prediction_s / max_step_s must not exceed 1e7 sub-steps");
  if (!(min_cos_beta > 0.0 && min_cos_beta < 1.0)) return fail("min_cos_beta must be in (0, 1)");
  if (!(axis_norm_tolerance > 0.0 && axis_norm_tolerance < 1.0))
    return fail("axis_norm_tolerance must be in (0, 1)");
  return true;
}

const char* to_string(UpdateReason reason) {
  switch (reason) {
    case UpdateReason::kAccepted:
      return "accepted";
    case UpdateReason::kNonFinite:
      return "non-finite measurement";
    case UpdateReason::kBadAxis:
      return "axis not a unit vector";
    case UpdateReason::kGated:
      return "innovation outside chi-square gate";
    case UpdateReason::kNumerical:
      return "innovation covariance not positive definite";
  }
  return "unknown";
}

const char* to_string(PredictStatus status) {
  switch (status) {
    case PredictStatus::kOk:
      return "ok";
    case PredictStatus::kInvalidInput:
      return "invalid input";
    case PredictStatus::kNearSingularity:
      return "near Euler singularity (|cos beta| small)";
  }
  return "unknown";
}

NeedleEkf::NeedleEkf(const Options& options) : options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("NeedleEkf options: " + why);
  if (options_.gate_enabled) {
    gate5_ = chi_square_quantile(options_.gate_probability, 5);
    gate6_ = chi_square_quantile(options_.gate_probability, 6);
  } else {
    gate5_ = gate6_ = std::numeric_limits<double>::infinity();
  }
  shaft_.resize(kShaftCapacity);
  reset(State::Zero());
}

bool NeedleEkf::reset(const State& q0, const Covariance& P0) {
  if (!q0.allFinite() || !is_spd(P0)) return false;
  q_ = q0;
  wrap_state_angles(&q_);
  delta_ = 0.0;
  P_.setZero();
  P_.topLeftCorner<6, 6>() = 0.5 * (P0 + P0.transpose());
  if (options_.estimate_curvature) P_(6, 6) = options_.curvature_sd * options_.curvature_sd;
  counters_.consecutive_rejections = 0;
  shaft_head_ = shaft_size_ = 0;  // a new insertion: nothing recorded behind the tip yet
  shaft_length_ = 0.0;
  return true;
}

bool NeedleEkf::reset(const State& q0) {
  return reset(q0, Covariance(options_.p0_diag.asDiagonal()));
}

PredictStatus NeedleEkf::predict(double u1, double u2, double kappa, double dt) {
  if (!(std::isfinite(u1) && std::isfinite(u2) && std::isfinite(kappa) && std::isfinite(dt)) ||
      dt < 0.0 || dt > options_.max_prediction_s) {
    ++counters_.predict_rejected;
    return PredictStatus::kInvalidInput;
  }
  ++counters_.predictions;
  if (dt == 0.0) return PredictStatus::kOk;
  // The slack keeps dt == k * max_step_s from rounding up to k + 1 sub-steps.
  const int n = std::max(1, static_cast<int>(std::ceil(dt / options_.max_step_s - 1e-9)));
  const double h = dt / n;
  Vector6d q_diag = options_.q_diag;
  if (options_.reference_speed > 0.0) {
    q_diag.tail<3>() *= std::max(1.0, std::abs(u1) / options_.reference_speed);
  }
  PredictStatus status = PredictStatus::kOk;
  const bool augmented = options_.estimate_curvature;
  const double scale = 1.0 + delta_;  // delta is constant in the mean between updates
  Covariance P6 = P_.topLeftCorner<6, 6>();
  Eigen::Matrix<double, 7, 1> q_diag7;
  q_diag7 << q_diag, options_.curvature_psd * std::abs(u1);
  for (int i = 0; i < n; ++i) {
    if (std::abs(std::cos(q_[kBeta])) < options_.min_cos_beta) {
      ++counters_.predict_singular;
      status = PredictStatus::kNearSingularity;
      break;
    }
    if (augmented) {
      rk4_step<7>(&q_, &P_, u1, u2, kappa, scale, q_diag7, h);
      symmetrise<7>(&P_);
    } else {
      rk4_step<6>(&q_, &P6, u1, u2, kappa, 1.0, q_diag, h);
      symmetrise<6>(&P6);
    }
    // The nominal kappa is recorded: sensor_offset() scales it by the current estimate.
    if (options_.coil_offset > 0.0) record_shaft_step(u1 * h, u2 * h, kappa);
  }
  if (!augmented) P_.topLeftCorner<6, 6>() = P6;
  wrap_state_angles(&q_);
  return status;
}

UpdateResult NeedleEkf::update(const Measurement& z) {
  UpdateResult result;
  const bool five = z.type == MeasurementType::kPositionAxis5Dof;
  result.dof = five ? 5 : 6;
  const bool finite = z.position.allFinite() && (five ? z.axis.allFinite() : z.angles.allFinite());
  if (!finite) {
    result.nis = std::numeric_limits<double>::quiet_NaN();
    result.reason = UpdateReason::kNonFinite;
    ++counters_.rejected_non_finite;
    ++counters_.consecutive_rejections;
    return result;
  }
  const double sp2 = options_.position_sigma_m * options_.position_sigma_m;
  if (five) {
    const double norm = z.axis.norm();
    if (!(std::abs(norm - 1.0) <= options_.axis_norm_tolerance)) {
      result.nis = std::numeric_limits<double>::quiet_NaN();
      result.reason = UpdateReason::kBadAxis;
      ++counters_.rejected_bad_axis;
      ++counters_.consecutive_rejections;
      return result;
    }
    const bool augmented = options_.estimate_curvature;
    SensorOffset d_offset;  // d (m, a0) / d scale = d / d delta
    const SensorOffset offset = sensor_offset(curvature_scale(), augmented ? &d_offset : nullptr);
    const SensorModel predicted = sensor_model(q_, offset);
    const TangentBasis B = tangent_basis(predicted.axis);
    Eigen::Matrix<double, 5, 1> nu;
    nu.head<3>() = z.position - predicted.position;
    nu.tail<2>() = axis_residual(predicted.axis, B, z.axis / norm);
    const double sa2 = options_.axis_sigma_rad * options_.axis_sigma_rad;
    const Eigen::Matrix<double, 5, 1> r =
        (Eigen::Matrix<double, 5, 1>() << sp2, sp2, sp2, sa2, sa2).finished();
    const Jacobian5 H6 = sensor_jacobian(q_, offset, B);
    if (augmented) {
      const Eigen::Matrix3d R = needle::rotation(q_);
      Eigen::Matrix<double, 5, 7> H;
      H.leftCols<6>() = H6;
      H.block<3, 1>(0, 6) = R * d_offset.m;
      H.block<2, 1>(3, 6) = B.transpose() * (R * d_offset.a0);
      result = kalman_update<5, 7>(nu, H, r, options_.gate_enabled, gate5_, &q_, &delta_, &P_);
    } else {
      Covariance P6 = P_.topLeftCorner<6, 6>();
      result = kalman_update<5, 6>(nu, H6, r, options_.gate_enabled, gate5_, &q_, &delta_, &P6);
      P_.topLeftCorner<6, 6>() = P6;
    }
  } else {
    Vector6d nu;
    nu.head<3>() = z.position - q_.head<3>();
    for (int i = 0; i < 3; ++i) nu[3 + i] = needle::wrap_angle(z.angles[i] - q_[3 + i]);
    const double sg2 = options_.angle_sigma_rad * options_.angle_sigma_rad;
    const Vector6d r = (Vector6d() << sp2, sp2, sp2, sg2, sg2, sg2).finished();
    if (options_.estimate_curvature) {
      Eigen::Matrix<double, 6, 7> H = Eigen::Matrix<double, 6, 7>::Zero();
      H.leftCols<6>().setIdentity();
      result = kalman_update<6, 7>(nu, H, r, options_.gate_enabled, gate6_, &q_, &delta_, &P_);
    } else {
      const Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Identity();
      Covariance P6 = P_.topLeftCorner<6, 6>();
      result = kalman_update<6, 6>(nu, H, r, options_.gate_enabled, gate6_, &q_, &delta_, &P6);
      P_.topLeftCorner<6, 6>() = P6;
    }
  }
  // kalman_update() only ever accepts, gates or fails numerically.
  if (result.accepted) {
    ++counters_.updates_accepted;
    counters_.consecutive_rejections = 0;
    return result;
  }
  ++(result.reason == UpdateReason::kGated ? counters_.rejected_gated
                                           : counters_.rejected_numerical);
  ++counters_.consecutive_rejections;
  return result;
}

double NeedleEkf::nees(const State& truth) const {
  const Eigen::LLT<Covariance> llt(covariance());
  if (llt.info() != Eigen::Success) return std::numeric_limits<double>::quiet_NaN();
  const State e = state_error(truth, q_);
  return e.dot(llt.solve(e));
}

State state_error(const State& a, const State& b) {
  State e = a - b;
  for (int i = kAlpha; i <= kGamma; ++i) e[i] = needle::wrap_angle(e[i]);
  return e;
}

State g1_curvature_derivative(const State& q, double kappa) {
  // g1 is affine in kappa with a kappa-free position part: the difference is exact.
  State d = needle::g1(q, kappa) - needle::g1(q, 0.0);
  d.head<3>().setZero();
  return d;
}

Eigen::Matrix<double, 3, 6> heading_jacobian(const State& q) {
  // dp/dl = heading(q), so the position rows of F = dg1/dq are exactly d heading/dq;
  // reusing them keeps one copy of that derivative (the model's, tested there and here).
  // kappa = 0 only touches the angle rows, which are discarded.
  return needle::g1_jacobian(q, 0.0).topRows<3>();
}

TangentBasis tangent_basis(const Eigen::Vector3d& a) {
  int k = 0;
  a.cwiseAbs().minCoeff(&k);
  // |e_k x a| >= sqrt(2/3) for the least-aligned world axis: no near-zero normalisation.
  const Eigen::Vector3d t1 = Eigen::Vector3d::Unit(k).cross(a).normalized();
  TangentBasis B;
  B.col(0) = t1;
  B.col(1) = a.cross(t1);
  return B;
}

Eigen::Vector2d axis_residual(const Eigen::Vector3d& a_ref, const TangentBasis& B,
                              const Eigen::Vector3d& a) {
  const Eigen::Vector2d s = B.transpose() * a;  // sin(theta) * direction
  const double sin_theta = s.norm();
  const double cos_theta = a_ref.dot(a);
  if (sin_theta < 1e-12) {
    // Parallel: residual 0. Antiparallel: direction undefined, any choice of norm pi
    // is as good; the gate rejects it unless P is enormous.
    return cos_theta >= 0.0 ? s : Eigen::Vector2d(kPi, 0.0);
  }
  return (std::atan2(sin_theta, cos_theta) / sin_theta) * s;
}

Eigen::Vector3d axis_exp(const Eigen::Vector3d& a_ref, const TangentBasis& B,
                         const Eigen::Vector2d& r) {
  const double theta = r.norm();
  if (theta < 1e-12) return (a_ref + B * r).normalized();
  return std::cos(theta) * a_ref + (std::sin(theta) / theta) * (B * r);
}

Jacobian5 position_axis_jacobian(const State& q, const TangentBasis& B) {
  Jacobian5 H = Jacobian5::Zero();
  H.topLeftCorner<3, 3>().setIdentity();
  // The log map's derivative at its base point is the projection B^T.
  H.bottomRows<2>() = B.transpose() * heading_jacobian(q);
  return H;
}

Eigen::Matrix3d rotated_vector_jacobian(const State& q, const Eigen::Vector3d& v) {
  // R = Rx(alpha) Ry(beta) Rz(gamma): dR/dalpha = [ex]x R, dR/dbeta = Rx [ey]x Ry Rz,
  // dR/dgamma = R [ez]x.
  const Eigen::Matrix3d rx = Eigen::AngleAxisd(q[kAlpha], Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Matrix3d ry = Eigen::AngleAxisd(q[kBeta], Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Matrix3d rz = Eigen::AngleAxisd(q[kGamma], Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d rv = rx * ry * rz * v;
  Eigen::Matrix3d J;
  J.col(0) = Eigen::Vector3d::UnitX().cross(rv);
  J.col(1) = rx * Eigen::Vector3d::UnitY().cross(ry * rz * v);
  J.col(2) = rx * ry * rz * Eigen::Vector3d::UnitZ().cross(v);
  return J;
}

SensorOffset arc_sensor_offset(double kappa, double coil_offset) {
  // The arc behind the tip: R(s) = R Rx(kappa s), dp/ds = R(s) e3, s in [-d, 0]. The coil at
  // s = -d sits at p + R (0, (cos kd - 1)/k, -sin kd / k) with axis R (0, sin kd, cos kd);
  // the driver then adds d times that axis. (cos kd - 1)/k = -2 sin^2(kd/2)/k is
  // cancellation-free; both ratios tend to 0 and d as k -> 0.
  const double d = coil_offset;
  const double kd = kappa * d;
  const double s = std::sin(kd), c = std::cos(kd);
  const double one_minus_cos_over_k = kappa != 0.0 ? 2.0 * std::pow(std::sin(0.5 * kd), 2) / kappa : 0.0;
  const double sin_over_k = kappa != 0.0 ? s / kappa : d;
  SensorOffset o;
  o.a0 = Eigen::Vector3d(0.0, s, c);
  o.m = Eigen::Vector3d(0.0, -one_minus_cos_over_k + d * s, -sin_over_k + d * c);
  return o;
}

SensorOffset sensor_offset_from_coil(const Eigen::Isometry3d& T_tip_coil, double coil_offset) {
  SensorOffset o;
  o.a0 = T_tip_coil.linear().col(2).normalized();
  o.m = T_tip_coil.translation() + coil_offset * o.a0;
  return o;
}

SensorModel sensor_model(const State& q, const SensorOffset& offset) {
  const Eigen::Matrix3d R = needle::rotation(q);
  return {q.head<3>() + R * offset.m, R * offset.a0};
}

Jacobian5 sensor_jacobian(const State& q, const SensorOffset& offset, const TangentBasis& B) {
  Jacobian5 H = Jacobian5::Zero();
  H.topLeftCorner<3, 3>().setIdentity();
  H.block<3, 3>(0, 3) = rotated_vector_jacobian(q, offset.m);
  H.block<2, 3>(3, 3) = B.transpose() * rotated_vector_jacobian(q, offset.a0);
  return H;
}

void NeedleEkf::record_shaft_step(double dl, double dtheta, double kappa) {
  if (dl == 0.0 && dtheta == 0.0) return;
  auto& ring = shaft_;
  if (shaft_size_ > 0) {
    ShaftStep& last = ring[static_cast<std::size_t>((shaft_head_ + shaft_size_ - 1) % kShaftCapacity)];
    if (dl == 0.0 && last.dl == 0.0) {  // pure rotations commute with nothing but each other
      last.dtheta += dtheta;
      return;
    }
  }
  if (shaft_size_ == kShaftCapacity) {
    shaft_length_ -= ring[static_cast<std::size_t>(shaft_head_)].dl;
    shaft_head_ = (shaft_head_ + 1) % kShaftCapacity;
    --shaft_size_;
  }
  ring[static_cast<std::size_t>((shaft_head_ + shaft_size_) % kShaftCapacity)] = {dl, dtheta, kappa};
  ++shaft_size_;
  shaft_length_ += dl;
  // Keep only what reaches back coil_offset: drop the oldest while the rest still covers it.
  while (shaft_size_ > 1 && shaft_length_ - ring[static_cast<std::size_t>(shaft_head_)].dl >= options_.coil_offset) {
    shaft_length_ -= ring[static_cast<std::size_t>(shaft_head_)].dl;
    shaft_head_ = (shaft_head_ + 1) % kShaftCapacity;
    --shaft_size_;
  }
}

SensorOffset NeedleEkf::sensor_offset() const { return sensor_offset(curvature_scale(), nullptr); }

SensorOffset NeedleEkf::sensor_offset(double curvature_scale, SensorOffset* d_dscale) const {
  const double d = options_.coil_offset;
  if (d_dscale) *d_dscale = SensorOffset{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  if (d == 0.0) return SensorOffset{};
  // T_tip = T_coil E_1 ... E_n (E_n the newest step), so T_tip_coil = E_n^-1 ... E_1^-1, with
  // the oldest step cut to what is left of d and a straight shaft beyond the history. Each
  // E_i = exp(xi_i) with xi_i = (0, 0, dl, s kappa_i dl, 0, dtheta), s = curvature_scale.
  // Derivative in s: d exp(-xi)/ds = exp(-xi) (J_r(-xi) (-eta))^ with eta = d xi/ds =
  // (0, 0, 0, kappa_i dl, 0, 0), and J_r(-xi) = I + ad_xi / 2 + O(|xi|^2) (xi is one
  // sub-step, |xi| <= ~0.05 rad: the error is ~|xi|^2 / 12 of a term that is itself
  // kappa d ~ 0.04 rad per unit s), so dM_i = dM_{i-1} E^-1 + M_{i-1} E^-1 (J_r(-xi)(-eta))^.
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  Eigen::Matrix4d dM = Eigen::Matrix4d::Zero();
  double remaining = d;
  const auto& ring = shaft_;
  for (int i = shaft_size_ - 1; i >= 0 && remaining > 0.0; --i) {
    const ShaftStep& st = ring[static_cast<std::size_t>((shaft_head_ + i) % kShaftCapacity)];
    const double f = st.dl > remaining ? remaining / st.dl : 1.0;
    const double dl = f * st.dl;
    const Eigen::Matrix4d Einv =
        needle::se3_exp(needle::insertion_twist(curvature_scale * st.kappa, dl, f * st.dtheta)).inverse().matrix();
    const Eigen::Matrix4d MEinv = M * Einv;
    if (d_dscale) {
      // (J_r(-xi) (-eta))^ with J_r(-xi) = I + ad_xi / 2: ad_xi eta = (v_xi x w_eta,
      // w_xi x w_eta) = (kappa dl^2 e2, dtheta kappa dl e2) for v_xi = dl e3,
      // w_xi = (s kappa dl, 0, dtheta), w_eta = kappa dl e1.
      const double kl = st.kappa * dl;
      const Eigen::Vector3d w(-kl, -0.5 * f * st.dtheta * kl, 0.0);
      Eigen::Matrix4d eta = Eigen::Matrix4d::Zero();
      eta(0, 1) = -w.z();
      eta(0, 2) = w.y();
      eta(1, 0) = w.z();
      eta(1, 2) = -w.x();
      eta(2, 0) = -w.y();
      eta(2, 1) = w.x();
      eta(1, 3) = -0.5 * kl * dl;
      dM = dM * Einv + MEinv * eta;
    }
    M = MEinv;
    remaining -= dl;
  }
  if (remaining > 0.0) {
    const Eigen::Matrix4d S = needle::se3_exp(needle::insertion_twist(0.0, remaining, 0.0)).inverse().matrix();
    M = M * S;
    if (d_dscale) dM = dM * S;
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.matrix() = M;
  const SensorOffset o = sensor_offset_from_coil(T, d);
  if (d_dscale) {
    // a0 = R_tip_coil e3 (a rotation column: the normalisation's derivative vanishes),
    // m = t + d a0.
    d_dscale->a0 = dM.block<3, 1>(0, 2);
    d_dscale->m = dM.block<3, 1>(0, 3) + d * d_dscale->a0;
  }
  return o;
}

}  // namespace pliant::estimation
