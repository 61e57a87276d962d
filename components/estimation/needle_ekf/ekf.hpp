#pragma once
// Continuous-discrete extended Kalman filter for the bevel-tip needle tip pose
// (seed 000, ch. VI and appendix C). Pure library: Eigen only, no DDS, no clock.
//
// Frames and units. The state is the model's q = [x, y, z, alpha, beta, gamma]
// (models/needle/needle_model.hpp): tip position in m and Euler angles in rad,
// R = Rx(alpha) Ry(beta) Rz(gamma), all in the world frame, which for this filter IS the
// tracker frame: registering the NDI Aurora field generator to the robot is the caller's
// business. Inputs: u1 insertion speed (m/s), u2 shaft rotation speed (rad/s), kappa
// needle curvature (1/m), dt (s).
//
// Process model (C.1, C.12-C.13): dq/dt = g1(q, kappa) u1 + g2 u2 + w, with w white noise
// of power spectral density Q (diagonal; m^2/s for x, y, z and rad^2/s for the angles, so
// a filter idle for T seconds with u1 = 0 grows P by exactly Q T). Between measurements
// q and P are integrated together by RK4, dP/dt = F P + P F^T + Q with F = u1 dg1/dq,
// in equal sub-steps no longer than Options::max_step_s.
//
// Measurements (C.2, C.8-C.11):
//  - kPositionAxis5Dof: what an Aurora 5-DOF coil reports, the tip position and the coil
//    axis, i.e. the tip z axis a = R e3 in the world frame. Roll gamma does not enter this
//    measurement at all; it becomes observable only through the dynamics (alpha and beta
//    rates depend on gamma), which is why the filter must carry it.
//    The 2-DOF axis residual is the logarithm map of the unit sphere at the predicted
//    axis a^: r = theta * (B^T a) / |B^T a| with theta = angle(a^, a) and B = [t1 t2] an
//    orthonormal basis of the tangent plane at a^. It is the measured axis's deviation in
//    radians, isotropic, and well conditioned for every axis direction (two Euler-like
//    angles of the axis would be singular where the needle points along world x, and
//    their noise would grow as 1/cos beta there). Its Jacobian is B^T da/dq.
//  - kPositionEuler6Dof: position and all three angles [alpha, beta, gamma], as the
//    dissertation's simulations assumed; angle innovations are wrapped to (-pi, pi].
// Updates use the Joseph form and re-symmetrise P. A measurement is refused (counted,
// state untouched) when it holds a NaN/Inf, when a 5-DOF axis is not unit length within
// a tolerance, when the innovation covariance is not positive definite, or when its
// Mahalanobis distance (the NIS) exceeds the chi-square gate.
//
// Limitation inherited from the Euler-angle state: g1 and F contain 1/cos(beta), so the
// model is singular when the needle points along world +-x (beta = +-pi/2). predict()
// stops and reports kNearSingularity once |cos beta| < Options::min_cos_beta.
//
// Optional curvature state (Options::estimate_curvature, off by default: the
// dissertation's filter is the 6-state one). The state is then augmented with the relative
// curvature error delta, the needle's curvature being kappa (1 + delta) for the kappa passed
// to predict(): a random constant across an insertion (prior N(0, curvature_sd^2) at every
// reset) with an optional random walk of curvature_psd per metre inserted. The process
// model, F (its column for delta is d g1 / d delta = kappa dg1/dkappa), the shaft behind
// the coil and the 5-DOF H (its column for delta: how the coil's pose behind the tip moves
// with the shaft's curvature) all carry it. state() and covariance() stay the 6 pose
// states (covariance() is the marginal 6 x 6 block), so nees() is chi2(6) in both modes;
// curvature_scale() and full_covariance() give the rest.
//
// predict() and update() allocate nothing on the heap (fixed-size Eigen only); the
// class is not thread-safe (one filter per thread).

#include <cstdint>
#include <string>

#include <vector>

#include <Eigen/Core>

#include "models/needle/needle_model.hpp"

namespace pliant::estimation {

inline constexpr double kDegToRad = 0.017453292519943295;

using needle::State;
using Covariance = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;
using TangentBasis = Eigen::Matrix<double, 3, 2>;
using Jacobian5 = Eigen::Matrix<double, 5, 6>;
/// Pose states plus the relative curvature error delta (index 6); in the 6-state mode
/// delta's row and column are identically zero.
using FullCovariance = Eigen::Matrix<double, 7, 7>;

enum class MeasurementType {
  kPositionAxis5Dof,   ///< position (m) + unit coil axis R e3 (world frame)
  kPositionEuler6Dof,  ///< position (m) + [alpha, beta, gamma] (rad)
};

/// One tracker sample in the world (= tracker) frame. Only the fields of `type` are read.
struct Measurement {
  MeasurementType type = MeasurementType::kPositionAxis5Dof;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< tip position, m
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();     ///< 5-DOF: unit tip z axis (renormalised)
  Eigen::Vector3d angles = Eigen::Vector3d::Zero();    ///< 6-DOF: alpha, beta, gamma, rad

