// DdsContext (components/runtime/src/dds.cpp) shared by many threads, as a component container
// shares one participant among its members: endpoints created and deleted from many threads at
// once all complete. Fast DDS 2.9 deadlocks on concurrent endpoint creation in one participant
// (EDP pairing under the PDP mutex against RTPSParticipantImpl::create_writer); a container of
// 36 members hung at start in 2 of 3 launches until the runtime serialised it.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <future>
#include <string>
#include <thread>
#include <vector>

#include "pliant/idl/common_traits.hpp"
#include "pliant/runtime/dds.hpp"

namespace {

namespace rt = pliant::runtime;
using pliant::common::VectorStamped;

constexpr int kDomain = 228;  // unit tests' own (tests/README.md)

TEST(DdsContext, EndpointsCreatedAndDeletedFromManyThreadsAtOnceAllComplete) {
  rt::DdsOptions o;
  o.domain = kDomain;
  o.participant_name = "dds_context_test";
  rt::DdsContext dds(o);
  constexpr int kThreads = 24, kRounds = 3;
  std::atomic<int> created{0};
  // On a deadlock the threads can never be joined: the test reports it and ends the process.
  auto all = std::async(std::launch::async, [&] {
    for (int round = 0; round < kRounds; ++round) {
      std::vector<std::thread> threads;
      std::atomic<bool> go{false};
      for (int t = 0; t < kThreads; ++t) {
        threads.emplace_back([&, t] {
          while (!go) std::this_thread::yield();
          // Pairs on shared topics, so that every new endpoint pairs with local ones.
          auto* topic = dds.topic<VectorStamped>("concurrent/t" + std::to_string(t % 4));
          auto* reader = dds.create_reader(topic, "reliable");
          auto* writer = dds.create_writer(topic, "reliable");
          created += 2;
          dds.delete_writer(writer);
          dds.delete_reader(reader);
        });
      }
      go = true;
      for (auto& th : threads) th.join();
    }
  });
  if (all.wait_for(std::chrono::seconds(40)) != std::future_status::ready) {
    std::fprintf(stderr, "endpoint creation deadlocked: %d of %d endpoints created\n", created.load(),
                 2 * kThreads * kRounds);
    std::fflush(stderr);
    std::_Exit(1);
  }
  EXPECT_EQ(created.load(), 2 * kThreads * kRounds);
}

}  // namespace

namespace participant_id_test {

// Fast DDS 2.9 writes the RTPS participant id into the last four bytes of the GUID prefix
// (little endian): what the launcher's PLIANT_PARTICIPANT_ID selects.
std::uint32_t participant_id_of(const rt::DdsContext& dds) {
  const auto& p = dds.participant()->guid().guidPrefix.value;
  return static_cast<std::uint32_t>(p[8]) | static_cast<std::uint32_t>(p[9]) << 8 |
         static_cast<std::uint32_t>(p[10]) << 16 | static_cast<std::uint32_t>(p[11]) << 24;
}

TEST(DdsContext, ParticipantIdFromTheEnvironmentForTheProcesssFirstParticipantThatAsks) {
  ::setenv(rt::kParticipantIdEnv, "37", 1);
  rt::DdsOptions o;
  o.domain = kDomain;
  o.participant_name = "dds_context_test_id";
  {
    rt::DdsContext first(o);
    EXPECT_EQ(participant_id_of(first), 37u);
    // The variable again in the same process: Fast DDS's probe (an id twice in a process fails).
    rt::DdsContext second(o);
    EXPECT_NE(participant_id_of(second), 37u);
    // The option wins over the environment.
    o.participant_id = 41;
    rt::DdsContext third(o);
    EXPECT_EQ(participant_id_of(third), 41u);
  }
  ::setenv(rt::kParticipantIdEnv, "12x", 1);
  o.participant_id = -1;
  try {
    rt::DdsContext bad(o);
    ADD_FAILURE() << "a malformed " << rt::kParticipantIdEnv << " was accepted";
  } catch (const rt::DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("PLIANT_PARTICIPANT_ID '12x'"), std::string::npos) << e.what();
  }
  ::unsetenv(rt::kParticipantIdEnv);
}

}  // namespace participant_id_test
