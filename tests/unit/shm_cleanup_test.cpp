// ShmJanitor (tools/pliant/launch/shm_cleanup.hpp) on Fast DDS-named files this test creates
// in a directory of its own: orphans go, files with a live owner stay, a dead port a live
// process still maps is held (its lock taken) until the janitor goes.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "tools/pliant/launch/shm_cleanup.hpp"

namespace {

namespace fs = std::filesystem;
using pliant::launch::ShmCleanupReport;
using pliant::launch::ShmJanitor;
using pliant::launch::ShmJanitorOptions;

class ShmJanitorTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // Under /dev/shm when there is one (the same tmpfs Fast DDS uses), else the temp dir.
    const fs::path root = fs::exists("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
    dir_ = root / ("pliant-shm-cleanup-test-" + std::to_string(::getpid()) + "-" +
                   ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override {
    for (void* m : maps_) ::munmap(m, 4096);
    for (int fd : fds_) ::close(fd);
    fs::remove_all(dir_);
  }
  /// A file of 4 KiB; old = its times set a minute back (past the janitor's age guard).
  std::string make(const std::string& name, bool old = true) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << std::string(4096, 'x');
    if (old) {
      const timespec times[2] = {{::time(nullptr) - 60, 0}, {::time(nullptr) - 60, 0}};
      ::utimensat(AT_FDCWD, path.c_str(), times, 0);
    }
    return path;
  }
  /// Maps path into this (live) process, as a peer that opened the segment would.
  void map(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDWR);
    ASSERT_GE(fd, 0) << path;
    void* m = ::mmap(nullptr, 4096, PROT_READ, MAP_SHARED, fd, 0);
    ::close(fd);
    ASSERT_NE(m, MAP_FAILED) << path;
    maps_.push_back(m);
  }
  /// Holds an exclusive flock on path, as the live owner of a port or segment does.
  void lock(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDONLY);
    ASSERT_GE(fd, 0) << path;
    ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0) << path;
    fds_.push_back(fd);
  }
  /// Whether someone else holds path's flock.
  static bool locked_by_someone(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDONLY);
    if (fd < 0) return false;
    const bool held = ::flock(fd, LOCK_EX | LOCK_NB) != 0;
    ::close(fd);
    return held;
  }
  ShmJanitorOptions options() const {
    ShmJanitorOptions o;
    o.dir = dir_.string();
    return o;
  }
  static bool has(const std::vector<std::string>& v, const std::string& s) {
    return std::find(v.begin(), v.end(), s) != v.end();
  }

  fs::path dir_;
  std::vector<void*> maps_;
  std::vector<int> fds_;
};

TEST_F(ShmJanitorTest, OrphanedSegmentPortAndPoolOfADeadProcessAreRemoved) {
  const auto seg = make("fastrtps_a170b74c56f12e17"), seg_lock = make("fastrtps_a170b74c56f12e17_el");
  const auto port = make("fastrtps_port57160"), port_lock = make("fastrtps_port57160_el"),
             port_mutex = make("sem.fastrtps_port57160_mutex");
  const auto pool = make("fast_datasharing_01.0f.2c.2d.00.00.00.00.01.00.00.00_0.0.1.3");
  ShmJanitor janitor(options());
  const ShmCleanupReport r = janitor.after_death(12345);
  for (const auto& f : {seg, seg_lock, port, port_lock, port_mutex, pool}) {
    EXPECT_FALSE(fs::exists(f)) << f;
    EXPECT_TRUE(has(r.removed, f)) << f;
  }
  EXPECT_TRUE(r.held.empty());
  EXPECT_TRUE(r.errors.empty()) << r.errors.front();
  EXPECT_NE(r.summary("relay (pid 12345)").find("removed 6 orphaned files"), std::string::npos)
      << r.summary("relay (pid 12345)");
}

TEST_F(ShmJanitorTest, FilesOfALiveOwnerAreKept) {
  // A live participant holds its segment's and its port's locks.
  const auto seg = make("fastrtps_f12920c5a1a8a8ec"), seg_lock = make("fastrtps_f12920c5a1a8a8ec_el");
  const auto port = make("fastrtps_port57162"), port_lock = make("fastrtps_port57162_el");
  lock(seg_lock);
  lock(port_lock);
  ShmJanitor janitor(options());
  const ShmCleanupReport r = janitor.after_death(1);
  for (const auto& f : {seg, seg_lock, port, port_lock}) EXPECT_TRUE(fs::exists(f)) << f;
  EXPECT_TRUE(r.removed.empty());
  EXPECT_TRUE(r.held.empty());
  EXPECT_EQ(r.summary("x"), "");
}

