// The shipped QoS profiles (deployments/profiles/pliant_qos.xml) as Fast DDS reads them: camera
// frames must be eligible for data-sharing delivery (docs/dlo_shape_servo.md section 7), and
// only they, so the small bounded types keep their transport behaviour; the participant
// profiles of the three transport choices (runtime::DdsOptions::transport, PLIANT_TRANSPORT),
// and what a peer discovers of a PLIANT_TRANSPORT=shm participant (domain 199) and of a default
// one (domain 51).
#include <dlfcn.h>
#include <gtest/gtest.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/rtps/builtin/data/ParticipantProxyData.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>

#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "dds_env.hpp"
#include "pliant/idl/dlo_traits.hpp"
#include "pliant/idl/system_traits.hpp"
#include "pliant/runtime/dds.hpp"

namespace {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;

class ShippedProfiles : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    ASSERT_EQ(fdds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(
                  pliant::runtime::default_profiles_file()),
              ReturnCode_t::RETCODE_OK);
  }
  // The profiles as the XML parser stores them (what get_datawriter_qos_from_profile copies).
  static eprosima::fastrtps::PublisherAttributes writer(const std::string& profile) {
    eprosima::fastrtps::PublisherAttributes attr;
    EXPECT_EQ(eprosima::fastrtps::xmlparser::XMLProfileManager::fillPublisherAttributes(profile, attr),
              eprosima::fastrtps::xmlparser::XMLP_ret::XML_OK)
        << profile;
    return attr;
  }
  static eprosima::fastrtps::SubscriberAttributes reader(const std::string& profile) {
    eprosima::fastrtps::SubscriberAttributes attr;
    EXPECT_EQ(eprosima::fastrtps::xmlparser::XMLProfileManager::fillSubscriberAttributes(profile, attr),
              eprosima::fastrtps::xmlparser::XMLP_ret::XML_OK)
        << profile;
    return attr;
  }
};

TEST_F(ShippedProfiles, CameraFramesAreEligibleForDataSharing) {
  // Fast DDS uses data sharing only for bounded, unkeyed types ...
  pliant::sensing::ImagePubSubType image;
  EXPECT_TRUE(image.is_bounded());
  EXPECT_FALSE(image.m_isGetKeyDefined);
  EXPECT_GE(image.m_typeSize, pliant::sensing::IMAGE_MAX_BYTES);
  EXPECT_GE(pliant::sensing::IMAGE_MAX_BYTES, 1936u * 1456u * 3u);  // the thesis's camera in colour
  // ... and endpoints that allow it with a preallocated history.
  const auto w = writer("large");
  EXPECT_EQ(w.qos.data_sharing.kind(), fdds::AUTO);
  EXPECT_EQ(w.historyMemoryPolicy, PREALLOCATED_WITH_REALLOC_MEMORY_MODE);
  // A reader that stops taking must not block the camera for long.
  EXPECT_LE(w.qos.m_reliability.max_blocking_time.to_ns(), 5'000'000);
  const auto r = reader("large");
  EXPECT_EQ(r.qos.data_sharing.kind(), fdds::AUTO);
  EXPECT_EQ(r.historyMemoryPolicy, PREALLOCATED_WITH_REALLOC_MEMORY_MODE);
}

