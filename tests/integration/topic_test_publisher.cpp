// topic_test_publisher: a bare DDS writer for the `pliant topic` integration tests, where a
// component would not do: samples of any size (bw on image-sized data), any QoS profile, and
// a type the topic tool does not link (pliant::test::Payload, for "unknown type").
//
//   topic_test_publisher --domain D --topic T [--type vector|payload] [--profile P]
//                        [--rate HZ] [--size N] [--duration S]
//                        [--deadline S] [--reader-deadline S]
//
// --size is the number of doubles (vector) or bytes (payload) per sample. --deadline sets the
// writer's offered deadline; --reader-deadline adds a reader of the same topic requesting
// that deadline (so that `topic info` sees a deadline pair). Prints
// "payload_bytes=<serialized size incl. encapsulation>" once the writer exists, then
// publishes until --duration elapses or SIGINT/SIGTERM.

#include <signal.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string>
#include <thread>

#include "pliant/idl/common_traits.hpp"
#include "pliant/idl/pliant_test_idl_traits.hpp"
#include "pliant/runtime/dds.hpp"

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop = true; }

[[noreturn]] void usage(const char* why) {
  std::fprintf(stderr, "topic_test_publisher: %s\n", why);
  std::exit(2);
}

template <class T>
std::uint32_t serialized_length(T& sample) {
  typename pliant::idl::TypeTraits<T>::PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&sample)());
  if (!type.serialize(&sample, &payload)) usage("cannot serialize the sample");
  return payload.length;
}

eprosima::fastrtps::Duration_t duration(double s) {
  if (s <= 0) return eprosima::fastrtps::c_TimeInfinite;
  return eprosima::fastrtps::Duration_t(s);
}

struct Options {
  std::string topic, profile = "reliable";
  double rate = 10, duration_s = 0, deadline_s = 0, reader_deadline_s = 0;
};

template <class T>
int publish(pliant::runtime::DdsContext& dds, const Options& o, T& sample,
            const std::function<void(T&, std::uint64_t)>& update) {
  namespace fdds = eprosima::fastdds::dds;
  auto* topic = dds.topic<T>(o.topic);
  fdds::DataWriterQos wq;
  if (dds.publisher()->get_datawriter_qos_from_profile(o.profile, wq) != ReturnCode_t::RETCODE_OK) {
    usage(("unknown writer profile " + o.profile).c_str());
  }
  wq.deadline().period = duration(o.deadline_s);
  auto* writer = dds.publisher()->create_datawriter(topic, wq);
  if (!writer) usage("cannot create the writer");
  fdds::DataReader* reader = nullptr;
  if (o.reader_deadline_s > 0) {
    fdds::DataReaderQos rq;
    dds.subscriber()->get_datareader_qos_from_profile(o.profile, rq);
    rq.deadline().period = duration(o.reader_deadline_s);
    reader = dds.subscriber()->create_datareader(topic, rq);
    if (!reader) usage("cannot create the reader");
  }
  std::printf("payload_bytes=%u\n", serialized_length(sample));
  std::fflush(stdout);
  const auto period = std::chrono::nanoseconds(static_cast<std::int64_t>(1e9 / o.rate));
  const auto start = std::chrono::steady_clock::now();
  auto next = start;
  for (std::uint64_t i = 0; !g_stop; ++i) {
    if (o.duration_s > 0 && std::chrono::steady_clock::now() - start >= std::chrono::duration<double>(o.duration_s)) {
      break;
    }
    update(sample, i);
    writer->write(&sample);
    next += period;
    std::this_thread::sleep_until(next);
  }
  dds.delete_reader(reader);
  dds.delete_writer(writer);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  int domain = -1;
  std::string type = "vector";
  long size = 2;
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage(("missing value for " + a).c_str());
      return argv[++i];
    };
    if (a == "--domain") domain = std::atoi(value().c_str());
    else if (a == "--topic") o.topic = value();
    else if (a == "--type") type = value();
    else if (a == "--profile") o.profile = value();
    else if (a == "--rate") o.rate = std::atof(value().c_str());
    else if (a == "--size") size = std::atol(value().c_str());
    else if (a == "--duration") o.duration_s = std::atof(value().c_str());
    else if (a == "--deadline") o.deadline_s = std::atof(value().c_str());
    else if (a == "--reader-deadline") o.reader_deadline_s = std::atof(value().c_str());
    else usage(("unknown option " + a).c_str());
  }
  if (domain < 0 || domain > 232 || o.topic.empty() || !(o.rate > 0) || size < 0) {
    usage("needs --domain 0..232, --topic, --rate > 0, --size >= 0");
  }
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  pliant::runtime::DdsOptions dds_options;
  dds_options.domain = domain;
  dds_options.participant_name = "topic_test_publisher";
  pliant::runtime::DdsContext dds(dds_options);
  if (type == "vector") {
    pliant::common::VectorStamped s;
    s.header().frame_id("bench");
    s.data(std::vector<double>(static_cast<std::size_t>(size), 0.5));
    return publish<pliant::common::VectorStamped>(dds, o, s, [](pliant::common::VectorStamped& v, std::uint64_t i) {
                                                    v.header().seq(i);
                                                    if (!v.data().empty()) v.data()[0] = static_cast<double>(i);
                                                  });
  }
  if (type == "payload") {
    pliant::test::Payload p;
    p.data(std::vector<std::uint8_t>(static_cast<std::size_t>(size), 7));
    return publish<pliant::test::Payload>(dds, o, p, [](pliant::test::Payload& v, std::uint64_t i) { v.id(i); });
  }
  usage("--type must be vector or payload");
}
