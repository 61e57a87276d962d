#pragma once
// Arrival statistics for `pliant topic hz` and `pliant topic bw`, over a sliding window of
// the last N samples. Pure (no DDS): arrivals are fed with their own timestamps.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <mutex>

namespace pliant::topic {

struct RateStats {
  std::uint64_t total = 0;       ///< samples seen since start
  std::size_t window = 0;        ///< samples in the window the figures below are computed on
  bool valid = false;            ///< at least two samples in the window (one period)
  double rate_hz = 0;            ///< (window - 1) / (last - first arrival)
  double period_mean_s = 0;      ///< statistics of the inter-arrival periods in the window
  double period_min_s = 0;
  double period_max_s = 0;
  double period_std_s = 0;       ///< population standard deviation
  double bytes_per_s = 0;        ///< bytes of the samples after the first / (last - first arrival)
  double size_mean_bytes = 0;    ///< serialized sample sizes in the window
  std::size_t size_min_bytes = 0;
  std::size_t size_max_bytes = 0;
  std::int64_t last_arrival_ns = 0;
};

/// Thread-safe: DDS threads add arrivals while the printing thread reads statistics.
class RateMeter {
 public:
  /// window >= 2 samples; throws std::invalid_argument otherwise.
  explicit RateMeter(std::size_t window);

  /// One sample of `bytes` serialized bytes arrived at `arrival_ns` (a monotonic clock).
  /// Arrivals must not go back in time; an earlier timestamp is clamped to the last one.
  void add(std::int64_t arrival_ns, std::size_t bytes);

  RateStats stats() const;
  std::uint64_t total() const;

 private:
  struct Arrival {
    std::int64_t ns;
    std::size_t bytes;
  };
  const std::size_t window_;
  mutable std::mutex mutex_;
  std::deque<Arrival> arrivals_;
  std::uint64_t total_ = 0;
};

}  // namespace pliant::topic
