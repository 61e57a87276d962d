// Discovery server mode (runtime::DdsOptions::discovery, `pliant launch --discovery-server`;
// README "Discovery server"): the server list parser, the options' validation, the errors a bad
// value gives (naming the value and where it came from), and one server with a client and a
// super client on loopback. DDS domain 41, server port 11941 (tests/README.md).
#include <gtest/gtest.h>
#include <stdlib.h>

#include <chrono>
#include <cstdio>
#include <mutex>
#include <set>
#include <string>
#include <thread>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>

#include "pliant/idl/system_traits.hpp"
#include "pliant/runtime/dds.hpp"
#include "pliant/runtime/system_topics.hpp"
#include "tools/pliant/launch/launcher.hpp"

namespace {

using pliant::runtime::DdsContext;
using pliant::runtime::DdsError;
using pliant::runtime::DdsOptions;
using pliant::runtime::parse_discovery_servers;

constexpr int kDomain = 41;
const std::string kServer = "127.0.0.1:11941";

std::string error_of(const std::string& list) {
  try {
    parse_discovery_servers(list, "ROS_DISCOVERY_SERVER");
  } catch (const DdsError& e) {
    return e.what();
  }
  return "";
}

TEST(DiscoveryServers, ParsesRosDiscoveryServerLists) {
  auto one = parse_discovery_servers("127.0.0.1:11941", "x");
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].ip, "127.0.0.1");
  EXPECT_EQ(one[0].port, 11941);
  EXPECT_EQ(one[0].id, 0);
  EXPECT_EQ(one[0].str(), "127.0.0.1:11941");
  // No port: Fast DDS's default; an empty position skips a server id (ROS 2's convention).
  auto two = parse_discovery_servers("10.0.0.2;;192.168.1.5:12000", "x");
  ASSERT_EQ(two.size(), 2u);
  EXPECT_EQ(two[0].port, pliant::runtime::kDefaultDiscoveryServerPort);
  EXPECT_EQ(two[1].id, 2);
  EXPECT_EQ(two[1].str(), "192.168.1.5:12000");
}

TEST(DiscoveryServers, BadEntriesAreNamedWithTheValueAndWhereItCameFrom) {
  for (const std::string bad : {"localhost:11811", "127.0.0.1:0", "127.0.0.1:65536", "127.0.0.1:", "127.0.0.1:11x",
                                "127.0.0:11811", "", ";;", "127.0.0.1:11811:3"}) {
    const std::string e = error_of(bad);
    ASSERT_FALSE(e.empty()) << "'" << bad << "' was accepted";
    EXPECT_NE(e.find("ROS_DISCOVERY_SERVER '" + bad + "'"), std::string::npos) << e;
    EXPECT_NE(e.find("IPv4[:port]"), std::string::npos) << e;
  }
  EXPECT_NE(error_of("127.0.0.1:11811;nohost").find("server 'nohost' is not an IPv4 address"), std::string::npos);
  EXPECT_NE(error_of("127.0.0.1:99999").find("no port in 1..65535"), std::string::npos);
}

TEST(DiscoveryServers, OptionsValidateModeAndAddress) {
  DdsOptions o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.discovery = "server";
  EXPECT_FALSE(o.IsValid(&why));  // a server needs its address
  o.discovery_servers = "127.0.0.1:11941;127.0.0.1:11942";
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("one ip:port"), std::string::npos) << why;
  o.discovery_servers = kServer;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.discovery = "peer";
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("discovery 'peer'"), std::string::npos) << why;
  o = DdsOptions{};
  o.env_discovery_role = "server";
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("env_discovery_role 'server'"), std::string::npos) << why;
}

TEST(DiscoveryServers, LaunchOptionRefusesABadAddressNamingIt) {
  pliant::launch::LaunchOptions o;
  o.file = "x.xml";
  std::string why;
  o.discovery_server = "127.0.0.1:11941";
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.discovery_server = "my-host:11941";
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("--discovery-server 'my-host:11941'"), std::string::npos) << why;
  o.discovery_server = "127.0.0.1:1;127.0.0.1:2";
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("one ip:port"), std::string::npos) << why;
}