// Latency (issue 19, docs/performance.md): every writer publishes on its own thread
// (SYNCHRONOUS: no flow-controller thread between write() and the transport), and reliable
// writers suppress NACKs for 5 ms, so the reader proxy's suppression timer is armed at most once
// per 5 ms instead of firing on the event thread at every write (Fast DDS's default 0 ms: half
// of a 16 B round trip went there).
TEST_F(ShippedProfiles, WritersPublishSynchronouslyAndReliableOnesSuppressNacksFor5ms) {
  for (const char* p : {"sensor", "reliable", "latched", "large"}) {
    EXPECT_EQ(writer(p).qos.m_publishMode.kind, eprosima::fastrtps::SYNCHRONOUS_PUBLISH_MODE) << p;
  }
  const auto reliable = writer("reliable");
  EXPECT_EQ(reliable.qos.m_reliability.kind, eprosima::fastrtps::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(reliable.times.nackSupressionDuration, eprosima::fastrtps::Duration_t(0, 5'000'000));
  // The heartbeat period (repairs of a NACK the window ignored) stays Fast DDS's 3 s.
  EXPECT_EQ(reliable.times.heartbeatPeriod, eprosima::fastrtps::Duration_t(3, 0));
  // The default writer profile is this one: ports without a qos= get it.
  eprosima::fastrtps::PublisherAttributes defaults;
  eprosima::fastrtps::xmlparser::XMLProfileManager::getDefaultPublisherAttributes(defaults);
  EXPECT_EQ(defaults.times.nackSupressionDuration, eprosima::fastrtps::Duration_t(0, 5'000'000));
}

// Launch cost (issue 13 §3, docs/performance.md "Launch"): a history preallocates
// allocated_samples payloads of its type's maximum serialised size and zeroes them when the
// endpoint is created. Fast DDS 2.9's default of 100 made every component process write ~34 MB
// (the system endpoints' unbounded types) before it did anything. Each profile that carries a
// framework type keeps its preallocation for the largest such type within 1 MiB, and can still
// grow to the history it promises.
TEST_F(ShippedProfiles, SystemEndpointsPreallocateLittleAndStillGrowToTheirHistory) {
  const std::uint32_t status = pliant::system::ComponentStatusPubSubType().m_typeSize;
  const std::uint32_t reply = pliant::system::ParameterReplyPubSubType().m_typeSize;
  const std::uint32_t result = pliant::system::TaskResultPubSubType().m_typeSize;
  ASSERT_GT(reply, 100'000u);  // unbounded sequences: fastddsgen's estimate (what the pool uses)
  struct Case {
    const char* profile;
    std::uint32_t largest;  // bytes of the largest system type written or read with it
  };
  for (const Case& c : {Case{"latched", std::max(status, result)}, Case{"reliable", reply}}) {
    for (const auto& limits : {writer(c.profile).topic.resourceLimitsQos, reader(c.profile).topic.resourceLimitsQos}) {
      EXPECT_GE(limits.allocated_samples, 1) << c.profile;
      EXPECT_LE(static_cast<std::uint64_t>(limits.allocated_samples) * c.largest, 1u << 20) << c.profile;
      EXPECT_GE(limits.max_samples, limits.allocated_samples) << c.profile;
    }
  }
  // Growth on demand needs a pool that reallocates, which is the default policy of every
  // endpoint the runtime creates.
  EXPECT_EQ(writer("reliable").historyMemoryPolicy, PREALLOCATED_WITH_REALLOC_MEMORY_MODE);
  EXPECT_EQ(writer("latched").topic.historyQos.depth, 1);
  EXPECT_GE(writer("reliable").topic.historyQos.depth, 100);
}

TEST_F(ShippedProfiles, OtherProfilesKeepDataSharingOff) {
  for (const char* p : {"sensor", "reliable", "latched"}) {
    EXPECT_EQ(writer(p).qos.data_sharing.kind(), fdds::OFF) << p;
    EXPECT_EQ(reader(p).qos.data_sharing.kind(), fdds::OFF) << p;
  }
}

// The transport kinds a participant profile configures, in order ("shm", "udp").
std::vector<std::string> transports_of(const std::string& profile) {
  fdds::DomainParticipantQos qos;
  EXPECT_EQ(fdds::DomainParticipantFactory::get_instance()->get_participant_qos_from_profile(profile, qos),
            ReturnCode_t::RETCODE_OK)
      << profile;
  EXPECT_FALSE(qos.transport().use_builtin_transports) << profile;
  std::vector<std::string> kinds;
  for (const auto& t : qos.transport().user_transports) {
    if (std::dynamic_pointer_cast<eprosima::fastdds::rtps::SharedMemTransportDescriptor>(t)) kinds.push_back("shm");
    else if (std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(t)) kinds.push_back("udp");
    else kinds.push_back("other");
  }
  return kinds;
}

TEST_F(ShippedProfiles, TransportChoicesSelectTheirParticipantProfiles) {
  using pliant::runtime::participant_profile_for_transport;
  EXPECT_EQ(transports_of(participant_profile_for_transport("shm+udp")), (std::vector<std::string>{"shm", "udp"}));
  // shm: user data over shared memory, discovery over UDPv4 on loopback (see ShmChoice below).
  EXPECT_EQ(transports_of(participant_profile_for_transport("shm")), (std::vector<std::string>{"shm", "udp"}));
  EXPECT_EQ(transports_of(participant_profile_for_transport("udp")), (std::vector<std::string>{"udp"}));
  EXPECT_EQ(participant_profile_for_transport("tcp"), "");
  pliant::runtime::DdsOptions o;
  o.transport = "tcp";
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("tcp"), std::string::npos) << why;
}

TEST_F(ShippedProfiles, UnknownPliantTransportIsAnErrorNamingIt) {
  ::setenv("PLIANT_TRANSPORT", "carrier-pigeon", 1);
  pliant::runtime::DdsOptions o;
  try {
    pliant::runtime::DdsContext c(o);
    ADD_FAILURE() << "no error";
  } catch (const pliant::runtime::DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("PLIANT_TRANSPORT='carrier-pigeon'"), std::string::npos) << e.what();
  }
  ::unsetenv("PLIANT_TRANSPORT");
}

