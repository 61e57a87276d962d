#pragma once
// The deployment clock. `wall`: the system clock (ns since the Unix epoch). `sim`: the time
// the deployment's clock master gives on pliant/clock. Sim time stands still until the master
// is active; every timer and stamp of a component follows it. The master drives it in one of
// three modes (deployment attribute clock_mode, `pliant launch --clock-mode`; default free, the
// cheap one; a deployment that needs reproducible runs or a loop delay that does not depend on
// the machine's load says clock_mode="lockstep", e.g. deployments/internal_point.xml):
//
// lockstep  Time grants. The master publishes "advance to t" (grant g, round 0): each follower
//           runs every periodic activity due up to t, each with the clock set to its own due
//           instant, and replies on pliant/clock_done with its next due instant (round 0 runs
//           activities only: what they and the other participants' activities write at this
//           instant is queued at every reader before round 1 goes out, so round 1 delivers it in
//           port order, not in whichever writer happened to be quicker). Once every participant
//           replied, the master sends round 1, 2, ... of the same grant (deliver the samples that
//           arrived to the on-sample callbacks, clock at t, port by port) until the instant is
//           settled: every reply counts the deliveries its component owes (each sample written
//           since its previous reply times the readers matched to it, at least one per sample)
//           plus its inputs holding one (ClockDone::delivered carries that count), and a round
//           in which that is 0 everywhere (the master's own share too) leaves nothing to
//           deliver: what was published before it was delivered in it. The master runs its
//           share of a later round before sending it; when it took exactly the deliveries the
//           followers owe and wrote nothing, every sample went to it and the instant settles
//           without another round (docs/performance.md). An instant whose samples make one hop
//           (timers write, callbacks only read) takes at most 2 rounds, one whose timers write
//           nothing takes 1; at most 256 (an on-sample loop, logged). Only then does the
//           master grant the next instant at which any
//           participant has an activity due (idle time is skipped), at most 1 s ahead, and
//           never faster than real_time_factor (a ceiling here: nobody falls behind, a slow
//           participant slows the run). On-sample callbacks run only inside rounds, never at
//           whatever sim time a sample happens to arrive.
//           Guarantee (one host): a sample written while handling grant t reaches its reader's
//           callback, stamped <= t, before that reader runs anything due after t. Why: the
//           writer replies after its write; the sample is then already queued at the reader's
//           unicast port (shared memory or loopback UDP: one FIFO per participant, written
//           synchronously by write()), ahead of the next round the master sends to the same
//           port only after that reply; so the reader takes it in that round at the latest, and
//           a round in which nobody delivered anything leaves nothing in flight. Hence a
//           deployment whose inputs do not depend on wall time gives the same outputs run after
//           run (integration/clock_test.cpp), and a recorded run replays bit for bit into a
//           component (`pliant play --clock lockstep`, integration/replay_regression_test.cpp).
//           Not covered: samples of one instant from *different* writers on the *same* port
//           reach it in arrival order (a component that depends on that order is not
//           reproducible); with two transports at once
//           (PLIANT_TRANSPORT=shm+udp, the default, sends each same-host sample over both) the
//           copy a reader takes may still be in the other receive thread when the round behind
//           it arrives, so reproducible runs want one transport (shm or udp); across hosts the transports do not
//           order a sample before a later round (it may fall into the next grant); data-sharing
//           topics (the `large` profile) are notified outside the port queue. The ports'
//           acknowledgments are not waited for: Fast DDS acknowledges at the writer's next
//           heartbeat, seconds later. A participant that answers no round for 5 s wall
//           (killed, hung) is not waited for until it answers again.
//           Long computations: an activity a component declares long-running
//           (Component::declare_long_running(activity, max_wall_s): a fit, a solver) may take
//           longer. While it runs inside a round, the follower's heartbeat thread sends the
//           master a busy note twice a second (a clock_done whose round has the top bit set, in
//           the container's name for a container member), and the master keeps waiting: sim
//           time stands through the computation and the guarantee above holds unchanged. The 5 s
//           then count from the last note, so a process that dies or stops (no heartbeat)
//           is still excluded, and an activity that runs past its declared bound stops the notes
//           and is treated as hung. An undeclared activity still running after 3 s is named in a
//           warning (declare it, or move the work off the rounds).
//           Cost per follower: one or more clock samples per instant at which something is
//           due (one round per hop of an on-sample chain), none per step. A follower whose
//           round would do nothing (nothing due, no input waiting, no work outside rounds since
//           its reply) is answered by its DDS thread (or its container's hub) without waking its
//           executor; the master's executor wakes once per round, at the last reply it waits for.
//           PLIANT_LOCKSTEP_COMPAT=1 restores the earlier cost (a quiet round after the settling
//           one, a master wake-up per reply, no idle answers) and =2 the published-count rules
//           before the deliveries-owed ones, for benchmarks of one build.
// free      The master publishes a time reference (sim ns at wall ns, real_time_factor) when
//           it starts and five times per wall second; every process extrapolates its clock
//           from it (monotonic) and fires its timers on the wall instants that map to their
//           due times. rtf is a target; nobody waits, a loaded process runs late. Cost per
//           follower: 5 samples per wall second, whatever the step or the rtf.
// ticks     Legacy, kept so benchmarks can compare in one run: one sample per sim_step to every
//           process (1000 samples/s per process for a 5 ms step at rtf 5).
//
// A respawned master resumes from the deployment's current time: the followers hold it (their
// latched clock_done and their status carry their clock) and the new master starts from the
// largest; in free mode the followers' clocks run on the last reference meanwhile, in lockstep
// they stand at the last grant. A respawned lockstep follower joins at the run's time: its
// clock moves to its first grant, and the samples it took before it was active (each input's
// newest; a latched target, a sensor stream's last frame) reach their callbacks in that grant's
// round, never at activation, when its clock still stands at 0 (integration/clock_test.cpp).

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <stdexcept>

