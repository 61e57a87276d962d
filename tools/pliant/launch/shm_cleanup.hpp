#pragma once
// What `pliant launch` does with the shared-memory files of a component that died (SIGKILL,
// a crash, the hang detector), before it respawns it.
//
// Fast DDS 2.9 keeps its shared-memory transport in files of the shared-memory directory
// (/dev/shm): per participant a data segment `fastrtps_<uuid>` with its lock `..._el`, per
// unicast port `fastrtps_port<N>`, `fastrtps_port<N>_el` and `sem.fastrtps_port<N>_mutex`;
// per data-sharing writer `fast_datasharing_*` pools. A process that exits cleanly removes
// its own; a killed one leaves them, and two things go wrong:
//
//   1. Its unicast ports become "zombies" (the `_el` lock file is no longer locked). The
//      respawned process gets the same participant id, hence the same port numbers, finds
//      the zombie, unlinks it and creates a new segment under the same name. Its peers still
//      have the old segment mapped and keep writing into it: nobody reads them, and the
//      respawn is unreachable over shared memory. Fast DDS only notices when the dead
//      listener happened to be blocked waiting on the port at the time of death (the watchdog
//      sees its counter frozen), not when it was busy processing a message: hence "sometimes".
//   2. The files stay in /dev/shm (the data segment is sized for camera frames, 32 MiB, and a
//      camera's data-sharing pool is ~38 MB), so repeated kills fill the tmpfs.
//
// ShmJanitor::after_death() answers both, without knowing Fast DDS internals beyond the file
// names and locks above:
//   - a dead port that a live process still maps (a peer's stale mapping) is *held*: the
//     janitor takes its `_el` lock (flock, as Fast DDS does) and keeps it for its own
//     lifetime. A new participant then sees the port as in use and moves to the next port
//     number (Fast DDS's ordinary port mutation), which its peers open afresh. Each death
//     costs one port pair of the domain's ~120 for the rest of the launcher's run.
//   - files no live process maps, holds open or locks are removed (orphans: the dead
//     process's segments that no peer mapped, its data-sharing pools, earlier leftovers).
//     A file younger than min_age_s is left alone: it may belong to a process that is
//     creating it right now and has not mapped or locked it yet.
// Ownership is decided from the live system, never from the name: a file whose lock a live
// process holds, or that a live process maps or holds open (every /proc/<pid>/maps and fd), is
// never removed. Processes whose maps cannot be read (another user's without root; a
// sandbox's non-dumpable init) are not seen; their Fast DDS files, if any, are still
// protected by their locks, which is the only rule Fast DDS's own `fastdds shm clean` uses.
// Files of another user are never touched (without root they could not be removed anyway).
//
// Thread-safety: one janitor is used from one thread (the launcher's loop).

#include <sys/types.h>

#include <map>
#include <string>
#include <vector>

namespace pliant::launch {

struct ShmCleanupReport {
  std::vector<std::string> removed;     ///< files unlinked (full paths)
  std::vector<std::string> held;        ///< dead ports whose `_el` lock the janitor now holds
  std::vector<std::string> kept;        ///< orphaned-looking files still mapped by a live process
  std::vector<std::string> errors;      ///< "path: reason" (nothing is retried)
  /// One line for the launcher's log, naming who died; empty when nothing was found.
  std::string summary(const std::string& who) const;
};

struct ShmJanitorOptions {
  std::string dir = "/dev/shm";  ///< where Fast DDS keeps its files (SharedDir on Linux)
  double min_age_s = 2.0;        ///< younger files are never removed
  /// True when options are usable; *why names the bad field otherwise.
  bool IsValid(std::string* why = nullptr) const;
};

class ShmJanitor {
 public:
  /// Throws std::invalid_argument naming the field when options are not valid.
  explicit ShmJanitor(ShmJanitorOptions options = {});
  /// Releases the held ports: they become ordinary zombies, reset by their next opener (by
  /// then the peers that mapped them are gone with this launcher's deployment).
  ~ShmJanitor();
  ShmJanitor(const ShmJanitor&) = delete;
  ShmJanitor& operator=(const ShmJanitor&) = delete;

  /// Called once a child has been reaped (pid is for the caller's messages; the files are
  /// judged by what is alive now). Holds the dead ports peers still map, removes orphans.
  ShmCleanupReport after_death(pid_t pid);

  /// Port segments (`fastrtps_port<N>`) currently held.
  std::vector<std::string> held_ports() const;

 private:
  ShmJanitorOptions options_;
  std::map<std::string, int> held_;  ///< port base name -> fd of its `_el` lock (flocked)
};

}  // namespace pliant::launch
