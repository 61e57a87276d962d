// Where a default (shm+udp) participant's samples go (runtime::DdsOptions::same_host_user_data,
// components/runtime/src/dds.cpp): to a reader on this host that announces shared memory, over
// shared memory only; to a UDP-only participant on this host (PLIANT_TRANSPORT=udp, standing in
// for Cyclone DDS and the Fast DDS tools, which cyclone_interop_test runs for real), over UDP.
//
// The shared-memory reader is a plain Fast DDS participant of the shipped "pliant_participant"
// profile whose UDP transport is wrapped (Fast DDS's ChainingTransport) to count the RTPS
// DATA / DATA_FRAG submessages of user writers it receives. Its receiving is Fast DDS's own;
// only the writer side is the runtime's. Fast DDS 2.9's behaviour (same_host_user_data
// "shm+udp") is measured the same way, so the counter is shown to see the duplicates it must
// not see in the default mode. The writer is another process (same_host_writer): within one
// process Fast DDS delivers without a transport. Domains 45, 47 and 50 (tests/README.md).

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/rtps/network/SenderResource.h>
#include <fastdds/rtps/transport/ChainingTransport.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <thread>

#include "pliant/idl/pliant_test_idl_traits.hpp"
#include "pliant/runtime/dds.hpp"

namespace {

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastdds::rtps;
namespace frtps = eprosima::fastrtps::rtps;
using pliant::runtime::DdsContext;
using pliant::runtime::DdsOptions;
using pliant::test::Payload;
using Clock = std::chrono::steady_clock;

constexpr int kSamples = 200;

/// RTPS DATA and DATA_FRAG submessages from user (not builtin) writers in one RTPS message.
int user_data_submessages(const frtps::octet* msg, std::uint32_t size) {
  constexpr std::uint32_t kHeader = 20;  // "RTPS", version, vendor, GUID prefix
  if (size < kHeader || msg[0] != 'R' || msg[1] != 'T' || msg[2] != 'P' || msg[3] != 'S') return 0;
  int count = 0;
  for (std::uint32_t at = kHeader; at + 4 <= size;) {
    const frtps::octet id = msg[at];
    const bool little = msg[at + 1] & 0x01;
    const std::uint32_t length = little ? msg[at + 2] | (msg[at + 3] << 8) : (msg[at + 2] << 8) | msg[at + 3];
    const std::uint32_t body = at + 4;
    // DATA 0x15, DATA_FRAG 0x16: extraFlags (2), octetsToInlineQos (2), readerId (4), writerId (4).
    if ((id == 0x15 || id == 0x16) && body + 12 <= size) {
      const frtps::octet writer_kind = msg[body + 11];
      if (writer_kind < 0xC0) ++count;
    }
    if (length == 0) break;  // the last submessage runs to the end of the message
    at = body + length;
  }
  return count;
}

/// The wrapped UDPv4 transport of the counting reader.
class CountingUdp final : public rtps::ChainingTransport {
 public:
  CountingUdp(const rtps::ChainingTransportDescriptor& d, std::atomic<int>& user_data, std::atomic<int>& messages)
      : ChainingTransport(d), user_data_(user_data), messages_(messages) {}
  rtps::TransportDescriptorInterface* get_configuration() override { return low_level_transport_->get_configuration(); }
  bool send(frtps::SenderResource* low, const frtps::octet* buffer, std::uint32_t size, frtps::LocatorsIterator* begin,
            frtps::LocatorsIterator* end, const Clock::time_point& timeout) override {
    return low->send(buffer, size, begin, end, timeout);
  }
  void receive(rtps::TransportReceiverInterface* next, const frtps::octet* buffer, std::uint32_t size,
               const rtps::Locator& local, const rtps::Locator& remote) override {
    messages_ += 1;
    user_data_ += user_data_submessages(buffer, size);
    next->OnDataReceived(buffer, size, local, remote);
  }

