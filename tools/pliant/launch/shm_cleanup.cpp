#include "tools/pliant/launch/shm_cleanup.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <fstream>
#include <set>
#include <stdexcept>
#include <string_view>

#include <fmt/format.h>

namespace pliant::launch {

namespace {

bool starts_with(std::string_view s, std::string_view p) { return s.substr(0, p.size()) == p; }
bool ends_with(std::string_view s, std::string_view p) {
  return s.size() >= p.size() && s.substr(s.size() - p.size()) == p;
}

/// The Fast DDS object a file belongs to: "fastrtps_port7413" for the port segment, its
/// `_el` lock and its `sem.` mutex; "" for files that are not Fast DDS's.
std::string base_of(std::string name) {
  if (starts_with(name, "sem.")) {
    name = name.substr(4);
    if (ends_with(name, "_mutex")) name.resize(name.size() - 6);
  }
  if (ends_with(name, "_el") || ends_with(name, "_sl")) name.resize(name.size() - 3);
  if (starts_with(name, "fastrtps_") || starts_with(name, "fast_datasharing_")) return name;
  return {};
}

bool is_port(const std::string& base) { return starts_with(base, "fastrtps_port"); }

struct Group {
  std::vector<std::string> files;  ///< full paths
  std::vector<std::string> locks;  ///< the `_el` / `_sl` files among them
  bool young = false;
  bool foreign = false;  ///< a file of another user (we could not remove it anyway)
};

/// Every file under dir that a live process maps or holds open, as far as /proc shows it
/// (processes whose maps cannot be read are not seen: see the header). *ok is false when /proc
/// itself cannot be listed.
std::set<std::string> files_in_use(const std::string& dir, bool* ok) {
  std::set<std::string> used;
  const std::string prefix = dir + "/";
  DIR* proc = ::opendir("/proc");
  *ok = proc != nullptr;
  if (!proc) return used;
  while (dirent* e = ::readdir(proc)) {
    const char* n = e->d_name;
    if (*n < '0' || *n > '9') continue;
    const std::string root = std::string("/proc/") + n;
    std::ifstream maps(root + "/maps");
    if (!maps) continue;
    for (std::string line; std::getline(maps, line);) {
      const auto at = line.find(prefix);
      if (at == std::string::npos) continue;
      std::string path = line.substr(at);
      if (ends_with(path, " (deleted)")) continue;  // unlinked already: not a name we could remove
      used.insert(path);
    }
    const std::string fd_dir = root + "/fd";
    DIR* fds = ::opendir(fd_dir.c_str());
    if (!fds) continue;
    while (dirent* f = ::readdir(fds)) {
      if (f->d_name[0] == '.') continue;
      char target[4096];
      const ssize_t len = ::readlink((fd_dir + "/" + f->d_name).c_str(), target, sizeof target - 1);
      if (len <= 0) continue;
      target[len] = '\0';
      if (starts_with(target, prefix)) used.insert(target);
    }
    ::closedir(fds);
  }
  ::closedir(proc);
  return used;
}

/// Opens and flocks path exclusively without blocking: the fd if nobody holds it, -1 if
/// someone does or it is gone (*error says why when it cannot be opened for another reason).
int try_lock(const std::string& path, std::string* error) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    if (errno != ENOENT) *error = std::strerror(errno);
    return -1;
  }
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

}  // namespace

std::string ShmCleanupReport::summary(const std::string& who) const {
  if (removed.empty() && held.empty() && errors.empty()) return {};
  std::string s = fmt::format("shared memory of {}: removed {} orphaned file{}", who, removed.size(),
                              removed.size() == 1 ? "" : "s");
  if (!held.empty()) {
    s += fmt::format(", holding {} dead port{} that peers still map (respawns take fresh ones):", held.size(),
                     held.size() == 1 ? "" : "s");
    for (const auto& h : held) s += " " + h.substr(h.rfind('/') + 1);
  }
  if (!kept.empty()) s += fmt::format(", {} still mapped by a peer", kept.size());
  for (const auto& e : errors) s += "; " + e;
  return s;
}