  static Measurement PositionAxis(const Eigen::Vector3d& position, const Eigen::Vector3d& axis);
  static Measurement PositionEuler(const Eigen::Vector3d& position, const Eigen::Vector3d& angles);
};

struct NeedleEkfOptions {
  /// Process-noise power spectral density diagonal: m^2/s (x, y, z), rad^2/s (alpha,
  /// beta, gamma). Defaults (reasoning in README.md): 0.01 mm/sqrt(s) in position,
  /// 0.057 deg/sqrt(s) in alpha/beta, 0.099 deg/sqrt(s) in roll, sized for ~1 mm/s
  /// insertion in soft tissue (tools/needle_mc: closed-loop ensemble NEES 5.96 for 6
  /// states); scale the angle terms linearly with u1 for other speeds.
  Vector6d q_diag = (Vector6d() << 1e-10, 1e-10, 1e-10, 1e-6, 1e-6, 3e-6).finished();
  /// Insertion speed (m/s) at which the angle terms of q_diag apply. Their noise comes from
  /// curvature and tissue uncertainty per unit of inserted length, so predict() scales them
  /// by max(1, |u1| / reference_speed). 0 disables the scaling.
  double reference_speed = 0.001;
  /// Where the 5-DOF sensor sits: its coil centre is coil_offset metres of shaft behind
  /// the tip, and the driver reports the tip by extrapolating the coil centre that far
  /// along the coil axis (an NDI tool definition's tip offset; magnetic_tracker's
  /// tip_offset). The coil's axis is the shaft tangent there, which lags the tip heading by
  /// kappa * coil_offset (2.4 deg for 5 mm at r = 12.1 cm, five times the axis noise), so
  /// update() predicts both from the arc behind the tip in the current bending plane
  /// (exact for an insertion without rotation over the last coil_offset). 0: the sensor
  /// is at the tip. Must match the tracker's tip_offset.
  double coil_offset = 0.0;
  /// Curvature state (see the header comment). false: the dissertation's 6-state filter,
  /// curvature taken as exactly the kappa passed to predict() (its error absorbed by the
  /// angle terms of q_diag). true: a 7th state delta, the needle's curvature being
  /// kappa (1 + delta).
  bool estimate_curvature = false;
  /// Prior SD of delta at every reset (1, relative). Default: the bench's / the phantom's
  /// trial-to-trial radius spread, 0.35 / 12.1 cm = 2.9 %.
  double curvature_sd = 0.0035 / 0.121;
  /// Random walk of delta, variance per metre inserted (1/m): Q_delta = curvature_psd |u1|.
  /// 0: a random constant per insertion (a uniform medium).
  double curvature_psd = 0.0;
  /// Measurement standard deviations: the NDI Aurora 5-DOF spec (1 mm RMS, 0.5 deg RMS).
  double position_sigma_m = 1e-3;
  double axis_sigma_rad = 0.5 * kDegToRad;   ///< per tangent-plane component
  double angle_sigma_rad = 0.5 * kDegToRad;  ///< per Euler angle, 6-DOF measurements
  /// Initial covariance diagonal used by reset(q0) and the constructor: m^2 and rad^2.
  /// Defaults: 1 mm, 1 deg in alpha/beta, 10 deg in roll (not measured; only as good as
  /// the bevel's mounting on the rotation stage).
  Vector6d p0_diag = (Vector6d() << 1e-6, 1e-6, 1e-6, kDegToRad* kDegToRad, kDegToRad* kDegToRad,
                      100.0 * kDegToRad * kDegToRad)
                         .finished();
  /// Chi-square innovation gate: refuse an update whose NIS exceeds the p-quantile of
  /// chi2(m), m the measurement dimension (5 or 6).
  bool gate_enabled = true;
  double gate_probability = 0.9999;
  /// Longest RK4 sub-step (s): a longer predict() is split into equal sub-steps.
  double max_step_s = 0.025;
  /// Longest single predict() (s); beyond it the call is refused rather than spinning
  /// for max_prediction_s / max_step_s sub-steps on a bogus dt.
  double max_prediction_s = 60.0;
  /// Singularity guard on the Euler state (see header comment).
  double min_cos_beta = 1e-3;
  /// A 5-DOF axis whose norm differs from 1 by more than this is a garbled sample.
  double axis_norm_tolerance = 0.05;

