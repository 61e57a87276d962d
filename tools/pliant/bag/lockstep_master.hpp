#pragma once
// The lockstep clock master of `pliant play --clock lockstep`: it drives the sim-time
// followers on the domain with the runtime's lockstep protocol (components/runtime/include/
// pliant/runtime/clock.hpp), from outside any deployment. A grant "advance to t" goes out on
// pliant/clock as round 0; every follower runs its activities due up to t and replies on
// pliant/clock_done; rounds 1, 2, ... follow until a round in which nobody delivered
// anything. The player publishes every recorded message due up to t from the same
// participant *before* round 0 of grant t: on one host and one transport a sample written
// before the grant is queued at the reader's port ahead of it (clock.hpp's guarantee), so the
// follower takes it inside grant t, at clock t, exactly as the recorded component took the
// samples written during the recorded grant t.
//
// Followers are the participants whose latched ClockDone says active (any run id, or the one
// given). Like the runtime's master, a round is resent after 100 ms to followers that have not
// answered, and a follower that answers no round for 5 s is not waited for until it answers again;
// a follower busy in a declared long-running activity (its busy notes, clock.hpp) is waited for,
// and the 5 s count from its last note.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "pliant/runtime/dds.hpp"

namespace eprosima::fastdds::dds {
class DataReader;
class DataWriter;
}  // namespace eprosima::fastdds::dds

namespace pliant::bag {

/// The next instant to grant (pure): the earliest of the followers' next due instant after
/// `granted_ns` (`followers_due_ns`, int64 max: none), the earliest message not granted yet
/// (`pending_ns`, int64 max: none) and `granted_ns + horizon_ns` (idle time is skipped, at most
/// the horizon at once), never before `granted_ns + 1`.
std::int64_t next_grant_ns(std::int64_t granted_ns, std::int64_t followers_due_ns, std::int64_t pending_ns,
                           std::int64_t horizon_ns);

class LockstepMaster {
 public:
  struct Options {
    std::string run_id;             ///< followers of this run only; empty: every follower on the domain
    double real_time_factor = 1e3;  ///< sent in the grants (the followers' pacing hint)
    bool log_exclusions = true;     ///< warn on stderr when a follower stops answering
  };
  struct Totals {
    std::uint64_t grants = 0, rounds = 0, resends = 0, exclusions = 0;
    std::uint64_t busy_notes = 0;  ///< busy notes heard for an open round
    std::uint64_t busy_holds = 0;  ///< rounds that busy notes held past the 5 s timeout
  };
  static constexpr std::int64_t kNone = std::numeric_limits<std::int64_t>::max();
  /// One grant never jumps further than this (the runtime's horizon).
  static constexpr std::int64_t kHorizonNs = 1'000'000'000;

  LockstepMaster(runtime::DdsContext& dds, Options options);
  ~LockstepMaster();
  LockstepMaster(const LockstepMaster&) = delete;
  LockstepMaster& operator=(const LockstepMaster&) = delete;

  /// Waits (wall, at most timeout_s, or until stop() is true) until at least one follower is
  /// active and the clock writer matched the clock readers of every active follower; then the
  /// followers' side of the match gets `settle_s`. Returns the number of followers.
  int wait_for_followers(double timeout_s, double settle_s, bool (*stop)());
  /// The earliest next due instant of the active followers after `after_ns` (kNone: none).
  std::int64_t followers_due_ns(std::int64_t after_ns);
  /// Grants `t_ns` and runs its rounds to the quiet one. Returns the samples the followers
  /// delivered in it; false in *stopped if stop() became true meanwhile.
  std::uint64_t grant(std::int64_t t_ns, bool (*stop)(), bool* stopped);
  const Totals& totals() const { return totals_; }
  std::int64_t granted_ns() const { return granted_ns_; }

 private:
  struct Follower {
    bool active = false, excluded = false;
    std::uint64_t epoch = 0, grant = 0;
    std::uint32_t round = 0;
    std::uint64_t delivered = 0;
    std::int64_t next_due_ns = kNone;
    // Its last busy note for the open round (grant_, round_); none: time_point::min().
    std::chrono::steady_clock::time_point busy_at = std::chrono::steady_clock::time_point::min();
    bool busy_logged = false;  // the hold past the timeout was logged for the open round
  };
  class Listener;
  void publish(std::int64_t t_ns, std::uint32_t round);

  runtime::DdsContext& dds_;
  Options options_;
  std::uint64_t epoch_;
  std::uint64_t grant_ = 0;
  std::uint32_t round_ = 0;  // the open round of grant_ (the listener matches busy notes to it)
  std::int64_t granted_ns_ = std::numeric_limits<std::int64_t>::min();
  Totals totals_;
  eprosima::fastdds::dds::DataWriter* clock_writer_ = nullptr;
  eprosima::fastdds::dds::DataReader* done_reader_ = nullptr;
  std::unique_ptr<Listener> listener_;
  std::mutex mutex_;  // followers_ (the listener's thread fills it)
  std::condition_variable changed_;
  std::map<std::string, Follower> followers_;
};

}  // namespace pliant::bag