bool ShmJanitorOptions::IsValid(std::string* why) const {
  if (dir.empty() || dir.front() != '/') {
    if (why) *why = fmt::format("ShmJanitorOptions::dir '{}' must be an absolute path", dir);
    return false;
  }
  if (!(min_age_s >= 0.0) || !std::isfinite(min_age_s)) {
    if (why) *why = fmt::format("ShmJanitorOptions::min_age_s {} must be finite and >= 0", min_age_s);
    return false;
  }
  return true;
}

ShmJanitor::ShmJanitor(ShmJanitorOptions options) : options_(std::move(options)) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument(why);
  while (options_.dir.size() > 1 && options_.dir.back() == '/') options_.dir.pop_back();
}

ShmJanitor::~ShmJanitor() {
  for (const auto& [base, fd] : held_) ::close(fd);  // closing releases the flock
}

std::vector<std::string> ShmJanitor::held_ports() const {
  std::vector<std::string> out;
  for (const auto& [base, fd] : held_) out.push_back(options_.dir + "/" + base);
  return out;
}

ShmCleanupReport ShmJanitor::after_death(pid_t /*pid*/) {
  ShmCleanupReport report;
  std::map<std::string, Group> groups;
  DIR* d = ::opendir(options_.dir.c_str());
  if (!d) {
    report.errors.push_back(fmt::format("{}: {}", options_.dir, std::strerror(errno)));
    return report;
  }
  const std::time_t now = std::time(nullptr);
  const uid_t me = ::geteuid();
  while (dirent* e = ::readdir(d)) {
    const std::string name = e->d_name;
    const std::string base = base_of(name);
    if (base.empty() || held_.count(base)) continue;
    const std::string path = options_.dir + "/" + name;
    struct stat st {};
    if (::lstat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) continue;
    Group& g = groups[base];
    g.files.push_back(path);
    if (ends_with(name, "_el") || ends_with(name, "_sl")) g.locks.push_back(path);
    if (static_cast<double>(now - st.st_mtime) < options_.min_age_s) g.young = true;
    if (me != 0 && st.st_uid != me) g.foreign = true;
  }
  ::closedir(d);
  if (groups.empty()) return report;

  bool proc_ok = true;
  const std::set<std::string> in_use = files_in_use(options_.dir, &proc_ok);
  if (!proc_ok) report.errors.push_back("/proc cannot be listed: no file was judged orphaned");
  for (auto& [base, g] : groups) {
    if (g.foreign) continue;
    // Locks first: a held lock means a live owner, whatever the maps say.
    std::vector<int> lock_fds;
    bool owned = false;
    for (const auto& lock : g.locks) {
      std::string error;
      const int fd = try_lock(lock, &error);
      if (fd < 0) {
        if (!error.empty()) report.errors.push_back(fmt::format("{}: {}", lock, error));
        owned = true;
        break;
      }
      lock_fds.push_back(fd);
    }
    auto release = [&] {
      for (int fd : lock_fds) ::close(fd);
      lock_fds.clear();
    };
    if (owned) {
      release();
      continue;
    }
    bool mapped = false;
    for (const auto& f : g.files) mapped = mapped || in_use.count(f) > 0;
    if (mapped) {
      // A dead unicast port a peer still maps: keep it from being reused (see the header).
      if (is_port(base) && lock_fds.size() == 1 && g.locks.size() == 1 && ends_with(g.locks[0], "_el")) {
        held_[base] = lock_fds[0];
        lock_fds.clear();
        report.held.push_back(options_.dir + "/" + base);
      } else {
        for (const auto& f : g.files) report.kept.push_back(f);
      }
      release();
      continue;
    }
    if (g.young || !proc_ok) {
      release();
      continue;
    }
    // An orphan: unlink the lock file last, while still holding it, so that no opener can
    // take the name half-removed.
    for (int pass = 0; pass < 2; ++pass) {
      for (const auto& f : g.files) {
        const bool is_lock = std::find(g.locks.begin(), g.locks.end(), f) != g.locks.end();
        if (is_lock != (pass == 1)) continue;
        if (::unlink(f.c_str()) == 0) {
          report.removed.push_back(f);
        } else if (errno != ENOENT) {
          report.errors.push_back(fmt::format("{}: {}", f, std::strerror(errno)));
        }
      }
    }
    release();
  }
  return report;
}

}  // namespace pliant::launch