namespace pliant::runtime {

/// What every lockstep master honours (the runtime's, `pliant play --clock lockstep`'s), in
/// wall time: a round is resent after kResendNs to those who have not answered; a participant
/// that answers no round for kTimeoutNs is not waited for until it answers again, counted from
/// its last busy note when it sends them; a note older than kBusyFreshNs no longer stands for a
/// live follower (its heartbeat sends one every 0.5 s). A clock_done whose round has
/// kBusyRoundFlag set is a busy note, not a reply (at most 256 rounds per grant: a real round
/// never has the bit).
namespace lockstep {
inline constexpr std::int64_t kResendNs = 100'000'000;
inline constexpr std::int64_t kTimeoutNs = 5'000'000'000;
inline constexpr std::int64_t kBusyFreshNs = 1'200'000'000;
inline constexpr std::uint32_t kBusyRoundFlag = 0x8000'0000u;
}  // namespace lockstep

enum class ClockKind { kWall, kSim };
/// How a sim clock is driven (see the header comment). Wall clocks ignore it.
enum class ClockMode { kLockstep, kFree, kTicks };
/// "lockstep", "free", "ticks".
inline const char* to_string(ClockMode mode) {
  switch (mode) {
    case ClockMode::kLockstep: return "lockstep";
    case ClockMode::kFree: return "free";
    case ClockMode::kTicks: return "ticks";
  }
  return "lockstep";
}

class Clock {
 public:
  explicit Clock(ClockKind kind = ClockKind::kWall, ClockMode mode = ClockMode::kFree) : kind_(kind), mode_(mode) {}
  ClockKind kind() const { return kind_; }
  /// How a sim clock advances (meaningless for a wall clock); a follower learns it from the
  /// master's samples (set_mode).
  ClockMode mode() const { return mode_.load(std::memory_order_acquire); }
  void set_mode(ClockMode mode) { mode_.store(mode, std::memory_order_release); }
  /// Whether time can pass while a component waits inside one of its activities: false only
  /// on a lockstep sim clock, which stands until every participant has answered the round.
  /// A device emulator pacing bytes on this clock must not wait for it then.
  bool runs_while_waiting() const { return kind_ == ClockKind::kWall || mode() != ClockMode::kLockstep; }
  /// ns on the deployment clock. A sim clock with a free-mode reference extrapolates it, and
  /// never returns less than it returned before.
  std::int64_t now_ns() const {
    if (kind_ == ClockKind::kWall) return wall_ns();
    const std::int64_t set = sim_ns_.load(std::memory_order_acquire);
    if (!has_reference_.load(std::memory_order_acquire)) return set;
    std::int64_t ref_ns = 0, ref_wall = 0;
    double rate = 0.0;
    {
      std::lock_guard<std::mutex> lock(reference_mutex_);
      ref_ns = ref_ns_;
      ref_wall = ref_wall_ns_;
      rate = rate_;
    }
    const std::int64_t v =
        std::max(set, ref_ns + static_cast<std::int64_t>(static_cast<double>(wall_ns() - ref_wall) * rate));
    std::int64_t seen = last_ns_.load(std::memory_order_relaxed);
    while (v > seen && !last_ns_.compare_exchange_weak(seen, v, std::memory_order_relaxed)) {
    }
    return std::max(v, seen);
  }
  double now_s() const { return static_cast<double>(now_ns()) * 1e-9; }
  /// Sim clocks only: the latest granted / published sim time (monotonic; older values are ignored).
  void advance_to(std::int64_t ns) {
    std::int64_t cur = sim_ns_.load(std::memory_order_relaxed);
    while (ns > cur && !sim_ns_.compare_exchange_weak(cur, ns, std::memory_order_release)) {
    }
  }
  /// Sim clocks only (free mode): from now on the clock runs at `rate` sim s per wall s from
  /// `sim_ns` at `wall_ns` (system clock). A reference behind what the clock already showed
  /// holds the clock until the reference catches up (it never goes back).
  void set_reference(std::int64_t sim_ns, std::int64_t at_wall_ns, double rate) {
    if (!(rate > 0)) throw std::invalid_argument("Clock::set_reference: rate must be > 0");
    {
      std::lock_guard<std::mutex> lock(reference_mutex_);
      ref_ns_ = sim_ns;
      ref_wall_ns_ = at_wall_ns;
      rate_ = rate;
    }
    has_reference_.store(true, std::memory_order_release);
  }
  bool has_reference() const { return has_reference_.load(std::memory_order_acquire); }
  /// Free mode: wall ns (steady clock) from now until the clock shows `sim_ns`; 0 if it already
  /// does; -1 when the clock does not run by itself (no reference, or a wall clock).
  std::int64_t wall_ns_until(std::int64_t sim_ns) const {
    if (kind_ != ClockKind::kSim || !has_reference()) return -1;
    const std::int64_t now = now_ns();
    if (sim_ns <= now) return 0;
    double rate = 0.0;
    {
      std::lock_guard<std::mutex> lock(reference_mutex_);
      rate = rate_;
    }
    return static_cast<std::int64_t>(std::ceil(static_cast<double>(sim_ns - now) / rate));
  }
  bool has_started() const { return kind_ == ClockKind::kWall || now_ns() > 0; }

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
  std::atomic<ClockMode> mode_;
  std::atomic<std::int64_t> sim_ns_{0};
  mutable std::atomic<std::int64_t> last_ns_{0};
  std::atomic<bool> has_reference_{false};
  mutable std::mutex reference_mutex_;
  std::int64_t ref_ns_ = 0, ref_wall_ns_ = 0;
  double rate_ = 1.0;
};

/// A fixed-step integrator on the deployment clock: the physics of a bench steps at `step_s`
/// whatever rate the activity that drives it runs at (and however far a sim-clock grant
/// jumps). `advance(now, step)` calls `step(t, dt)` for every whole step in [time(), now]
/// (t = the step's start), at most `max_steps` of them per call; if more are due the
/// integrator skips to `now` and reports how far it fell behind (the caller logs it).
///
///   integrator_.reset(now_s());                                   // on activation
///   const auto r = integrator_.advance(now_s(), [&](double t, double dt) { sim_->step(dt); });
///   if (r.skipped_s > 0) log().warn("physics fell behind by {:.3f} s", r.skipped_s);
class FixedStepIntegrator {
 public:
  struct Result {
    int steps = 0;          ///< steps run by this call
    double skipped_s = 0.0; ///< > 0: more than max_steps were due; the integrator jumped this far
  };
  explicit FixedStepIntegrator(double step_s = 1e-3, int max_steps = 1000) { configure(step_s, max_steps); }
  /// Throws std::invalid_argument unless step_s > 0 and max_steps >= 1.
  void configure(double step_s, int max_steps = 1000) {
    if (!(step_s > 0) || !std::isfinite(step_s)) throw std::invalid_argument("FixedStepIntegrator: step must be > 0 s");
    if (max_steps < 1) throw std::invalid_argument("FixedStepIntegrator: max_steps must be >= 1");
    step_s_ = step_s;
    max_steps_ = max_steps;
  }
  void reset(double t_s) { time_s_ = t_s; }
  double time() const { return time_s_; }
  double step() const { return step_s_; }
  std::uint64_t skips() const { return skips_; }

  template <class Step>
  Result advance(double now_s, Step&& step) {
    Result r;
    // The tolerance keeps a step that ends exactly at `now` (in ns rounding) from slipping.
    const double eps = 1e-9 * step_s_;
    while (time_s_ + step_s_ <= now_s + eps && r.steps < max_steps_) {
      step(time_s_, step_s_);
      time_s_ += step_s_;
      ++r.steps;
    }
    if (time_s_ + step_s_ <= now_s) {
      r.skipped_s = now_s - time_s_;
      time_s_ = now_s;
      ++skips_;
    }
    return r;
  }

 private:
  double step_s_ = 1e-3;
  int max_steps_ = 1000;
  double time_s_ = 0.0;
  std::uint64_t skips_ = 0;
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
