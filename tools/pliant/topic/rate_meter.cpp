#include "tools/pliant/topic/rate_meter.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace pliant::topic {

RateMeter::RateMeter(std::size_t window) : window_(window) {
  if (window < 2) throw std::invalid_argument("the rate window needs at least 2 samples");
}

void RateMeter::add(std::int64_t arrival_ns, std::size_t bytes) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!arrivals_.empty()) arrival_ns = std::max(arrival_ns, arrivals_.back().ns);
  arrivals_.push_back({arrival_ns, bytes});
  while (arrivals_.size() > window_) arrivals_.pop_front();
  ++total_;
}

std::uint64_t RateMeter::total() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return total_;
}

RateStats RateMeter::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  RateStats s;
  s.total = total_;
  s.window = arrivals_.size();
  if (arrivals_.empty()) return s;
  s.last_arrival_ns = arrivals_.back().ns;

  std::size_t size_sum = 0;
  s.size_min_bytes = std::numeric_limits<std::size_t>::max();
  for (const auto& a : arrivals_) {
    size_sum += a.bytes;
    s.size_min_bytes = std::min(s.size_min_bytes, a.bytes);
    s.size_max_bytes = std::max(s.size_max_bytes, a.bytes);
  }
  s.size_mean_bytes = static_cast<double>(size_sum) / static_cast<double>(arrivals_.size());
  if (arrivals_.size() < 2) return s;

  const double span_s = static_cast<double>(arrivals_.back().ns - arrivals_.front().ns) * 1e-9;
  const std::size_t periods = arrivals_.size() - 1;
  double sum = 0, sum_sq = 0;
  s.period_min_s = std::numeric_limits<double>::infinity();
  s.period_max_s = 0;
  for (std::size_t i = 1; i < arrivals_.size(); ++i) {
    const double p = static_cast<double>(arrivals_[i].ns - arrivals_[i - 1].ns) * 1e-9;
    sum += p;
    sum_sq += p * p;
    s.period_min_s = std::min(s.period_min_s, p);
    s.period_max_s = std::max(s.period_max_s, p);
  }
  s.period_mean_s = sum / static_cast<double>(periods);
  s.period_std_s = std::sqrt(std::max(0.0, sum_sq / static_cast<double>(periods) - s.period_mean_s * s.period_mean_s));
  // Samples that arrive in the same clock tick give a zero span: no rate can be stated yet.
  if (span_s <= 0) return s;
  s.valid = true;
  s.rate_hz = static_cast<double>(periods) / span_s;
  // The first sample opens the span; only the bytes that arrived within it count.
  s.bytes_per_s = static_cast<double>(size_sum - arrivals_.front().bytes) / span_s;
  return s;
}

}  // namespace pliant::topic
