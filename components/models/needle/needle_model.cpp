#include "models/needle/needle_model.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace pliant::needle {
namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::Matrix3d skew(const Eigen::Vector3d& w) {
  Eigen::Matrix3d W;
  W << 0.0, -w.z(), w.y(),  //
      w.z(), 0.0, -w.x(),   //
      -w.y(), w.x(), 0.0;
  return W;
}

}  // namespace

double wrap_angle(double a) {
  a = std::remainder(a, 2.0 * kPi);  // [-pi, pi]
  return a <= -kPi ? a + 2.0 * kPi : a;
}

Eigen::Matrix3d rotation(const State& q) {
  const double ca = std::cos(q[3]), sa = std::sin(q[3]);
  const double cb = std::cos(q[4]), sb = std::sin(q[4]);
  const double cg = std::cos(q[5]), sg = std::sin(q[5]);
  Eigen::Matrix3d R;
  R << cb * cg, -cb * sg, sb,                                 //
      ca * sg + sa * sb * cg, ca * cg - sa * sb * sg, -sa * cb,  //
      sa * sg - ca * sb * cg, sa * cg + ca * sb * sg, ca * cb;
  return R;
}

Eigen::Vector3d heading(const State& q) {
  const double ca = std::cos(q[3]), sa = std::sin(q[3]);
  const double cb = std::cos(q[4]), sb = std::sin(q[4]);
  return {sb, -sa * cb, ca * cb};
}

Eigen::Vector3d bend_direction(const State& q) { return -rotation(q).col(1); }

State g1(const State& q, double kappa) {
  const double ca = std::cos(q[3]), sa = std::sin(q[3]);
  const double cb = std::cos(q[4]), sb = std::sin(q[4]);
  const double cg = std::cos(q[5]), sg = std::sin(q[5]);
  // Position rate is the heading R e3; the angle rates solve A(q) [a' b' g'] = (kappa, 0, 0)
  // with A the body-rate matrix of eq. 6.6.
  State d;
  d << sb, -sa * cb, ca * cb, kappa * cg / cb, kappa * sg, -kappa * cg * sb / cb;
  return d;
}

State g2() {
  State d = State::Zero();
  d[5] = 1.0;
  return d;
}

State state_derivative(const State& q, double kappa, double u1, double u2) {
  return g1(q, kappa) * u1 + g2() * u2;
}

StateJacobian g1_jacobian(const State& q, double kappa) {
  const double ca = std::cos(q[3]), sa = std::sin(q[3]);
  const double cb = std::cos(q[4]), sb = std::sin(q[4]);
  const double cg = std::cos(q[5]), sg = std::sin(q[5]);
  const double tb = sb / cb;
  StateJacobian F = StateJacobian::Zero();
  // d/d alpha
  F(1, 3) = -ca * cb;
  F(2, 3) = -sa * cb;
  // d/d beta
  F(0, 4) = cb;
  F(1, 4) = sa * sb;
  F(2, 4) = -ca * sb;
  F(3, 4) = kappa * cg * sb / (cb * cb);
  F(5, 4) = -kappa * cg / (cb * cb);
  // d/d gamma
  F(3, 5) = -kappa * sg / cb;
  F(4, 5) = kappa * cg;
  F(5, 5) = kappa * sg * tb;
  return F;
}

Twist insertion_twist(double kappa, double dl, double dtheta) {
  Twist xi;
  xi << 0.0, 0.0, dl, kappa * dl, 0.0, dtheta;
  return xi;
}

Eigen::Isometry3d se3_exp(const Twist& xi) {
  const Eigen::Vector3d v = xi.head<3>();
  const Eigen::Vector3d w = xi.tail<3>();
  const double t2 = w.squaredNorm();
  const double t = std::sqrt(t2);
  // a = sin t / t, b = (1 - cos t) / t^2, c = (t - sin t) / t^3. Below 1e-2 the direct forms
  // lose digits to cancellation (c most: ~1e-8 relative at 1e-4); the series truncated after
  // t^6 is exact to ~1e-22 there.
  double a, b, c;
  if (t < 1e-2) {
    const double t4 = t2 * t2, t6 = t4 * t2;
    a = 1.0 - t2 / 6.0 + t4 / 120.0 - t6 / 5040.0;
    b = 0.5 - t2 / 24.0 + t4 / 720.0 - t6 / 40320.0;
    c = 1.0 / 6.0 - t2 / 120.0 + t4 / 5040.0 - t6 / 362880.0;
  } else {
    const double s = std::sin(t), co = std::cos(t);
    a = s / t;
    b = (1.0 - co) / t2;
    c = (t - s) / (t2 * t);
  }
  const Eigen::Matrix3d W = skew(w);
  const Eigen::Matrix3d W2 = W * W;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Matrix3d::Identity() + a * W + b * W2;
  T.translation() = (Eigen::Matrix3d::Identity() + b * W + c * W2) * v;
  return T;
}

Eigen::Isometry3d pose(const State& q) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = rotation(q);
  T.translation() = q.head<3>();
  return T;
}