  /// True if usable; otherwise false and, if why != nullptr, the offending field and why.
  bool IsValid(std::string* why) const;
};

enum class PredictStatus {
  kOk,
  kInvalidInput,     ///< non-finite input, dt < 0 or dt > max_prediction_s; nothing changed
  kNearSingularity,  ///< stopped early at |cos beta| < min_cos_beta
};

enum class UpdateReason {
  kAccepted,
  kNonFinite,  ///< NaN/Inf in the measurement
  kBadAxis,    ///< 5-DOF axis norm outside 1 +- axis_norm_tolerance
  kGated,      ///< NIS above the chi-square gate
  kNumerical,  ///< innovation covariance not positive definite
};
const char* to_string(UpdateReason reason);
const char* to_string(PredictStatus status);

struct UpdateResult {
  bool accepted = false;
  double nis = 0.0;  ///< normalised innovation squared (NaN if not computable)
  int dof = 0;       ///< measurement dimension: 5 or 6
  UpdateReason reason = UpdateReason::kAccepted;
};

struct NeedleEkfCounters {
  std::uint64_t predictions = 0;       ///< predict() calls that propagated
  std::uint64_t predict_rejected = 0;  ///< PredictStatus::kInvalidInput
  std::uint64_t predict_singular = 0;  ///< PredictStatus::kNearSingularity
  std::uint64_t updates_accepted = 0;
  std::uint64_t rejected_non_finite = 0;
  std::uint64_t rejected_bad_axis = 0;
  std::uint64_t rejected_gated = 0;
  std::uint64_t rejected_numerical = 0;
  /// Rejections since the last accepted update; a long run of gated samples means the
  /// filter has lost the needle and the owner should reset it from a measurement.
  std::uint64_t consecutive_rejections = 0;
  std::uint64_t rejected_total() const {
    return rejected_non_finite + rejected_bad_axis + rejected_gated + rejected_numerical;
  }
};

/// Where the 5-DOF sensor's report sits relative to the tip, in the tip frame: the driver
/// reports position p + R m and coil axis R a0 for a tip at (p, R). The shaft behind the
/// tip is fixed by the inputs (insertion and rotation history), not by the state, so m and
/// a0 are constants of an update.
struct SensorOffset {
  Eigen::Vector3d m = Eigen::Vector3d::Zero();     ///< m, reported position in the tip frame
  Eigen::Vector3d a0 = Eigen::Vector3d::UnitZ();   ///< unit coil axis in the tip frame
};
class NeedleEkf {
 public:
  using Options = NeedleEkfOptions;

  /// Throws std::invalid_argument naming the bad field if !options.IsValid().
  /// Starts at q = 0 with P = diag(options.p0_diag).
  explicit NeedleEkf(const Options& options = Options());

  /// Restart from q0 with covariance P0 (symmetric positive definite). Returns false and
  /// leaves the filter unchanged if q0 or P0 is non-finite or P0 is not SPD. Counters are
  /// kept (they describe the filter's life, not one run). With estimate_curvature the
  /// curvature error restarts at delta = 0 with variance curvature_sd^2, uncorrelated.
  bool reset(const State& q0, const Covariance& P0);
  bool reset(const State& q0);  ///< P0 = diag(options().p0_diag)

  /// Propagate by dt seconds with constant u1 (m/s), u2 (rad/s) and kappa (1/m): the
  /// nominal curvature; with estimate_curvature the model uses kappa * curvature_scale().
  PredictStatus predict(double u1, double u2, double kappa, double dt);

  /// Discrete update at the current time (call predict() up to the sample time first).
  /// With coil_offset > 0 a 5-DOF update predicts the coil from the shaft behind the tip:
  /// the insertion and rotation increments (and curvature) of the predictions over the
  /// last coil_offset of insertion, straight behind the entry before that.
  UpdateResult update(const Measurement& z);

  const State& state() const { return q_; }
  /// Covariance of the 6 pose states (the marginal block in the curvature mode).
  Covariance covariance() const { return P_.topLeftCorner<6, 6>(); }
  /// 7 x 7 with delta last (its row and column zero in the 6-state mode).
  const FullCovariance& full_covariance() const { return P_; }
  /// 1 + delta: the needle's curvature over the kappa passed to predict() (1 without
  /// estimate_curvature), and its variance (0 then).
  double curvature_scale() const { return 1.0 + delta_; }
  double curvature_scale_variance() const { return P_(6, 6); }
  bool estimates_curvature() const { return options_.estimate_curvature; }
  const NeedleEkfCounters& counters() const { return counters_; }
  const Options& options() const { return options_; }
  /// Where the sensor's report sits in the current tip frame (from the shaft history, at
  /// the current curvature_scale()).
  SensorOffset sensor_offset() const;
  /// The same with the recorded curvatures scaled by `curvature_scale`; if d_dscale is not
  /// null it receives d m / d scale and d a0 / d scale (the exponential's derivative to
  /// first order in each sub-step's twist: relative error ~|xi|^2 / 12, xi one sub-step).
  SensorOffset sensor_offset(double curvature_scale, SensorOffset* d_dscale) const;
  /// Gate thresholds in use: chi2 quantile at gate_probability for 5 and 6 DOF
  /// (+inf with the gate disabled).
  double gate_threshold(int dof) const { return dof == 5 ? gate5_ : gate6_; }