// The variable is read when the participant is created: a bad value fails there, naming it,
// instead of Fast DDS's fallback to simple discovery (a process nobody in the deployment sees).
TEST(DiscoveryServers, BadEnvironmentValueFailsTheParticipant) {
  ::setenv(pliant::runtime::kDiscoveryServerEnv, "127.0.0.1:port", 1);
  DdsOptions o;
  o.domain = kDomain;
  try {
    DdsContext ctx(o);
    ADD_FAILURE() << "a participant was created with ROS_DISCOVERY_SERVER=127.0.0.1:port";
  } catch (const DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("ROS_DISCOVERY_SERVER '127.0.0.1:port'"), std::string::npos) << e.what();
  }
  // "simple" ignores the variable.
  o.discovery = "simple";
  DdsContext simple(o);
  EXPECT_EQ(simple.discovery(), "simple");
  ::unsetenv(pliant::runtime::kDiscoveryServerEnv);
  DdsOptions client;
  client.domain = kDomain;
  client.discovery = "client";  // and no server anywhere
  EXPECT_THROW(DdsContext{client}, DdsError);
}

// Writers discovered by a participant, by topic name.
class WriterSeen : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  void on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant*,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    std::lock_guard<std::mutex> lock(mutex_);
    if (info.status == eprosima::fastrtps::rtps::WriterDiscoveryInfo::DISCOVERED_WRITER)
      topics_.insert(info.info.topicName().to_string());
  }
  bool wait(const std::string& topic, double seconds) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < until) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (topics_.count(topic)) return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return false;
  }

 private:
  std::mutex mutex_;
  std::set<std::string> topics_;
};

// A server, a client writing a topic, a super client and a simple participant without
// endpoints: the super client learns the client's writer through the server, the simple
// participant does not; a second server on the same port is refused, naming the address.
TEST(DiscoveryServers, SuperClientSeesAClientsWriterThroughTheServerASimplePeerDoesNot) {
  DdsOptions s;
  s.domain = kDomain;
  s.participant_name = "test server";
  s.discovery = "server";
  s.discovery_servers = kServer;
  DdsContext server(s);
  EXPECT_EQ(server.discovery(), "server " + kServer);

  WriterSeen by_super_client, by_simple;
  DdsOptions sc;
  sc.domain = kDomain;
  sc.participant_name = "test super client";
  sc.discovery = "super_client";
  sc.discovery_servers = kServer;
  sc.listener = &by_super_client;
  sc.listener_mask = eprosima::fastdds::dds::StatusMask::none();
  DdsContext super_client(sc);
  DdsOptions simple_options = sc;
  simple_options.participant_name = "test simple";
  simple_options.discovery = "simple";
  simple_options.discovery_servers.clear();
  simple_options.listener = &by_simple;
  DdsContext simple(simple_options);

  DdsOptions c;
  c.domain = kDomain;
  c.participant_name = "test client";
  c.discovery = "client";
  c.discovery_servers = kServer;
  DdsContext client(c);
  EXPECT_EQ(client.discovery(), "client " + kServer);
  const auto started = std::chrono::steady_clock::now();
  client.create_writer(client.topic<pliant::system::Stop>("discovery_test/stop"), "latched");

  EXPECT_TRUE(by_super_client.wait("discovery_test/stop", 10.0)) << "the super client did not see the writer in 10 s";
  std::printf("super client saw the client's writer after %.3f s\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
  // Simple discovery of the same domain on the same host takes ~0.1 s; 2 s without a sighting
  // is the trade the mode makes (README, "Discovery server").
  EXPECT_FALSE(by_simple.wait("discovery_test/stop", 2.0)) << "a simple-discovery participant saw a client's writer";

  DdsOptions again = s;
  again.participant_name = "second server";
  try {
    DdsContext second(again);
    ADD_FAILURE() << "a second server on " << kServer << " was created";
  } catch (const DdsError& e) {
    EXPECT_NE(std::string(e.what()).find(kServer), std::string::npos) << e.what();
  }
}

}  // namespace
