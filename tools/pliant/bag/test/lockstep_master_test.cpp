// `pliant play --clock lockstep`'s master (lockstep_master.hpp) against a scripted follower in
// the same process (its own participant, DDS domain 12): a follower busy in a declared
// long-running activity sends busy notes (clock.hpp) and is waited for past the 5 s timeout;
// one whose notes stop is excluded 5 s after its last note.
#include <gtest/gtest.h>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <thread>

#include "pliant/idl/system_traits.hpp"
#include "pliant/runtime/clock.hpp"
#include "pliant/runtime/dds.hpp"
#include "pliant/runtime/system_topics.hpp"
#include "tools/pliant/bag/lockstep_master.hpp"

namespace {

namespace dds = eprosima::fastdds::dds;
namespace rt = pliant::runtime;
using Steady = std::chrono::steady_clock;
using eprosima::fastrtps::types::ReturnCode_t;

constexpr int kDomain = 12;
constexpr std::uint32_t kBusyNoteBit = rt::lockstep::kBusyRoundFlag;

rt::DdsOptions options(const char* name) {
  rt::DdsOptions o;
  o.domain = kDomain;
  o.participant_name = name;
  o.transport = "shm";
  return o;
}

// A follower that answers every round at once with nothing outstanding, except the rounds
// `busy_for` picks: there it sends a busy note every 0.5 s for `notes_s` wall seconds, then
// answers (answer true) or falls silent (answer false, as a SIGSTOPped process).
class ScriptedFollower {
 public:
  struct Busy {
    double notes_s = 0;
    bool answer = true;
  };
  explicit ScriptedFollower(std::function<Busy(std::uint64_t grant, std::uint32_t round)> busy_for)
      : dds_(options("scripted_follower")), busy_for_(std::move(busy_for)) {
    clock_reader_ = dds_.create_reader(dds_.topic<pliant::system::Clock>(rt::topics::kClock), "sensor");
    done_writer_ = dds_.create_writer(dds_.topic<pliant::system::ClockDone>(rt::topics::kClockDone), "latched");
    send(0, 0, 0);  // active, not a reply: the master's followers
    thread_ = std::thread([this] { run(); });
  }
  ~ScriptedFollower() {
    stop_ = true;
    thread_.join();
    dds_.delete_writer(done_writer_);
    dds_.delete_reader(clock_reader_);
  }
  std::atomic<int> notes_sent{0};

 private:
  void send(std::uint64_t epoch, std::uint64_t grant, std::uint32_t round) {
    pliant::system::ClockDone d;
    d.name("f");
    d.epoch(epoch);
    d.grant(grant);
    d.round(round);
    d.next_due_ns(std::numeric_limits<std::int64_t>::max());
    d.delivered(0);
    d.active(true);
    done_writer_->write(&d);
  }
  void run() {
    std::uint64_t last_grant = 0;
    std::uint32_t last_round = 0;
    while (!stop_) {
      pliant::system::Clock c;
      dds::SampleInfo info;
      if (clock_reader_->take_next_sample(&c, &info) != ReturnCode_t::RETCODE_OK) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
        continue;
      }
      if (!info.valid_data || (c.grant() == last_grant && c.round() == last_round)) continue;  // a resend
      last_grant = c.grant();
      last_round = c.round();
      const Busy b = busy_for_(c.grant(), c.round());
      if (b.notes_s > 0) {
        const auto until = Steady::now() + std::chrono::duration_cast<Steady::duration>(std::chrono::duration<double>(b.notes_s));
        while (Steady::now() < until && !stop_) {
          send(c.epoch(), c.grant(), c.round() | kBusyNoteBit);
          ++notes_sent;
          std::this_thread::sleep_for(std::chrono::milliseconds(500));
        }
        if (!b.answer) continue;
      }
      send(c.epoch(), c.grant(), c.round());
    }
  }

  rt::DdsContext dds_;
  std::function<Busy(std::uint64_t, std::uint32_t)> busy_for_;
  dds::DataReader* clock_reader_ = nullptr;
  dds::DataWriter* done_writer_ = nullptr;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

double seconds_since(Steady::time_point t0) { return std::chrono::duration<double>(Steady::now() - t0).count(); }

TEST(PlayLockstepMaster, WaitsForABusyFollowerAndExcludesOneWhoseNotesStop) {
  // Grant 1 round 0: 6 s of notes, then the answer (held past the 5 s timeout, not excluded).
  // Grant 2 round 0: notes for 1 s, then silence (excluded 5 s after the last note, ~6 s in).
  ScriptedFollower follower([](std::uint64_t grant, std::uint32_t round) {
    if (round != 0) return ScriptedFollower::Busy{};
    if (grant == 1) return ScriptedFollower::Busy{6.0, true};
    if (grant == 2) return ScriptedFollower::Busy{1.0, false};
    return ScriptedFollower::Busy{};
  });
  rt::DdsContext dds(options("play_master"));
  pliant::bag::LockstepMaster master(dds, {"", 1e3, false});
  ASSERT_EQ(master.wait_for_followers(20.0, 0.2, nullptr), 1);

  bool stopped = false;
  auto t0 = Steady::now();
  master.grant(1'000'000, nullptr, &stopped);
  const double held_s = seconds_since(t0);
  EXPECT_FALSE(stopped);
  EXPECT_EQ(master.totals().exclusions, 0u) << "a follower sending busy notes was excluded";
  EXPECT_EQ(master.totals().busy_holds, 1u);
  EXPECT_GE(master.totals().busy_notes, 10u);
  EXPECT_GE(held_s, 5.9) << "the grant settled before the busy follower answered";
  EXPECT_LT(held_s, 8.0);

  t0 = Steady::now();
  master.grant(2'000'000, nullptr, &stopped);
  const double silent_s = seconds_since(t0);
  EXPECT_EQ(master.totals().exclusions, 1u) << "a follower whose notes stopped was waited for";
  // Last note at ~0.5 s, excluded 5 s later; never the 1 s of notes plus a fresh 5 s timeout
  // from the round's start counted twice.
  EXPECT_GE(silent_s, 5.3);
  EXPECT_LT(silent_s, 7.0);
}

}  // namespace