  /// Normalised estimation error squared of the current estimate against a true state:
  /// e^T P^-1 e with e = state_error(truth, state()) and P = covariance() (the 6 pose
  /// states in both modes: chi2(6) for a consistent filter). NaN if P is not SPD.
  double nees(const State& truth) const;

 private:
  Options options_;
  double gate5_ = 0.0;
  double gate6_ = 0.0;
  State q_ = State::Zero();
  double delta_ = 0.0;  // relative curvature error (0 and unused in the 6-state mode)
  FullCovariance P_ = FullCovariance::Zero();
  // Shaft history for the coil-offset model: the (dl, dtheta, kappa) of each RK4 sub-step
  // over the last coil_offset of insertion, oldest first, in a fixed ring (no allocation
  // in predict/update). Pure rotations are merged; a full ring drops its oldest step.
  struct ShaftStep {
    double dl, dtheta, kappa;
  };
  static constexpr int kShaftCapacity = 4096;
  void record_shaft_step(double dl, double dtheta, double kappa);
  std::vector<ShaftStep> shaft_;  // kShaftCapacity entries from construction on
  int shaft_head_ = 0, shaft_size_ = 0;
  double shaft_length_ = 0.0;
  NeedleEkfCounters counters_;
};

// ---- Measurement model pieces, public so that tests and simulators share them. ----

// The coil axis itself is needle::heading(q) = R(q) e3; angles wrap with
// needle::wrap_angle, to (-pi, pi].

/// a - b with the three angle differences wrapped to (-pi, pi].
State state_error(const State& a, const State& b);
/// d g1(q, kappa (1 + delta)) / d delta = kappa dg1/dkappa (g1 is linear in kappa; the
/// position rows are zero): the F column of the curvature state, per unit u1.
State g1_curvature_derivative(const State& q, double kappa);
/// d heading(q) / dq (3x6; the gamma column is zero: roll does not move the axis).
Eigen::Matrix<double, 3, 6> heading_jacobian(const State& q);
/// Orthonormal basis [t1 t2] of the plane orthogonal to the unit vector a, built from the
/// world axis least aligned with a (so it never degenerates); [t1 t2 a] is right-handed.
TangentBasis tangent_basis(const Eigen::Vector3d& a);
/// Log map of the unit sphere at a_ref in basis B = tangent_basis(a_ref): the 2-vector
/// (rad) pointing from a_ref towards the unit vector a, with norm = angle between them.
Eigen::Vector2d axis_residual(const Eigen::Vector3d& a_ref, const TangentBasis& B,
                              const Eigen::Vector3d& a);
/// Inverse of axis_residual: the unit vector reached from a_ref along r (rad) in B.
Eigen::Vector3d axis_exp(const Eigen::Vector3d& a_ref, const TangentBasis& B,
                         const Eigen::Vector2d& r);
/// Jacobian of [position; axis_residual(heading(q^), B, heading(q))] at q = q^, with
/// B = tangent_basis(heading(q^)): the H of a 5-DOF update with the sensor at the tip.
Jacobian5 position_axis_jacobian(const State& q, const TangentBasis& B);

/// d (R(q) v) / d(alpha, beta, gamma) for a vector v fixed in the tip frame (3x3).
Eigen::Matrix3d rotated_vector_jacobian(const State& q, const Eigen::Vector3d& v);

/// The coil `coil_offset` m behind the tip on an arc of curvature kappa inserted without
/// rotation, reported by extrapolating coil_offset along the coil axis.
SensorOffset arc_sensor_offset(double kappa, double coil_offset);
/// The same from a coil pose given in the tip frame (T_tip_coil), reported coil_offset
/// ahead along its axis.
SensorOffset sensor_offset_from_coil(const Eigen::Isometry3d& T_tip_coil, double coil_offset);

struct SensorModel {
  Eigen::Vector3d position;  ///< reported tip position (m), world frame
  Eigen::Vector3d axis;      ///< coil axis (unit), world frame
};
SensorModel sensor_model(const State& q, const SensorOffset& offset);
/// Jacobian of [position; axis_residual(axis(q^), B, axis(q))] of sensor_model at q = q^,
/// with B = tangent_basis(axis(q^)).
Jacobian5 sensor_jacobian(const State& q, const SensorOffset& offset, const TangentBasis& B);

}  // namespace pliant::estimation