// PLIANT_TRANSPORT=shm: discovery must not use Fast DDS 2.9's one shared-memory multicast port
// (after a kill -9 or two, respawns stopped being discovered: README, Known issues), nothing of
// it may leave the host, and user data must stay on shared memory (no second copy over UDP).
TEST_F(ShippedProfiles, ShmChoiceDiscoversOverLoopbackUdpOnly) {
  fdds::DomainParticipantQos qos;
  ASSERT_EQ(fdds::DomainParticipantFactory::get_instance()->get_participant_qos_from_profile(
                pliant::runtime::participant_profile_for_transport("shm"), qos),
            ReturnCode_t::RETCODE_OK);
  for (const auto& t : qos.transport().user_transports) {
    if (auto udp = std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(t)) {
      EXPECT_EQ(udp->interfaceWhiteList, (std::vector<std::string>{"127.0.0.1"}));
    }
  }
  const auto& builtin = qos.wire_protocol().builtin;
  ASSERT_EQ(builtin.metatrafficUnicastLocatorList.size(), 1u);
  ASSERT_EQ(builtin.metatrafficMulticastLocatorList.size(), 1u);
  for (const auto& l : builtin.metatrafficUnicastLocatorList) {
    EXPECT_EQ(l.kind, LOCATOR_KIND_UDPv4);
    EXPECT_EQ(eprosima::fastrtps::rtps::IPLocator::toIPv4string(l), "127.0.0.1");
  }
  for (const auto& l : builtin.metatrafficMulticastLocatorList) EXPECT_EQ(l.kind, LOCATOR_KIND_UDPv4);
}

// What a peer learns from discovery: the participant of a running PLIANT_TRANSPORT=shm process.
class DiscoveredLocators : public fdds::DomainParticipantListener {
 public:
  explicit DiscoveredLocators(std::string peer = "qos_profile_test_shm_peer") : peer_(std::move(peer)) {}
  void on_participant_discovery(fdds::DomainParticipant*, eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    if (info.status != eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT) return;
    std::lock_guard<std::mutex> lock(mutex_);
    if (info.info.m_participantName.to_string() != peer_) return;
    metatraffic_ = info.info.metatraffic_locators;
    user_data_ = info.info.default_locators;
    found_ = true;
    cv_.notify_all();
  }
  bool wait(std::chrono::seconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_for(lock, timeout, [this] { return found_; });
  }
  eprosima::fastrtps::rtps::RemoteLocatorList metatraffic_, user_data_;

 private:
  std::string peer_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool found_ = false;
};

