#include "sensing/force_observer/wrench_observer.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <cmath>
#include <stdexcept>

namespace pliant::force_observer {

namespace {
Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}
}  // namespace

Eigen::Matrix<double, 6, 10> payload_regressor(const SensorMotion& m) {
  Eigen::Matrix<double, 6, 10> A = Eigen::Matrix<double, 6, 10>::Zero();
  const Eigen::Matrix3d W = skew(m.omega);
  A.block<3, 1>(0, 0) = -m.specific_force;
  A.block<3, 3>(0, 1) = -(skew(m.alpha) + W * W);
  A.block<3, 3>(0, 4) = Eigen::Matrix3d::Identity();
  A.block<3, 3>(3, 1) = skew(m.specific_force);
  A.block<3, 3>(3, 7) = Eigen::Matrix3d::Identity();
  return A;
}

Vector6d Payload::wrench(const SensorMotion& m) const {
  Eigen::Matrix<double, 10, 1> theta = Eigen::Matrix<double, 10, 1>::Zero();
  theta(0) = mass;
  theta.segment<3>(1) = mass * com;
  return payload_regressor(m) * theta;
}

Eigen::Matrix<double, 6, 10> Payload::regressor(const SensorMotion& m) const { return payload_regressor(m); }

bool PayloadIdentifierOptions::IsValid(std::string* why) const {
  if (!(torque_weight > 0) || !(min_gravity_spread > 0 && min_gravity_spread < M_PI) || min_samples < 10) {
    if (why) *why = "torque_weight > 0, 0 < min_gravity_spread < pi and min_samples >= 10 required";
    return false;
  }
  return true;
}

PayloadIdentifier::PayloadIdentifier(const PayloadIdentifierOptions& o) : o_(o) {
  std::string why;
  if (!o_.IsValid(&why)) throw std::invalid_argument("PayloadIdentifier: " + why);
  clear();
}

void PayloadIdentifier::clear() {
  for (int k = 0; k < 2; ++k) {
    ata_[k].setZero();
    atb_[k].setZero();
    btb_[k] = 0.0;
  }
  n_ = 0;
  dir_scatter_.setZero();
}

void PayloadIdentifier::add(const SensorMotion& motion, const Vector6d& measured) {
  Eigen::Matrix<double, 6, 10> A = payload_regressor(motion);
  Vector6d b = measured;
  A.bottomRows<3>() *= o_.torque_weight;
  b.tail<3>() *= o_.torque_weight;
  for (int k = 0; k < 2; ++k) {
    const auto Ak = A.middleRows<3>(3 * k);
    const auto bk = b.segment<3>(3 * k);
    ata_[k].noalias() += Ak.transpose() * Ak;
    atb_[k].noalias() += Ak.transpose() * bk;
    btb_[k] += bk.squaredNorm();
  }
  const double fn = motion.specific_force.norm();
  if (fn > 1e-6) {
    const Eigen::Vector3d d = motion.specific_force / fn;
    dir_scatter_ += d * d.transpose();
  }
  ++n_;
}

Payload PayloadIdentifier::solve() const {
  if (n_ < o_.min_samples)
    throw std::runtime_error("payload identification: " + std::to_string(n_) + " samples, at least " +
                             std::to_string(o_.min_samples) + " needed");
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(dir_scatter_ / static_cast<double>(n_));
  const double spread = 1.0 - es.eigenvalues()(2);  // (1 - cos theta)/2 for two directions at theta
  const double needed = 0.5 * (1.0 - std::cos(o_.min_gravity_spread));
  if (spread < needed)
    throw std::runtime_error("payload identification: the calibration motion tilts gravity by about " +
                             std::to_string(std::acos(1.0 - 2.0 * spread) * 180.0 / M_PI) + " deg, at least " +
                             std::to_string(o_.min_gravity_spread * 180.0 / M_PI) +
                             " deg are needed to separate the mass from the sensor bias");
  const Eigen::Matrix<double, 10, 10> ata = ata_[0] + ata_[1];
  const Eigen::Matrix<double, 10, 1> atb = atb_[0] + atb_[1];
  Eigen::LDLT<Eigen::Matrix<double, 10, 10>> ldlt(ata);
  if (ldlt.info() != Eigen::Success || ldlt.rcond() < 1e-12)
    throw std::runtime_error("payload identification: singular normal equations (motion not exciting enough)");
  const Eigen::Matrix<double, 10, 1> theta = ldlt.solve(atb);
  // Residuals from the normal equations: r'r = b'b - 2 theta'A'b + theta'A'A theta.
  double rss_k[2];
  for (int k = 0; k < 2; ++k)
    rss_k[k] = std::max(0.0, btb_[k] - 2.0 * theta.dot(atb_[k]) + theta.dot(ata_[k] * theta));
  const double rss = rss_k[0] + rss_k[1];
  const double dof = std::max<double>(1.0, 6.0 * static_cast<double>(n_) - 10.0);
  const double sigma2 = rss / dof;
  Payload p;
  p.mass = theta(0);
  p.com = std::abs(theta(0)) > 1e-9 ? Eigen::Vector3d(theta.segment<3>(1) / theta(0)) : Eigen::Vector3d::Zero();
  p.bias.head<3>() = theta.segment<3>(4);
  p.bias.tail<3>() = theta.segment<3>(7) / o_.torque_weight;
  Eigen::Matrix<double, 10, 10> cov = sigma2 * ldlt.solve(Eigen::Matrix<double, 10, 10>::Identity());
  // Undo the torque-bias scaling in the covariance.
  Eigen::Matrix<double, 10, 1> scale = Eigen::Matrix<double, 10, 1>::Ones();
  scale.segment<3>(7) /= o_.torque_weight;
  p.covariance = scale.asDiagonal() * cov * scale.asDiagonal();
  p.residual_force_rms = std::sqrt(rss_k[0] / (3.0 * static_cast<double>(n_)));
  p.residual_torque_rms = std::sqrt(rss_k[1] / (3.0 * static_cast<double>(n_))) / o_.torque_weight;
  p.samples = n_;
  return p;
}