TEST_F(ShmJanitorTest, AFileALiveProcessMapsIsNeverRemoved) {
  // The dead writer's data segment and data-sharing pool, still mapped by a reader (us).
  const auto seg = make("fastrtps_0123456789abcdef"), seg_lock = make("fastrtps_0123456789abcdef_el");
  const auto pool = make("fast_datasharing_01.0f.aa.bb_0.0.1.3");
  map(seg);
  map(pool);
  ShmJanitor janitor(options());
  const ShmCleanupReport r = janitor.after_death(1);
  EXPECT_TRUE(fs::exists(seg));
  EXPECT_TRUE(fs::exists(seg_lock));
  EXPECT_TRUE(fs::exists(pool));
  EXPECT_TRUE(r.removed.empty());
  EXPECT_TRUE(has(r.kept, seg));
  EXPECT_TRUE(has(r.kept, pool));
  // Once the last mapping is gone, the next death's clean-up takes them.
  for (void* m : maps_) ::munmap(m, 4096);
  maps_.clear();
  const ShmCleanupReport later = janitor.after_death(2);
  EXPECT_FALSE(fs::exists(seg));
  EXPECT_FALSE(fs::exists(seg_lock));
  EXPECT_FALSE(fs::exists(pool));
  EXPECT_EQ(later.removed.size(), 3u);
}

TEST_F(ShmJanitorTest, ADeadPortAPeerStillMapsIsHeldSoThatNoRespawnReusesIt) {
  // The dead process's unicast port: its lock is free, a peer (us) still maps the segment.
  const auto port = make("fastrtps_port7413"), port_lock = make("fastrtps_port7413_el"),
             port_mutex = make("sem.fastrtps_port7413_mutex");
  map(port);
  {
    ShmJanitor janitor(options());
    const ShmCleanupReport r = janitor.after_death(4242);
    ASSERT_EQ(r.held.size(), 1u);
    EXPECT_EQ(r.held[0], (dir_ / "fastrtps_port7413").string());
    EXPECT_EQ(janitor.held_ports(), r.held);
    for (const auto& f : {port, port_lock, port_mutex}) EXPECT_TRUE(fs::exists(f)) << f;
    // A new participant trying the port now finds it in use (and moves to the next one).
    EXPECT_TRUE(locked_by_someone(port_lock));
    EXPECT_NE(r.summary("relay").find("holding 1 dead port"), std::string::npos) << r.summary("relay");
    // Held once: a second death does not report it again.
    EXPECT_TRUE(janitor.after_death(4243).held.empty());
  }
  // The janitor gone (the launcher exits), the port is an ordinary zombie again.
  EXPECT_FALSE(locked_by_someone(port_lock));
}

TEST_F(ShmJanitorTest, YoungFilesAndOtherNamesAreLeftAlone) {
  // A process creating its segment right now has not locked or mapped it yet.
  const auto young = make("fastrtps_00000000000000aa", /*old=*/false);
  const auto other = make("my_app_segment");
  const auto sem_other = make("sem.my_app_mutex");
  ShmJanitor janitor(options());
  const ShmCleanupReport r = janitor.after_death(1);
  EXPECT_TRUE(fs::exists(young));
  EXPECT_TRUE(fs::exists(other));
  EXPECT_TRUE(fs::exists(sem_other));
  EXPECT_TRUE(r.removed.empty());
}

TEST_F(ShmJanitorTest, BadOptionsAreRefusedNamingTheField) {
  ShmJanitorOptions o = options();
  o.dir = "relative/dir";
  EXPECT_THROW(
      {
        try {
          ShmJanitor j(o);
        } catch (const std::invalid_argument& e) {
          EXPECT_NE(std::string(e.what()).find("ShmJanitorOptions::dir"), std::string::npos) << e.what();
          throw;
        }
      },
      std::invalid_argument);
  o = options();
  o.min_age_s = -1;
  EXPECT_THROW(ShmJanitor j(o), std::invalid_argument);
  // A missing directory is reported, not a crash.
  o = options();
  o.dir = (dir_ / "nosuch").string();
  ShmJanitor j(o);
  const ShmCleanupReport r = j.after_death(1);
  ASSERT_EQ(r.errors.size(), 1u);
  EXPECT_NE(r.errors[0].find("nosuch"), std::string::npos) << r.errors[0];
}

}  // namespace
