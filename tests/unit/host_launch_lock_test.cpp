// The same-host launch lock: the first launcher of (domain, deployment) holds it, the next
// learns who holds it, and the lock goes with its holder however it ends.
#include "tools/pliant/launch/host_launch_lock.hpp"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <string>

namespace pl = pliant::launch;

namespace {

class HostLaunchLockTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/pliant_lock_test_XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    ::setenv("PLIANT_LAUNCH_LOCK_DIR", dir_.c_str(), 1);
  }
  void TearDown() override {
    ::unsetenv("PLIANT_LAUNCH_LOCK_DIR");
    std::filesystem::remove_all(dir_);
  }
  static pl::LaunchLockHolder holder(int pid, const std::string& run) {
    pl::LaunchLockHolder h;
    h.pid = pid;
    h.run_id = run;
    h.file = "/some dir/twice.xml";
    h.started_wall_ns = 1234567890123;
    return h;
  }
  static std::string comm_of(pid_t pid) {
    std::ifstream in("/proc/" + std::to_string(pid) + "/comm");
    std::string name;
    std::getline(in, name);
    return name;
  }
  std::string dir_;
};

TEST_F(HostLaunchLockTest, TheSecondLauncherLearnsWhoHoldsTheLock) {
  auto first = pl::HostLaunchLock::try_acquire(171, "twice", holder(4242, "run-a"));
  ASSERT_TRUE(first.lock.has_value());
  EXPECT_TRUE(first.lock->held());
  auto second = pl::HostLaunchLock::try_acquire(171, "twice", holder(4343, "run-b"));
  EXPECT_FALSE(second.lock.has_value());
  ASSERT_TRUE(second.holder.has_value());
  EXPECT_EQ(second.holder->pid, 4242);
  EXPECT_EQ(second.holder->run_id, "run-a");
  EXPECT_EQ(second.holder->file, "/some dir/twice.xml");
  EXPECT_EQ(second.holder->started_wall_ns, 1234567890123);
}

TEST_F(HostLaunchLockTest, OtherDomainsAndDeploymentsAreIndependent) {
  auto a = pl::HostLaunchLock::try_acquire(171, "twice", holder(1, "a"));
  ASSERT_TRUE(a.lock);
  EXPECT_TRUE(pl::HostLaunchLock::try_acquire(172, "twice", holder(2, "b")).lock);
  EXPECT_TRUE(pl::HostLaunchLock::try_acquire(171, "other", holder(3, "c")).lock);
  // Names are sanitised into one file name, never a path.
  EXPECT_EQ(pl::HostLaunchLock::path_for(3, "a/b c"), dir_ + "/d3-a_b_c.lock");
}

TEST_F(HostLaunchLockTest, ReleasingTheLockLetsTheNextLauncherIn) {
  {
    auto a = pl::HostLaunchLock::try_acquire(5, "dep", holder(1, "a"));
    ASSERT_TRUE(a.lock);
  }
  auto b = pl::HostLaunchLock::try_acquire(5, "dep", holder(2, "b"));
  ASSERT_TRUE(b.lock);
  // The record is the new holder's, not a mix of both.
  auto c = pl::HostLaunchLock::try_acquire(5, "dep", holder(3, "c"));
  ASSERT_TRUE(c.holder);
  EXPECT_EQ(c.holder->run_id, "b");
}

TEST_F(HostLaunchLockTest, AKilledHolderReleasesTheLockAndChildrenDoNotInheritIt) {
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t holder_pid = ::fork();
  ASSERT_GE(holder_pid, 0);
  if (holder_pid == 0) {
    auto a = pl::HostLaunchLock::try_acquire(9, "dep", holder(::getpid(), "child"));
    // A component the launcher starts: exec'd, so the O_CLOEXEC lock descriptor is gone.
    const pid_t component = ::fork();
    if (component == 0) {
      ::execlp("sleep", "sleep", "30", static_cast<char*>(nullptr));
      ::_exit(127);
    }
    const char c = a.lock ? '1' : '0';
    (void)!::write(ready[1], &c, 1);
    (void)!::write(ready[1], &component, sizeof component);
    ::pause();
    ::_exit(0);
  }
  ::close(ready[1]);
  char c = 0;
  ASSERT_EQ(::read(ready[0], &c, 1), 1);
  ASSERT_EQ(c, '1');
  pid_t component = -1;
  ASSERT_EQ(::read(ready[0], &component, sizeof component), static_cast<ssize_t>(sizeof component));
  // Until it has exec'd, the forked component shares the lock's open file description.
  for (int i = 0; i < 2000 && comm_of(component) != "sleep"; ++i) ::usleep(1000);
  ASSERT_EQ(comm_of(component), "sleep");
  auto busy = pl::HostLaunchLock::try_acquire(9, "dep", holder(1, "parent"));
  ASSERT_TRUE(busy.holder);
  EXPECT_EQ(busy.holder->pid, holder_pid);
  ASSERT_EQ(::kill(holder_pid, SIGKILL), 0);
  ASSERT_EQ(::waitpid(holder_pid, nullptr, 0), holder_pid);
  // The grandchild (still sleeping, reparented) does not keep the lock.
  auto after = pl::HostLaunchLock::try_acquire(9, "dep", holder(1, "parent"));
  EXPECT_TRUE(after.lock);
  ::close(ready[0]);
  ::kill(component, SIGKILL);
}

TEST_F(HostLaunchLockTest, AnUncreatableDirectoryIsAnErrorNamingIt) {
  ::setenv("PLIANT_LAUNCH_LOCK_DIR", "/proc/no/such/dir", 1);
  try {
    pl::HostLaunchLock::try_acquire(1, "dep", holder(1, "a"));
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/proc/no/such/dir"), std::string::npos) << e.what();
  }
}

}  // namespace
