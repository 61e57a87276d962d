#pragma once
// Same-host exclusion of launches of one deployment on one DDS domain.
//
// `pliant launch` refuses to start a deployment that already runs on its domain (unless
// --allow-concurrent). Across hosts it can only learn that from the other launcher's latched
// announcement on pliant/launch, which needs discovery to have found that launcher within the
// announcement window; on a loaded machine discovery can take longer than the window, and two
// launches on the same host would both start. On one host the question has an exact answer:
// the first launcher holds an flock on a per-(user, domain, deployment) file for its lifetime
// and writes who it is into it; the next one fails to lock, reads the holder and refuses. The
// kernel drops the lock when the holder dies, whatever the signal, so a SIGKILLed launcher
// never blocks the next launch.
//
// Files: <dir>/d<domain>-<deployment>.lock with dir = $PLIANT_LAUNCH_LOCK_DIR, else
// /tmp/pliant-launch-<uid> (0700). Deployment names are sanitised to [A-Za-z0-9_.-].

#include <cstdint>
#include <optional>
#include <string>

namespace pliant::launch {

/// Who holds the lock: what the refusal message names.
struct LaunchLockHolder {
  std::int32_t pid = 0;
  std::string run_id;
  std::string file;
  std::int64_t started_wall_ns = 0;
};

struct LaunchLockAttempt;

class HostLaunchLock {
 public:
  HostLaunchLock() = default;
  HostLaunchLock(const HostLaunchLock&) = delete;
  HostLaunchLock& operator=(const HostLaunchLock&) = delete;
  HostLaunchLock(HostLaunchLock&& o) noexcept : fd_(o.fd_), path_(std::move(o.path_)) { o.fd_ = -1; }
  HostLaunchLock& operator=(HostLaunchLock&& o) noexcept;
  ~HostLaunchLock();

  /// Takes the lock of (domain, deployment) without blocking and records `me` in it.
  /// Throws std::runtime_error naming the path when the lock file cannot be created or
  /// locked for another reason than a holder (permissions, a full /tmp).
  static LaunchLockAttempt try_acquire(int domain, const std::string& deployment, const LaunchLockHolder& me);

  /// The lock file of (domain, deployment).
  static std::string path_for(int domain, const std::string& deployment);

  bool held() const { return fd_ >= 0; }
  const std::string& path() const { return path_; }

 private:
  int fd_ = -1;
  std::string path_;
};

/// The outcome of HostLaunchLock::try_acquire(): the lock, or who holds it.
struct LaunchLockAttempt {
  std::optional<HostLaunchLock> lock;
  std::optional<LaunchLockHolder> holder;  ///< set when the lock is held by another launcher
};

}  // namespace pliant::launch