 private:
  std::atomic<int>& user_data_;
  std::atomic<int>& messages_;
};

struct CountingUdpDescriptor final : rtps::ChainingTransportDescriptor {
  CountingUdpDescriptor(std::shared_ptr<rtps::TransportDescriptorInterface> udp, std::atomic<int>& user_data,
                        std::atomic<int>& messages)
      : ChainingTransportDescriptor(std::move(udp)), user_data_(user_data), messages_(messages) {}
  rtps::TransportInterface* create_transport() const override { return new CountingUdp(*this, user_data_, messages_); }
  std::atomic<int>& user_data_;
  std::atomic<int>& messages_;
};

/// A reader of the shipped default profile (shared memory + UDP) that counts its UDP input.
class CountingReader {
 public:
  CountingReader(int domain, const std::string& topic_name, const std::string& profile) {
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    fdds::DomainParticipantQos qos;
    if (factory->get_participant_qos_from_profile("pliant_participant", qos) != ReturnCode_t::RETCODE_OK)
      throw std::runtime_error("no pliant_participant profile loaded");
    bool wrapped = false;
    for (auto& d : qos.transport().user_transports) {
      if (!std::dynamic_pointer_cast<rtps::UDPv4TransportDescriptor>(d)) continue;
      d = std::make_shared<CountingUdpDescriptor>(d, udp_user_data, udp_messages);
      wrapped = true;
    }
    if (!wrapped) throw std::runtime_error("pliant_participant has no UDPv4 transport");
    qos.name("counting_reader");
    participant_ = factory->create_participant(domain, qos);
    if (!participant_) throw std::runtime_error("cannot create the counting participant");
    fdds::TypeSupport type(new pliant::idl::TypeTraits<Payload>::PubSubType());
    type.register_type(participant_);
    auto* topic = participant_->create_topic(topic_name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    auto* subscriber = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    fdds::DataReaderQos rqos;
    subscriber->get_datareader_qos_from_profile(profile, rqos);
    reader_ = subscriber->create_datareader(topic, rqos);
    if (!reader_) throw std::runtime_error("cannot create the counting reader");
  }
  ~CountingReader() {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
  fdds::DataReader* reader() const { return reader_; }
  std::atomic<int> udp_user_data{0};
  std::atomic<int> udp_messages{0};

 private:
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::DataReader* reader_ = nullptr;
};

/// Takes what has arrived; returns the number of valid samples, ids checked to rise strictly
/// (no duplicate, no reordering). A best-effort reader may skip ids (a sample lost under load,
/// which the best-effort cases tolerate by count); a reliable one cannot, and its cases
/// require every sample.
int take_all(fdds::DataReader* reader, int& next_id) {
  Payload p;
  fdds::SampleInfo info;
  int n = 0;
  while (reader->take_next_sample(&p, &info) == ReturnCode_t::RETCODE_OK) {
    if (!info.valid_data) continue;
    EXPECT_GE(p.id(), static_cast<std::uint64_t>(next_id)) << "out of order or duplicated";
    next_id = static_cast<int>(p.id()) + 1;
    ++n;
  }
  return n;
}

struct Received {
  int shm_reader = 0;
  int udp_reader = 0;
  int udp_user_data = 0;  // user DATA submessages on the shared-memory reader's UDP input
  int udp_messages = 0;   // every RTPS message on it (discovery included)
  int writer_exit = -1;
};

/// A writer process (same_host_writer, same_host_user_data `mode`), a counting shm+udp reader
/// and a UDP-only reader in this process, all on this host; kSamples samples of 1 KiB with the
/// QoS profile `qos` on both sides.
Received run(int domain, const std::string& mode, const std::string& qos) {
  DdsOptions uo;
  uo.domain = domain;
  uo.participant_name = "udp_reader";
  uo.transport = "udp";
  DdsContext udp_ctx(uo);  // loads the shipped profiles (process-global) the counting reader needs
  auto* udp_reader = udp_ctx.create_reader(udp_ctx.topic<Payload>("same_host/payload"), qos);
  CountingReader shm_reader(domain, "same_host/payload", qos);
  const std::string d = std::to_string(domain), n = std::to_string(kSamples);
  const pid_t writer = fork();
  if (writer == 0) {
    ::execl(PLIANT_SAME_HOST_WRITER, PLIANT_SAME_HOST_WRITER, "--domain", d.c_str(), "--mode", mode.c_str(),
            "--readers", "2", "--samples", n.c_str(), "--size", "1024", "--qos", qos.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  Received r;
  int shm_next = 0, udp_next = 0, status = 0;
  bool exited = false;
  auto until = Clock::now() + std::chrono::seconds(45);
  while (Clock::now() < until && (r.shm_reader < kSamples || r.udp_reader < kSamples || !exited)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    r.shm_reader += take_all(shm_reader.reader(), shm_next);
    r.udp_reader += take_all(udp_reader, udp_next);
    if (!exited && ::waitpid(writer, &status, WNOHANG) == writer) {
      exited = true;
      r.writer_exit = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      // Whatever is still in flight (a duplicate on UDP) arrives within this.
      until = std::min(until, Clock::now() + std::chrono::milliseconds(500));
    }
  }
  if (!exited) {
    ::kill(writer, SIGKILL);
    ::waitpid(writer, &status, 0);
  }
  r.udp_user_data = shm_reader.udp_user_data.load();
  r.udp_messages = shm_reader.udp_messages.load();
  return r;
}

TEST(SameHostTransport, DefaultReliableWriterReachesTheSameHostReaderOverSharedMemoryAndTheUdpReaderOverUdp) {
  const Received r = run(45, "shm", "reliable");
  EXPECT_EQ(r.writer_exit, 0);
  EXPECT_EQ(r.shm_reader, kSamples);
  EXPECT_EQ(r.udp_reader, kSamples);
  EXPECT_EQ(r.udp_user_data, 0) << "the shared-memory reader got user data over UDP too";
  // Its UDP input is alive: discovery (SPDP, SEDP) still reaches it over UDP.
  EXPECT_GT(r.udp_messages, 0);
}

// Best effort (the "sensor" profile: tracker, estimates) is where Fast DDS 2.9's StatelessWriter
// sends a same-host sample over both transports; reliable writers already did not (measured).
TEST(SameHostTransport, DefaultBestEffortWriterSendsNoSameHostSampleOverUdp) {
  const Received r = run(47, "shm", "sensor");
  EXPECT_EQ(r.writer_exit, 0);
  // Best effort on a loaded 2-core machine may drop a few; none of them may come over UDP.
  EXPECT_GE(r.shm_reader, kSamples * 9 / 10);
  EXPECT_GE(r.udp_reader, kSamples * 9 / 10);
  EXPECT_EQ(r.udp_user_data, 0) << "the shared-memory reader got user data over UDP too";
  EXPECT_GT(r.udp_messages, 0);
}

TEST(SameHostTransport, FastDdsOwnBestEffortSendsEverySameHostSampleOverBoth) {
  const Received r = run(50, "shm+udp", "sensor");
  EXPECT_EQ(r.writer_exit, 0);
  EXPECT_GE(r.shm_reader, kSamples * 9 / 10);
  EXPECT_GE(r.udp_reader, kSamples * 9 / 10);
  // The counter sees the duplicates the default mode must not send.
  EXPECT_GE(r.udp_user_data, kSamples * 9 / 10);
}

TEST(SameHostTransport, AnUnknownModeIsRefusedNamingIt) {
  DdsOptions o;
  o.domain = 45;
  o.same_host_user_data = "udp";
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("same_host_user_data 'udp'"), std::string::npos) << why;
  EXPECT_THROW(DdsContext{o}, pliant::runtime::DdsError);
}

}  // namespace
