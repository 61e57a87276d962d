// OutputPort (components/runtime/include/pliant/runtime/ports.hpp) against a real Fast DDS
// participant: a sample of an unbounded type too large for the participant's shared-memory
// segment is reported once per port (the segment is sized from the outputs' declared maxima,
// runner.cpp ComponentRunner::shm_segment_size), and a declared maximum sizes that segment.
#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "pliant/idl/dlo_traits.hpp"
#include "pliant/runtime/clock.hpp"
#include "pliant/runtime/dds.hpp"
#include "pliant/runtime/ports.hpp"

namespace {

using pliant::sensing::Contour2D;
namespace rt = pliant::runtime;
namespace dds = eprosima::fastdds::dds;

constexpr int kDomain = 230;  // tests/README.md "DDS domains"
constexpr std::uint32_t kSegment = 2u << 20;

struct Report {
  rt::PortFault kind;
  std::string detail;
  bool first;
};

// A serialised Contour2D of about `bytes` (16 bytes per point).
Contour2D contour_of(std::size_t bytes) {
  Contour2D c;
  c.points().resize(bytes / 16);
  return c;
}

TEST(OutputPortSegmentFit, AnUnboundedSampleOverAQuarterOfTheSegmentIsReportedOnceAndStillSent) {
  rt::DdsOptions o;
  o.domain = kDomain;
  o.participant_name = "segment_fit_writer";
  o.shm_segment_size = kSegment;
  rt::DdsContext writer_dds(o);
  ASSERT_EQ(writer_dds.shm_segment_size(), kSegment);

  rt::Clock clock;
  rt::WakeSignal wake;
  rt::OutputPort<Contour2D> port("contour", "test/segment_fit", "reliable", "large contours");
  std::vector<Report> reports;
  port.set_fault_handler([&](const rt::PortBase&, rt::PortFault kind, const std::string& detail, bool first) {
    reports.push_back({kind, detail, first});
  });
  port.open(writer_dds, clock, wake);

  // A reader in another participant, so every write goes through DDS.
  rt::DdsOptions r;
  r.domain = kDomain;
  r.participant_name = "segment_fit_reader";
  rt::DdsContext reader_dds(r);
  auto* reader = reader_dds.create_reader(reader_dds.topic<Contour2D>("test/segment_fit"), "reliable");
  ASSERT_NE(reader, nullptr);
  for (int i = 0; i < 500 && port.matched() == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_GT(port.matched(), 0) << "the reader never matched";

  Contour2D fits = contour_of(kSegment / 4 - 4096);
  ASSERT_TRUE(port.write(fits));
  EXPECT_TRUE(reports.empty()) << reports.front().detail;

  Contour2D over = contour_of(kSegment / 4 + 4096);
  ASSERT_TRUE(port.write(over)) << "an oversize sample is reported, not refused";
  ASSERT_EQ(reports.size(), 1u);
  EXPECT_EQ(reports[0].kind, rt::PortFault::kOversizeForSegment);
  EXPECT_TRUE(reports[0].first);
  EXPECT_NE(reports[0].detail.find("2048 KiB"), std::string::npos) << reports[0].detail;
  EXPECT_NE(reports[0].detail.find("test/segment_fit"), std::string::npos) << reports[0].detail;
  EXPECT_NE(reports[0].detail.find("set_max_sample_bytes"), std::string::npos) << reports[0].detail;
  EXPECT_NE(reports[0].detail.find("PLIANT_SHM_SEGMENT_SIZE"), std::string::npos) << reports[0].detail;

  // Once per port: the next ones go out unchecked, and nothing is counted as a fault.
  ASSERT_TRUE(port.write(over));
  EXPECT_EQ(reports.size(), 1u);
  EXPECT_FALSE(port.faults().any());
  EXPECT_EQ(port.faults().write_failures, 0u);

  // All three arrived.
  int taken = 0;
  Contour2D got;
  dds::SampleInfo info;
  for (int i = 0; i < 500 && taken < 3; ++i) {
    while (reader->take_next_sample(&got, &info) == ReturnCode_t::RETCODE_OK) taken += info.valid_data ? 1 : 0;
    if (taken < 3) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(taken, 3);
  port.close();
  reader_dds.delete_reader(reader);
}

TEST(OutputPortSegmentFit, ADeclaredMaximumSizesTheSegmentOfAnUnboundedType) {
  rt::OutputPort<Contour2D> port("contour", "test/segment_fit_declared", "reliable", "large contours");
  const std::size_t estimate = port.max_sample_bytes();  // fastddsgen's 100 points
  EXPECT_GT(estimate, 100u * 16u);
  EXPECT_LT(estimate, 64u * 1024u);
  EXPECT_EQ(rt::shm_segment_for_outputs(estimate), rt::kMinComponentShmSegment);

  port.set_max_sample_bytes(3u << 20);  // a 3 MB contour: four in flight need 12 MB -> 16 MiB
  EXPECT_EQ(port.max_sample_bytes(), 3u << 20);
  EXPECT_EQ(rt::shm_segment_for_outputs(port.max_sample_bytes()), 16u << 20);

  port.set_max_sample_bytes(10);  // below the type's own estimate: the estimate stays
  EXPECT_EQ(port.max_sample_bytes(), estimate);
}

}  // namespace