Eigen::Vector3d specific_force_at_sensor(const Eigen::Vector3d& f_imu, const Eigen::Matrix3d& R_s_imu,
                                         const Eigen::Vector3d& r_imu_s, const Eigen::Vector3d& omega_s,
                                         const Eigen::Vector3d& alpha_s) {
  return R_s_imu * f_imu - alpha_s.cross(r_imu_s) - omega_s.cross(omega_s.cross(r_imu_s));
}

Matrix6d wrench_adjoint_transpose(const Eigen::Isometry3d& T_os) {
  Matrix6d X = Matrix6d::Zero();
  const Eigen::Matrix3d R = T_os.linear();
  X.topLeftCorner<3, 3>() = R;
  X.bottomLeftCorner<3, 3>() = skew(T_os.translation()) * R;
  X.bottomRightCorner<3, 3>() = R;
  return X;
}

MovingAverage::MovingAverage(std::size_t n) : n_(n) {
  if (n_ == 0) throw std::invalid_argument("MovingAverage: window must be >= 1 sample");
}

void MovingAverage::push(const Vector6d& x) {
  buf_.push_back(x);
  sum_ += x;
  if (buf_.size() > n_) {
    sum_ -= buf_.front();
    buf_.pop_front();
  }
  // Re-sum now and then: the running sum's rounding must not drift over hours of samples.
  if (++pushes_since_resum_ >= 100000) {
    pushes_since_resum_ = 0;
    sum_.setZero();
    for (const auto& v : buf_) sum_ += v;
  }
}

void MovingAverage::clear() {
  buf_.clear();
  sum_.setZero();
}

Vector6d MovingAverage::mean() const {
  return buf_.empty() ? Vector6d::Zero() : Vector6d(sum_ / static_cast<double>(buf_.size()));
}

Matrix6d MovingAverage::sample_covariance() const {
  Matrix6d c = Matrix6d::Zero();
  if (buf_.size() < 2) return c;
  const Vector6d mu = mean();
  for (const auto& v : buf_) c.noalias() += (v - mu) * (v - mu).transpose();
  return c / static_cast<double>(buf_.size() - 1);
}

bool TimedBuffer::push(double t, const Eigen::VectorXd& x) {
  if (!std::isfinite(t) || !x.allFinite() || (!t_.empty() && !(t > t_.back())) ||
      (!x_.empty() && x.size() != x_.back().size())) {
    ++rejected_;
    return false;
  }
  t_.push_back(t);
  x_.push_back(x);
  while (t_.size() > 2 && t_.front() < t - horizon_s_) {
    t_.pop_front();
    x_.pop_front();
  }
  return true;
}

bool TimedBuffer::at(double t, Eigen::VectorXd* out) const {
  if (t_.empty() || t < t_.front() || t > t_.back()) return false;
  // Binary search for the interval [t_i, t_{i+1}] holding t.
  std::size_t lo = 0, hi = t_.size() - 1;
  while (hi - lo > 1) {
    const std::size_t mid = (lo + hi) / 2;
    if (t_[mid] <= t) lo = mid; else hi = mid;
  }
  if (hi == lo) {
    *out = x_[lo];
    return true;
  }
  const double w = (t - t_[lo]) / (t_[hi] - t_[lo]);
  *out = (1.0 - w) * x_[lo] + w * x_[hi];
  return true;
}

}  // namespace pliant::force_observer
