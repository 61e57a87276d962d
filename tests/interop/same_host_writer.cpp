// The writer process of same_host_transport_test (its readers live in the test process: Fast
// DDS delivers within a process without any transport, so the writer must be another one).
// A default-profile (shm+udp) runtime participant with same_host_user_data = --mode; waits until
// --readers readers matched, writes --samples samples of --size bytes (ids 0, 1, ...) with the
// writer profile --qos, 2 ms apart, waits until a reliable writer's are acknowledged, exits 0.
// Exits 1 naming what failed.
//
//   same_host_writer --domain D --mode shm|shm+udp [--readers 2] [--samples 200] [--size 1024]
//                    [--qos reliable|sensor]
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>

#include "pliant/idl/pliant_test_idl_traits.hpp"
#include "pliant/runtime/dds.hpp"

int main(int argc, char** argv) {
  int domain = -1, readers = 2, samples = 200, size = 1024;
  std::string mode, qos = "reliable";
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--domain") domain = std::stoi(argv[i + 1]);
    else if (a == "--mode") mode = argv[i + 1];
    else if (a == "--readers") readers = std::stoi(argv[i + 1]);
    else if (a == "--samples") samples = std::stoi(argv[i + 1]);
    else if (a == "--size") size = std::stoi(argv[i + 1]);
    else if (a == "--qos") qos = argv[i + 1];
    else {
      std::fprintf(stderr, "same_host_writer: unknown argument '%s'\n", a.c_str());
      return 2;
    }
  }
  if (domain < 0 || mode.empty()) {
    std::fprintf(stderr, "usage: %s --domain D --mode shm|shm+udp [--readers N] [--samples N] [--size B]\n", argv[0]);
    return 2;
  }
  try {
    pliant::runtime::DdsOptions o;
    o.domain = domain;
    o.participant_name = "same_host_writer";
    o.transport = "shm+udp";
    o.same_host_user_data = mode;
    pliant::runtime::DdsContext ctx(o);
    auto* writer = ctx.create_writer(ctx.topic<pliant::test::Payload>("same_host/payload"), qos);
    using Clock = std::chrono::steady_clock;
    for (auto until = Clock::now() + std::chrono::seconds(20);;) {
      eprosima::fastdds::dds::PublicationMatchedStatus s;
      writer->get_publication_matched_status(s);
      if (s.current_count >= readers) break;
      if (Clock::now() > until) {
        std::fprintf(stderr, "same_host_writer: %d of %d readers matched within 20 s\n", s.current_count, readers);
        return 1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    // The readers' side of the match (our writer in their discovery) may trail ours.
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    pliant::test::Payload p;
    p.data().assign(static_cast<std::size_t>(size), 0x5a);
    for (int i = 0; i < samples; ++i) {
      p.id(static_cast<std::uint64_t>(i));
      if (!writer->write(&p)) {
        std::fprintf(stderr, "same_host_writer: write %d refused\n", i);
        return 1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    if (qos == "reliable" && writer->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(10, 0)) != ReturnCode_t::RETCODE_OK) {
      std::fprintf(stderr, "same_host_writer: samples not acknowledged within 10 s\n");
      return 1;
    }
    std::printf("wrote %d\n", samples);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "same_host_writer: %s\n", e.what());
    return 1;
  }
  return 0;
}
