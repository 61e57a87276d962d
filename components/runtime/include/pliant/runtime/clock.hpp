#pragma once
// The deployment clock. `wall`: the system clock (ns since the Unix epoch). `sim`: the time
// published on pliant/clock by the deployment's clock master; it stands still until the
// master is active, then advances in steps of `sim_step`, `real_time_factor` times faster
// than real time. Every timer and stamp of a component follows this clock.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>

namespace pliant::runtime {

enum class ClockKind { kWall, kSim };

class Clock {
 public:
  explicit Clock(ClockKind kind = ClockKind::kWall) : kind_(kind) {}
  ClockKind kind() const { return kind_; }
  /// ns on the deployment clock.
  std::int64_t now_ns() const {
    if (kind_ == ClockKind::kWall) return wall_ns();
    return sim_ns_.load(std::memory_order_acquire);
  }
  double now_s() const { return static_cast<double>(now_ns()) * 1e-9; }
  /// Sim clocks only: the latest published sim time (monotonic; older values are ignored).
  void advance_to(std::int64_t ns) {
    std::int64_t cur = sim_ns_.load(std::memory_order_relaxed);
    while (ns > cur && !sim_ns_.compare_exchange_weak(cur, ns, std::memory_order_release)) {
    }
  }
  bool has_started() const { return kind_ == ClockKind::kWall || sim_ns_.load() > 0; }

  static std::int64_t wall_ns() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
        .count();
  }
  static std::int64_t steady_ns() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
  }

 private:
  ClockKind kind_;
  std::atomic<std::int64_t> sim_ns_{0};
};

/// Wakes a component's executor from DDS listener threads, the signal thread and the clock.
class WakeSignal {
 public:
  void notify() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ++generation_;
    }
    cv_.notify_one();
  }
  /// Waits until notified after `seen` or until the steady-clock deadline; returns the generation.
  std::uint64_t wait_until(std::uint64_t seen, std::chrono::steady_clock::time_point deadline) {
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait_until(lock, deadline, [&] { return generation_ != seen; });
    return generation_;
  }
  std::uint64_t generation() {
    std::lock_guard<std::mutex> lock(mutex_);
    return generation_;
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::uint64_t generation_ = 0;
};

}  // namespace pliant::runtime