TEST_F(ShippedProfiles, ShmChoiceAnnouncesSharedMemoryForDataAndLoopbackUdpForDiscovery) {
  DiscoveredLocators seen;
  pliant::runtime::DdsOptions observer_options;
  observer_options.domain = 199;
  observer_options.transport = "shm";
  observer_options.participant_name = "qos_profile_test_observer";
  observer_options.listener = &seen;
  pliant::runtime::DdsContext observer(observer_options);
  pliant::runtime::DdsOptions peer_options;
  peer_options.domain = 199;
  peer_options.transport = "shm";
  peer_options.participant_name = "qos_profile_test_shm_peer";
  pliant::runtime::DdsContext peer(peer_options);
  // Found at all: discovery works over loopback UDP alone.
  ASSERT_TRUE(seen.wait(std::chrono::seconds(10))) << "the shm participant was not discovered";
  ASSERT_FALSE(seen.user_data_.unicast.empty());
  for (const auto& l : seen.user_data_.unicast) EXPECT_EQ(l.kind, LOCATOR_KIND_SHM) << l;
  EXPECT_TRUE(seen.user_data_.multicast.empty());
  ASSERT_FALSE(seen.metatraffic_.unicast.empty());
  for (const auto& l : seen.metatraffic_.unicast) {
    EXPECT_EQ(l.kind, LOCATOR_KIND_UDPv4) << l;
    EXPECT_EQ(eprosima::fastrtps::rtps::IPLocator::toIPv4string(l), "127.0.0.1") << l;
  }
  for (const auto& l : seen.metatraffic_.multicast) EXPECT_EQ(l.kind, LOCATOR_KIND_UDPv4) << l;
}

// The default choice still announces UDPv4 user-data locators: other hosts and UDP-only tools
// (Cyclone DDS, PLIANT_TRANSPORT=udp; the observer here) reach its readers over UDP.
// That same-host writers leave UDP out for it is pinned by interop/same_host_transport_test.
TEST_F(ShippedProfiles, DefaultChoiceAnnouncesSharedMemoryAndUdpForData) {
  DiscoveredLocators seen("qos_profile_test_default_peer");
  pliant::runtime::DdsOptions observer_options;
  observer_options.domain = 51;
  observer_options.transport = "udp";
  observer_options.participant_name = "qos_profile_test_observer";
  observer_options.listener = &seen;
  pliant::runtime::DdsContext observer(observer_options);
  pliant::runtime::DdsOptions peer_options;
  peer_options.domain = 51;
  peer_options.transport = "shm+udp";
  peer_options.participant_name = "qos_profile_test_default_peer";
  pliant::runtime::DdsContext peer(peer_options);
  ASSERT_TRUE(seen.wait(std::chrono::seconds(10))) << "the default participant was not discovered";
  int udp = 0;
  for (const auto& l : seen.user_data_.unicast) udp += l.kind == LOCATOR_KIND_UDPv4;
  EXPECT_GT(udp, 0) << "no UDPv4 user-data locator announced";
}

TEST_F(ShippedProfiles, UnknownSameHostUserDataIsAnErrorNamingIt) {
  ::setenv("PLIANT_SAME_HOST_USER_DATA", "both", 1);
  pliant::runtime::DdsOptions o;
  o.domain = 51;
  try {
    pliant::runtime::DdsContext c(o);
    ADD_FAILURE() << "no error";
  } catch (const pliant::runtime::DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("PLIANT_SAME_HOST_USER_DATA='both'"), std::string::npos) << e.what();
  }
  ::unsetenv("PLIANT_SAME_HOST_USER_DATA");
}