State state_from_pose(const Eigen::Isometry3d& T) {
  const Eigen::Matrix3d& R = T.linear();
  State q;
  q.head<3>() = T.translation();
  const double cb = std::hypot(R(0, 0), R(0, 1));
  q[4] = std::atan2(R(0, 2), cb);
  if (cb > 1e-12) {
    q[3] = std::atan2(-R(1, 2), R(2, 2));
    q[5] = std::atan2(-R(0, 1), R(0, 0));
  } else {
    // Gimbal lock: with gamma = 0, R = Rx(alpha) Ry(+-pi/2) and column 2 is (0, ca, sa).
    q[3] = std::atan2(R(2, 1), R(1, 1));
    q[5] = 0.0;
  }
  return q;
}

State state_from_pose(const Eigen::Isometry3d& T, const State& reference) {
  State q = state_from_pose(T);
  q[3] = reference[3] + wrap_angle(q[3] - reference[3]);
  q[5] = reference[5] + wrap_angle(q[5] - reference[5]);
  return q;
}

State propagate(const State& q, double kappa, double dl, double dtheta) {
  const Eigen::Isometry3d T = pose(q) * se3_exp(insertion_twist(kappa, dl, dtheta));
  return state_from_pose(T, q);
}

CurvatureProfile::CurvatureProfile(double kappa) : kappas_{kappa} {}

CurvatureProfile::CurvatureProfile(std::vector<double> breaks, std::vector<double> kappas)
    : breaks_(std::move(breaks)), kappas_(std::move(kappas)) {
  if (kappas_.size() != breaks_.size() + 1) {
    throw std::invalid_argument("CurvatureProfile: kappas.size() (" +
                                std::to_string(kappas_.size()) +
                                ") must be breaks.size() + 1 (" +
                                std::to_string(breaks_.size() + 1) + ")");
  }
  for (std::size_t i = 0; i < breaks_.size(); ++i) {
    if (!std::isfinite(breaks_[i]) || (i > 0 && !(breaks_[i] > breaks_[i - 1]))) {
      throw std::invalid_argument("CurvatureProfile: breaks[" + std::to_string(i) +
                                  "] must be finite and greater than breaks[i-1]");
    }
  }
  for (std::size_t i = 0; i < kappas_.size(); ++i) {
    if (!std::isfinite(kappas_[i])) {
      throw std::invalid_argument("CurvatureProfile: kappas[" + std::to_string(i) +
                                  "] must be finite");
    }
  }
}

std::size_t CurvatureProfile::layer_of(double s) const {
  return static_cast<std::size_t>(std::upper_bound(breaks_.begin(), breaks_.end(), s) -
                                  breaks_.begin());
}

double CurvatureProfile::kappa_at(double s) const { return kappas_[layer_of(s)]; }

State propagate(const State& q, const CurvatureProfile& profile, ProfileAxis axis, double s0,
                double dl, double dtheta, const Eigen::Vector3d& depth_axis,
                double tolerance) {
  if (!(dl > 0.0)) {
    return propagate(q, profile.kappa_at(axis == ProfileAxis::kArcLength
                                             ? s0
                                             : depth_axis.dot(q.head<3>())),
                     dl, dtheta);
  }
  const double rate = dtheta / dl;  // rotation per unit arc, constant over the step
  const auto& br = profile.breaks();
  State cur = q;
  double done = 0.0;

  if (axis == ProfileAxis::kArcLength) {
    while (done < dl) {
      const double s = s0 + done;
      const std::size_t layer = profile.layer_of(s);
      const double end = layer < br.size() ? std::min(dl, br[layer] - s0) : dl;
      const double piece = end - done;
      cur = propagate(cur, profile.kappas()[layer], piece, rate * piece);
      done = end;
    }
    return cur;
  }

  // Depth-indexed: each piece is tried to the end of the step; if it ends in another
  // layer, the first crossing is bracketed by bisection on the piece's arc length.
  for (int pieces = 0; done < dl; ++pieces) {
    const std::size_t layer = profile.layer_of(depth_axis.dot(cur.head<3>()));
    const double kappa = profile.kappas()[layer];
    const double rest = dl - done;
    const State full = propagate(cur, kappa, rest, rate * rest);
    // Past ~2 pieces per boundary something is degenerate (tolerance below round-off);
    // finishing the step in the current layer bounds the work.
    if (profile.layer_of(depth_axis.dot(full.head<3>())) == layer ||
        pieces > 4 * static_cast<int>(br.size()) + 8) {
      return full;
    }
    double lo = 0.0, hi = rest;
    while (hi - lo > tolerance) {
      const double mid = 0.5 * (lo + hi);
      const State m = propagate(cur, kappa, mid, rate * mid);
      if (profile.layer_of(depth_axis.dot(m.head<3>())) == layer) {
        lo = mid;
      } else {
        hi = mid;
      }
    }
    cur = propagate(cur, kappa, hi, rate * hi);
    done += hi;
  }
  return cur;
}

}  // namespace pliant::needle
