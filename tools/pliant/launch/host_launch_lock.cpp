#include "tools/pliant/launch/host_launch_lock.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace pliant::launch {
namespace {

std::string lock_dir() {
  if (const char* d = std::getenv("PLIANT_LAUNCH_LOCK_DIR"); d && *d) return d;
  return fmt::format("/tmp/pliant-launch-{}", ::getuid());
}

std::string sanitised(const std::string& name) {
  std::string out = name;
  for (char& c : out) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
                    c == '-' || c == '.';
    if (!ok) c = '_';
  }
  return out;
}

std::string serialise(const LaunchLockHolder& h) {
  // One field per line; the file name last, since it is the only one that could hold spaces.
  return fmt::format("{}\n{}\n{}\n{}\n", h.pid, h.run_id, h.started_wall_ns, h.file);
}

/// The holder's record, or nullopt while it is incomplete (the holder locked the file and
/// has not finished writing).
std::optional<LaunchLockHolder> parse(const std::string& text) {
  if (text.empty() || text.back() != '\n') return std::nullopt;
  std::istringstream in(text);
  LaunchLockHolder h;
  std::string pid, started;
  if (!std::getline(in, pid) || !std::getline(in, h.run_id) || !std::getline(in, started) ||
      !std::getline(in, h.file))
    return std::nullopt;
  try {
    h.pid = static_cast<std::int32_t>(std::stol(pid));
    h.started_wall_ns = std::stoll(started);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  return h;
}

std::string read_all(int fd) {
  std::string text;
  char buf[1024];
  off_t off = 0;
  for (;;) {
    const ssize_t n = ::pread(fd, buf, sizeof buf, off);
    if (n <= 0) break;
    text.append(buf, static_cast<std::size_t>(n));
    off += n;
  }
  return text;
}

}  // namespace

HostLaunchLock& HostLaunchLock::operator=(HostLaunchLock&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = o.fd_;
    path_ = std::move(o.path_);
    o.fd_ = -1;
  }
  return *this;
}

HostLaunchLock::~HostLaunchLock() {
  // Closing the descriptor releases the lock; the file stays: unlinking it would let a launcher
  // that opened the old inode just before the unlink lock it while a newer one locks a fresh
  // file, and both would run.
  if (fd_ >= 0) ::close(fd_);
}

std::string HostLaunchLock::path_for(int domain, const std::string& deployment) {
  return fmt::format("{}/d{}-{}.lock", lock_dir(), domain, sanitised(deployment));
}

LaunchLockAttempt HostLaunchLock::try_acquire(int domain, const std::string& deployment,
                                                    const LaunchLockHolder& me) {
  const std::string dir = lock_dir();
  if (::mkdir(dir.c_str(), 0700) != 0 && errno != EEXIST)
    throw std::runtime_error(fmt::format("cannot create the launch lock directory {}: {}", dir, std::strerror(errno)));
  const std::string path = path_for(domain, deployment);
  // O_CLOEXEC: the components the launcher starts must not inherit (and keep) the lock.
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0600);
  if (fd < 0) throw std::runtime_error(fmt::format("cannot open the launch lock {}: {}", path, std::strerror(errno)));
  if (::flock(fd, LOCK_EX | LOCK_NB) == 0) {
    const std::string text = serialise(me);
    if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, text.data(), text.size(), 0) != static_cast<ssize_t>(text.size())) {
      const int e = errno;
      ::close(fd);
      throw std::runtime_error(fmt::format("cannot write the launch lock {}: {}", path, std::strerror(e)));
    }
    LaunchLockAttempt a;
    a.lock.emplace();
    a.lock->fd_ = fd;
    a.lock->path_ = path;
    return a;
  }
  const int e = errno;
  if (e != EWOULDBLOCK) {
    ::close(fd);
    throw std::runtime_error(fmt::format("cannot lock the launch lock {}: {}", path, std::strerror(e)));
  }
  // The holder writes its record right after locking; give it a moment if we came in between.
  LaunchLockAttempt a;
  for (int i = 0; i < 50 && !a.holder; ++i) {
    a.holder = parse(read_all(fd));
    if (!a.holder) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  if (!a.holder) a.holder = LaunchLockHolder{};  // held, by a launcher whose record is unreadable
  ::close(fd);
  return a;
}

}  // namespace pliant::launch