// The shared-memory segment per participant (DdsOptions::shm_segment_size): Fast DDS 2.9 zeroes
// the whole segment at start, so a component gets one sized for what it writes, the camera
// keeps the profile's 32 MiB and a profile stays the ceiling (docs/performance.md, "Launch").
TEST(ShmSegment, SizedForFourOfTheLargestOutputSamplesWithinTheFloor) {
  using pliant::runtime::kMinComponentShmSegment;
  using pliant::runtime::shm_segment_for_outputs;
  EXPECT_EQ(kMinComponentShmSegment, 2u << 20);
  EXPECT_EQ(shm_segment_for_outputs(0), kMinComponentShmSegment);  // inputs only: system samples
  EXPECT_EQ(shm_segment_for_outputs(512u << 10), kMinComponentShmSegment);
  EXPECT_EQ(shm_segment_for_outputs((512u << 10) + 1), 4u << 20);
  // A bounded camera frame (sensing::Image, 9.4 MB of pixels) asks for more than the profile's
  // 32 MiB, which caps it: the camera keeps the segment it had.
  pliant::sensing::ImagePubSubType image;
  EXPECT_GT(image.m_typeSize, 9437184u);
  EXPECT_GE(shm_segment_for_outputs(image.m_typeSize), 32u << 20);
}

TEST(ShmSegment, OverrideValuesParseOrNameTheVariable) {
  using pliant::runtime::parse_shm_segment_size;
  EXPECT_EQ(parse_shm_segment_size("profile", "X"), 0u);
  EXPECT_EQ(parse_shm_segment_size("4M", "X"), 4u << 20);
  EXPECT_EQ(parse_shm_segment_size("512k", "X"), 512u << 10);
  EXPECT_EQ(parse_shm_segment_size("1048576", "X"), 1u << 20);
  for (const char* bad : {"", "4G", "-4M", "65535", "M", "2 M", "4MB", "99999999999"}) {
    try {
      parse_shm_segment_size(bad, "PLIANT_SHM_SEGMENT_SIZE");
      ADD_FAILURE() << "'" << bad << "' accepted";
    } catch (const pliant::runtime::DdsError& e) {
      EXPECT_NE(std::string(e.what()).find("PLIANT_SHM_SEGMENT_SIZE"), std::string::npos) << e.what();
    }
  }
}

// The one reader of $PLIANT_SHM_SEGMENT_SIZE (src/dds_env.hpp) that the component runner and
// pliant_container share: unset or empty -> no override, K/M suffixes, "profile" -> 0, and a
// bad value is an error naming the variable and the value.
TEST(ShmSegment, EnvironmentOverrideIsReadInOnePlace) {
  using pliant::runtime::shm_segment_size_from_env;
  struct Restore {
    std::optional<std::string> old;
    Restore() {
      if (const char* v = std::getenv("PLIANT_SHM_SEGMENT_SIZE")) old = v;
    }
    ~Restore() {
      if (old) setenv("PLIANT_SHM_SEGMENT_SIZE", old->c_str(), 1);
      else unsetenv("PLIANT_SHM_SEGMENT_SIZE");
    }
  } restore;
  unsetenv("PLIANT_SHM_SEGMENT_SIZE");
  EXPECT_EQ(shm_segment_size_from_env(), std::nullopt);
  setenv("PLIANT_SHM_SEGMENT_SIZE", "", 1);
  EXPECT_EQ(shm_segment_size_from_env(), std::nullopt);
  setenv("PLIANT_SHM_SEGMENT_SIZE", "8M", 1);
  EXPECT_EQ(shm_segment_size_from_env(), std::optional<std::uint32_t>(8u << 20));
  setenv("PLIANT_SHM_SEGMENT_SIZE", "256K", 1);
  EXPECT_EQ(shm_segment_size_from_env(), std::optional<std::uint32_t>(256u << 10));
  setenv("PLIANT_SHM_SEGMENT_SIZE", "3145728", 1);
  EXPECT_EQ(shm_segment_size_from_env(), std::optional<std::uint32_t>(3u << 20));
  setenv("PLIANT_SHM_SEGMENT_SIZE", "profile", 1);
  EXPECT_EQ(shm_segment_size_from_env(), std::optional<std::uint32_t>(0u));
  for (const char* bad : {"32 MiB", "lots", "4G", "1K"}) {
    setenv("PLIANT_SHM_SEGMENT_SIZE", bad, 1);
    try {
      shm_segment_size_from_env();
      ADD_FAILURE() << "'" << bad << "' accepted";
    } catch (const pliant::runtime::DdsError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("PLIANT_SHM_SEGMENT_SIZE"), std::string::npos) << what;
      EXPECT_NE(what.find(bad), std::string::npos) << what;
    }
  }
}

