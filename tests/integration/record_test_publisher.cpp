// record_test_publisher: writers for the `pliant record` tests and bench, publishing a known
// number of samples whose content says which they are.
//
//   record_test_publisher --domain D [--topic T | --topics N --prefix P] [--rate HZ]
//       [--count N] [--size BYTES] [--image WxH] [--profile P] [--wait-readers S] [--linger S]
//
// VectorStamped samples (data = [index, send time s, padding...] sized to about --size
// serialized bytes; at least the 2 values test_listener checks), or with --image bgr8 Image
// samples of W x H x 3 bytes. --topics N writes N topics P0..P{N-1} in one loop at --rate each.
// --wait-readers S: before the first sample, wait up to S s until every writer has a matched
// reader (so a recorder started first misses nothing). --count 0: until SIGINT/SIGTERM.
// --linger S: keep the writers S s after the last sample (reliable repairs, latched readers).
// Prints "published TOPIC N late_us L" per topic at the end, L = the largest lateness of a
// sample against its schedule.

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <signal.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "pliant/idl/common_traits.hpp"
#include "pliant/idl/dlo_traits.hpp"
#include "pliant/runtime/clock.hpp"
#include "pliant/runtime/dds.hpp"

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop = true; }

[[noreturn]] void usage(const std::string& why) {
  std::fprintf(stderr, "record_test_publisher: %s\n", why.c_str());
  std::exit(2);
}

namespace fdds = eprosima::fastdds::dds;

struct Options {
  int domain = -1;
  std::vector<std::string> topics;
  double rate = 100, wait_readers_s = 0, linger_s = 0;
  long long count = 100;
  std::size_t size = 64;
  int width = 0, height = 0;
  std::string profile = "reliable";
};

template <class T>
int run(pliant::runtime::DdsContext& dds, const Options& o, T& sample, void (*update)(T&, std::uint64_t, double)) {
  std::vector<fdds::DataWriter*> writers;
  for (const auto& t : o.topics) {
    auto* w = dds.create_writer(dds.topic<T>(t), o.profile, nullptr, fdds::StatusMask::none());
    if (!w) usage("cannot create a writer on " + t);
    writers.push_back(w);
  }
  if (o.wait_readers_s > 0) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(o.wait_readers_s);
    for (auto* w : writers) {
      fdds::PublicationMatchedStatus st;
      while (!g_stop && std::chrono::steady_clock::now() < until &&
             (w->get_publication_matched_status(st), st.current_count < 1)) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
      if (st.current_count < 1) usage("no reader matched " + w->get_topic()->get_name() + " in time");
    }
    // A matched reader may still be connecting its other transport: let discovery settle.
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
  }
  std::printf("ready\n");
  std::fflush(stdout);
  const auto period = std::chrono::nanoseconds(static_cast<std::int64_t>(1e9 / o.rate));
  auto next = std::chrono::steady_clock::now();
  std::vector<std::uint64_t> sent(writers.size(), 0);
  std::int64_t late_ns = 0;
  for (std::uint64_t i = 0; !g_stop && (o.count == 0 || i < static_cast<std::uint64_t>(o.count)); ++i) {
    for (std::size_t k = 0; k < writers.size(); ++k) {
      update(sample, i, pliant::runtime::Clock::wall_ns() * 1e-9);
      if (writers[k]->write(&sample)) ++sent[k];
    }
    next += period;
    const auto now = std::chrono::steady_clock::now();
    late_ns = std::max<std::int64_t>(late_ns, std::chrono::duration_cast<std::chrono::nanoseconds>(now - next).count());
    std::this_thread::sleep_until(next);
  }
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(o.linger_s);
  while (!g_stop && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  for (std::size_t k = 0; k < writers.size(); ++k) {
    writers[k]->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(2, 0));
    std::printf("published %s %llu late_us %lld\n", o.topics[k].c_str(), static_cast<unsigned long long>(sent[k]),
                static_cast<long long>(late_ns / 1000));
    dds.delete_writer(writers[k]);
  }
  std::fflush(stdout);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  std::string prefix = "rec/t";
  int n_topics = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage("missing value for " + a);
      return argv[++i];
    };
    if (a == "--domain") o.domain = std::atoi(value().c_str());
    else if (a == "--topic") o.topics.push_back(value());
    else if (a == "--topics") n_topics = std::atoi(value().c_str());
    else if (a == "--prefix") prefix = value();
    else if (a == "--rate") o.rate = std::atof(value().c_str());
    else if (a == "--count") o.count = std::atoll(value().c_str());
    else if (a == "--size") o.size = static_cast<std::size_t>(std::atol(value().c_str()));
    else if (a == "--image") {
      const std::string v = value();
      if (std::sscanf(v.c_str(), "%dx%d", &o.width, &o.height) != 2 || o.width <= 0 || o.height <= 0) usage("--image WxH");
    } else if (a == "--profile") o.profile = value();
    else if (a == "--wait-readers") o.wait_readers_s = std::atof(value().c_str());
    else if (a == "--linger") o.linger_s = std::atof(value().c_str());
    else usage("unknown option " + a);
  }
  for (int k = 0; k < n_topics; ++k) o.topics.push_back(prefix + std::to_string(k));
  if (o.domain < 0 || o.domain > 232 || o.topics.empty() || !(o.rate > 0) || o.count < 0) {
    usage("needs --domain 0..232, --topic or --topics, --rate > 0, --count >= 0");
  }
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  pliant::runtime::DdsOptions dds_options;
  dds_options.domain = o.domain;
  dds_options.participant_name = "record_test_publisher";
  pliant::runtime::DdsContext dds(dds_options);
  if (o.width > 0) {
    pliant::sensing::Image img;
    img.header().frame_id("camera");
    img.width(static_cast<std::uint32_t>(o.width));
    img.height(static_cast<std::uint32_t>(o.height));
    img.encoding("bgr8");
    img.step(static_cast<std::uint32_t>(o.width * 3));
    img.data(std::vector<std::uint8_t>(static_cast<std::size_t>(o.width) * o.height * 3, 0));
    for (std::size_t i = 0; i < img.data().size(); ++i) img.data()[i] = static_cast<std::uint8_t>((i * 7) >> 5);
    return run<pliant::sensing::Image>(dds, o, img, [](pliant::sensing::Image& v, std::uint64_t i, double) {
      v.header().seq(i);
      v.data()[0] = static_cast<std::uint8_t>(i);
    });
  }
  pliant::common::VectorStamped s;
  s.header().frame_id("rec");
  // Header ~ 4 + 8 + 4 + 4 + 8 bytes, sequence length 4, then 8 per double.
  const std::size_t doubles = std::max<std::size_t>(2, o.size > 40 ? (o.size - 40) / 8 : 2);
  s.data(std::vector<double>(doubles, 0.25));
  return run<pliant::common::VectorStamped>(dds, o, s, [](pliant::common::VectorStamped& v, std::uint64_t i, double t) {
    v.header().seq(i);
    v.header().stamp_ns(static_cast<std::int64_t>(t * 1e9));
    v.data()[0] = static_cast<double>(i);
    v.data()[1] = t;
  });
}
