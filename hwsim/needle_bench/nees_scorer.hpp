#pragma once
// NEES of published needle state estimates against the bench's truth, for needle_metrics.
// The estimate and the truth arrive at different instants (EKF updates at the tracker's
// frames and 10 Hz predictions; truth at truth_rate), so the truth is interpolated
// linearly to each estimate's stamp from a short history: at 2 rad/s of bevel rotation a
// 20 ms mismatch alone would be 40 mrad of roll, more than the filter's roll sigma.
// Pure (Eigen + the needle model); no DDS.
#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <array>
#include <cmath>
#include <cstdint>

#include "models/needle/needle_model.hpp"

namespace pliant::hwsim {

class NeesScorer {
 public:
  using State = Eigen::Matrix<double, 6, 1>;
  using Covariance = Eigen::Matrix<double, 6, 6>;

  /// chi2(6) 2.5 % and 97.5 % quantiles: a consistent filter's single NEES falls between
  /// them 95 % of the time.
  static constexpr double kChi2_6_Lo = 1.2373442457912;
  static constexpr double kChi2_6_Hi = 14.449375335447;

  /// A truth sample at t (s). Older-than-newest samples are ignored.
  void add_truth(double t, const State& q) {
    if (!std::isfinite(t) || !q.allFinite()) return;
    if (size_ > 0 && t <= ring_[index(size_ - 1)].t) return;
    if (size_ == kCapacity) {
      head_ = (head_ + 1) % kCapacity;
      --size_;
    }
    ring_[index(size_)] = {t, q};
    ++size_;
  }

  /// Scores one estimate (q, row-major P) stamped t. Returns false (not counted) when the
  /// truth does not bracket t, or P is not positive definite, or a value is non-finite.
  bool add_estimate(double t, const State& q, const Covariance& P) {
    State truth;
    if (!q.allFinite() || !P.allFinite() || !truth_at(t, &truth)) return false;
    State e = truth - q;
    for (int i = 3; i < 6; ++i) e[i] = needle::wrap_angle(e[i]);
    const Eigen::LLT<Covariance> llt(0.5 * (P + P.transpose()));
    if (llt.info() != Eigen::Success) return false;
    const double nees = e.dot(llt.solve(e));
    sum_ += nees;
    ++count_;
    if (nees >= kChi2_6_Lo && nees <= kChi2_6_Hi) ++inside_;
    return true;
  }

  std::uint64_t count() const { return count_; }
  double mean() const { return count_ ? sum_ / static_cast<double>(count_) : std::nan(""); }
  /// Share of scored estimates inside the chi2(6) 95 % region.
  double share_inside() const { return count_ ? static_cast<double>(inside_) / static_cast<double>(count_) : std::nan(""); }

 private:
  static constexpr int kCapacity = 256;
  struct Sample {
    double t = 0.0;
    State q = State::Zero();
  };
  int index(int i) const { return (head_ + i) % kCapacity; }
  bool truth_at(double t, State* out) const {
    if (size_ < 2 || t < ring_[index(0)].t || t > ring_[index(size_ - 1)].t) return false;
    int i = size_ - 2;
    while (i > 0 && ring_[index(i)].t > t) --i;
    const Sample& a = ring_[index(i)];
    const Sample& b = ring_[index(i + 1)];
    const double w = (t - a.t) / (b.t - a.t);
    State d = b.q - a.q;
    for (int k = 3; k < 6; ++k) d[k] = needle::wrap_angle(d[k]);
    *out = a.q + w * d;
    return true;
  }
  std::array<Sample, kCapacity> ring_{};
  int head_ = 0, size_ = 0;
  double sum_ = 0.0;
  std::uint64_t count_ = 0, inside_ = 0;
};

}  // namespace pliant::hwsim