TEST_F(ShippedProfiles, ParticipantSegmentIsTheSmallerOfTheOptionAndTheProfiles) {
  auto segment = [](std::uint32_t option) {
    pliant::runtime::DdsOptions o;
    o.domain = 51;
    o.transport = "shm+udp";
    o.shm_segment_size = option;
    pliant::runtime::DdsContext c(o);
    // What the participant was created with, not only what the runtime reports.
    std::uint32_t in_qos = 0;
    for (const auto& d : c.participant()->get_qos().transport().user_transports) {
      if (auto shm = std::dynamic_pointer_cast<eprosima::fastdds::rtps::SharedMemTransportDescriptor>(d)) {
        in_qos = shm->segment_size();
        EXPECT_LE(shm->max_message_size(), shm->segment_size());
      }
    }
    EXPECT_EQ(in_qos, c.shm_segment_size());
    return c.shm_segment_size();
  };
  EXPECT_EQ(segment(0), 32u << 20);        // the profile's
  EXPECT_EQ(segment(2u << 20), 2u << 20);  // a component that writes small samples
  EXPECT_EQ(segment(64u << 20), 32u << 20);  // the profile is the ceiling
  EXPECT_EQ(segment(0), 32u << 20);        // the profile's descriptor was not changed in place
  pliant::runtime::DdsOptions o;
  o.shm_segment_size = 4096;
  EXPECT_THROW(pliant::runtime::DdsContext c(o), pliant::runtime::DdsError);
}

// The runtime's thread id for Fast DDS's reliable readers (components/runtime/src/dds.cpp):
// where the Fast DDS library has WriterProxy::get_thread_id (a build with assertions, as
// Debian's), the process resolves it to the runtime's definition, not the library's system
// call, and it still answers the calling thread's id -- on other threads and in a fork's child.
TEST(FastDdsWorkarounds, WriterProxyThreadIdIsTheRuntimes) {
  constexpr const char* kSymbol = "_ZNK8eprosima8fastrtps4rtps11WriterProxy13get_thread_idEv";
  void* fastdds = ::dlopen("libfastrtps.so.2.9", RTLD_NOW | RTLD_NOLOAD);
  ASSERT_NE(fastdds, nullptr) << "libfastrtps.so.2.9 is not loaded";
  void* library_own = ::dlsym(fastdds, kSymbol);
  ::dlclose(fastdds);
  if (!library_own) GTEST_SKIP() << "this Fast DDS has no assertions: nothing to replace";
  using ThreadId = int (*)(const void*);
  auto resolved = reinterpret_cast<ThreadId>(::dlsym(RTLD_DEFAULT, kSymbol));
  ASSERT_NE(resolved, nullptr);
  EXPECT_NE(reinterpret_cast<void*>(resolved), library_own) << "Fast DDS would ask the kernel on every call";
  Dl_info where{};
  ASSERT_NE(::dladdr(reinterpret_cast<void*>(resolved), &where), 0);
  EXPECT_EQ(std::string(where.dli_fname).find("libfastrtps"), std::string::npos) << where.dli_fname;

  EXPECT_EQ(resolved(nullptr), static_cast<int>(::syscall(SYS_gettid)));
  EXPECT_EQ(resolved(nullptr), static_cast<int>(::syscall(SYS_gettid)));  // cached: the same
  int other = 0, other_real = 0;
  std::thread t([&] {
    other = resolved(nullptr);
    other_real = static_cast<int>(::syscall(SYS_gettid));
  });
  t.join();
  EXPECT_EQ(other, other_real);
  EXPECT_NE(other, resolved(nullptr));
  const pid_t child = ::fork();
  if (child == 0) ::_exit(resolved(nullptr) == static_cast<int>(::syscall(SYS_gettid)) ? 0 : 1);
  int status = -1;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "a fork's child got its parent's thread id";
}

}  // namespace
