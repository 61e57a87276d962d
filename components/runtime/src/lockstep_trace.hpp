#pragma once
// Lockstep round timeline, for profiling (docs/performance.md, "Lockstep cost"). Off unless
// PLIANT_LOCKSTEP_TRACE names a directory: then each runner (and the container's clock hub)
// records, on the system clock (ns since the Unix epoch, the clock of DDS source timestamps, so
// one host's processes line up), one event per step of each round it sees, and writes them at
// exit to <dir>/<name>.<pid>.trace, one "wall_ns event grant round a b" line each (the
// master's "pub": a = wall ns before the grant's write, b = the granted sim ns).
// tools: tests/bench/lockstep_trace.py merges the files into a per-round timeline.
// Internal to the runtime (not installed).

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <string>
#include <vector>

#include "pliant/runtime/clock.hpp"

namespace pliant::runtime::trace {

class LockstepTrace {
 public:
  /// Enabled when PLIANT_LOCKSTEP_TRACE is set and not empty.
  explicit LockstepTrace(std::string name) : name_(std::move(name)) {
    const char* dir = std::getenv("PLIANT_LOCKSTEP_TRACE");
    if (dir && *dir) {
      dir_ = dir;
      events_.reserve(1 << 18);
    }
  }
  ~LockstepTrace() { flush(); }
  bool on() const { return !dir_.empty(); }
  /// Records `event` (a short literal) of round (grant, round) at `wall_ns` (now when 0).
  void add(const char* event, std::uint64_t grant, std::uint32_t round, std::int64_t a = 0, std::int64_t b = 0,
           std::int64_t wall_ns = 0) {
    if (dir_.empty()) return;
    const std::int64_t t = wall_ns ? wall_ns : Clock::wall_ns();
    std::lock_guard<std::mutex> lock(mutex_);
    events_.push_back(Event{t, event, grant, round, a, b});
  }
  void flush() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (dir_.empty() || events_.empty()) return;
    std::string safe = name_;
    for (char& c : safe)
      if (c == '/') c = '_';
    const std::string path = dir_ + "/" + safe + "." + std::to_string(::getpid()) + ".trace";
    if (FILE* f = std::fopen(path.c_str(), "a")) {  // a late event after the run's flush appends
      for (const Event& e : events_)
        std::fprintf(f, "%lld %s %llu %u %lld %lld\n", static_cast<long long>(e.t), e.event,
                     static_cast<unsigned long long>(e.grant), e.round, static_cast<long long>(e.a),
                     static_cast<long long>(e.b));
      std::fclose(f);
    }
    events_.clear();
  }

 private:
  struct Event {
    std::int64_t t;
    const char* event;
    std::uint64_t grant;
    std::uint32_t round;
    std::int64_t a, b;
  };
  std::string name_, dir_;
  std::mutex mutex_;
  std::vector<Event> events_;
};

}  // namespace pliant::runtime::trace
