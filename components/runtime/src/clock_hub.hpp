#pragma once
// The container's clock hub: in a container (container.hpp) the sim clock's follower side is
// the process's, not each member's. One reader of pliant/clock and one pliant/clock_done reply
// per lockstep round for the whole container, so that the master waits for one participant
// per container instead of one per component (36 controllers in one container: 39 -> 4
// participants in the dough deployment's protocol). Internal to the runtime (not installed).
//
// The hub lives in pliant_container (clock_hub.cpp); a member's runner (runner.cpp, in the
// module's own copy of the runtime) finds it with dlsym(RTLD_DEFAULT, kClockHubSymbol), which
// the container exports (components/runtime/CMakeLists.txt). Only this header's abstract
// classes and plain structs cross between the copies; both sides are built from it.
//
// What a member sees is what a follower process sees (clock.hpp): every clock sample, as if
// its own reader had taken it; it runs each lockstep round on its own executor and reports the
// round through done(). The hub answers a round to the master once every active member has
// reported it: next due instant = the members' earliest, outstanding samples = their sum,
// time = their latest. A sample one member writes to another in a round is queued at the reader before the
// writer reports (intra-process delivery is synchronous), so the guarantee of clock.hpp holds
// unchanged, and the same deployment gives the same outputs in a container or in processes
// (integration/clock_test.cpp, ClockLockstep.ContainerAnswersOnce...).
//
// PLIANT_CONTAINER_CLOCK=members turns the hub off: each member follows on its own, as before
// (benchmarks compare both in one run). The hub runs the rounds of idle members on its own
// thread (ClockMember::run_here); PLIANT_LOCKSTEP_COMPAT=1 or 2 (runner.cpp) wakes every member's
// executor instead, as before 2026-12-21 06:00.

#include <cstdint>
#include <memory>
#include <string>

#include "pliant/runtime/clock.hpp"

namespace pliant::runtime {
class DdsContext;
}

namespace pliant::runtime::hub {

inline constexpr const char* kClockHubSymbol = "pliant_container_clock_hub_v1";

/// A pliant/clock_done sample whose round has this bit set is not a reply but a busy note: the
/// follower is still inside round (round without the bit) of that grant, in an activity its
/// component declared long-running (Component::declare_long_running), and its heartbeat
/// thread is alive. The master keeps waiting for it while the notes come (clock.hpp). A real
/// round number never has the bit (at most 256 rounds per grant), so a master that does not
/// know notes (pliant play's) takes one for a reply to no round of its own.
inline constexpr std::uint32_t kBusyRoundFlag = lockstep::kBusyRoundFlag;

/// A pliant/clock sample as the hub took it (system::Clock's fields; mode: system::ClockMode).
struct ClockSample {
  int mode = 0;
  std::int64_t ns = 0;
  std::int64_t wall_ns = 0;
  double real_time_factor = 0.0;
  std::uint64_t epoch = 0, grant = 0;
  std::uint32_t round = 0;
};

/// The fields of a pliant/clock sample (system::Clock; a template so that this header needs no
/// IDL header): the hub's reader and a member's own reader take them the same way.
template <class ClockIdl>
ClockSample clock_sample_of(const ClockIdl& c) {
  ClockSample s;
  s.mode = static_cast<int>(c.mode());
  s.ns = c.ns();
  s.wall_ns = c.wall_ns();
  s.real_time_factor = c.real_time_factor();
  s.epoch = c.epoch();
  s.grant = c.grant();
  s.round = c.round();
  return s;
}

/// A member's reply (system::ClockDone's fields, without name and run id: the hub's).
struct DoneReport {
  std::uint64_t epoch = 0, grant = 0;
  std::uint32_t round = 0;
  std::int64_t ns = 0;
  std::int64_t next_due_ns = 0;
  /// Samples published since the previous report plus inputs holding one (clock.hpp; carried
  /// in system::ClockDone::delivered).
  std::uint64_t outstanding = 0;
  bool active = false;
};

/// Implemented by a member's runner. on_clock and skip_round are called on the hub's DDS thread
/// with the hub's fan-out lock held (not the lock done() takes): they must only hand the sample
/// over (no DDS call, no component lock).
class ClockMember {
 public:
  virtual void on_clock(const ClockSample& sample) = 0;
  /// Lockstep round `sample`, which the member would run as a no-op: round 0 with nothing due
  /// up to the grant (`next_due_ns`, from its last report, is later), or a later round of a
  /// grant its clock already stands at with no input pending, and no work outside rounds since
  /// its last report. Then it moves its clock to the grant, sets `*outstanding` (round 0: its
  /// inputs holding a sample, delivered in round 1) and returns true, and the hub answers the
  /// round for it without waking it (same hub thread and lock as on_clock). Why this is exact: what a round delivers is what is queued
  /// at the member's readers when the round arrives, and a sample queued there has already
  /// marked its port pending (intra-process delivery is synchronous; from another process the
  /// sample is taken by the receive thread ahead of the round behind it, clock.hpp).
  virtual bool skip_round(const ClockSample& sample, std::int64_t next_due_ns, std::uint64_t* outstanding) = 0;
  /// Lockstep round `sample`, which the member has to run: runs it here, on the hub's thread,
  /// and reports it (done()) before returning true, when the member's executor is idle (its
  /// component lock free, no round of its own queued, no command waiting); false: the hub
  /// wakes it (on_clock) instead. Called with the fan-out lock held and without mutex_ (the
  /// lock done() takes). Why: 36 members woken for every round cost 36 thread wake-ups and
  /// switches, and their concurrent writes contend in the participant's send path (Fast
  /// DDS's send buffer pool, the transport's port locks): one thread running them back to
  /// back does the same work without either (docs/performance.md, "Lockstep cost").
  virtual bool run_here(const ClockSample& sample) = 0;

 protected:
  ~ClockMember() = default;
};

/// Implemented by the container.
class ClockHub {
 public:
  /// From join() until leave() the hub hands every clock sample of `run_id` to `member`.
  /// Returns false when the hub cannot take it (another run id): follow on your own then.
  virtual bool join(ClockMember* member, const char* name, const char* run_id) = 0;
  /// After leave() returns the hub never calls `member` again.
  virtual void leave(ClockMember* member) = 0;
  /// The member's reply to a round (or its joining / leaving the lockstep set: active). A member
  /// that joins while a round is under way is handed that round from inside this call (its
  /// on_clock, on the caller's thread): the caller must hold no lock that on_clock takes.
  virtual void done(ClockMember* member, const DoneReport& report) = 0;
  /// The member is still inside round (epoch, grant, round) of `report` (the other fields
  /// unused), in a declared long-running activity: while the container has not answered that
  /// round, the hub sends the master a busy note (kBusyRoundFlag) in the container's name.
  virtual void busy(ClockMember* member, const DoneReport& report) = 0;
  /// Owned by the container, which destroys it after every member left.
  virtual ~ClockHub() = default;
};

/// pliant_container (container_clock_hub.cpp): the hub of run `run_id` on the container's
/// participant, replying on pliant/clock_done as `name` (the container's name).
std::unique_ptr<ClockHub> make_container_clock_hub(DdsContext& dds, const std::string& name,
                                                   const std::string& run_id);

}  // namespace pliant::runtime::hub

extern "C" {
/// Exported by pliant_container; null when the hub is off (PLIANT_CONTAINER_CLOCK=members).
using pliant_container_clock_hub_fn = pliant::runtime::hub::ClockHub* (*)();
}
