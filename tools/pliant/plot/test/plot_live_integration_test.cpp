// `pliant plot --live` against a writer on the DDS graph (domain 136, tests/README.md): the
// samples are decoded by type from the graph, the figure names the field and the header
// stamp, --count ends the collection; a topic nobody writes is "not found" naming the domain.
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "pliant/idl/common_traits.hpp"
#include "pliant/runtime/dds.hpp"
#include "tools/pliant/commands.hpp"

namespace {

constexpr int kDomain = 136;

int run(std::vector<std::string> words) {
  words.insert(words.begin(), "plot");
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  return pliant::cli::run_plot(static_cast<int>(argv.size()), argv.data());
}

std::string decoded_svg_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string svg = ss.str();
  std::string out;
  for (std::size_t i = 0; i < svg.size(); ++i) {
    if (svg.compare(i, 3, "&#x") == 0) {
      const auto semi = svg.find(';', i);
      const long c = std::strtol(svg.substr(i + 3, semi - i - 3).c_str(), nullptr, 16);
      out += c < 128 ? static_cast<char>(c) : '?';
      i = semi;
    } else {
      out += svg[i];
    }
  }
  return out;
}

TEST(PlotLive, PlotsTheSamplesOfARunningWriter) {
  char tmpl[] = "/tmp/pliant_plot_live_XXXXXX";
  ASSERT_NE(::mkdtemp(tmpl), nullptr);
  const std::string dir = tmpl, out = dir + "/live.svg";
  pliant::runtime::DdsOptions o;
  o.domain = kDomain;
  o.participant_name = "plot_live_test_writer";
  pliant::runtime::DdsContext dds(o);
  auto* writer = dds.create_writer(dds.topic<pliant::common::VectorStamped>("plot_test/ramp"), "reliable");
  ASSERT_NE(writer, nullptr);
  std::atomic<bool> stop{false};
  std::thread publisher([&] {
    pliant::common::VectorStamped s;
    for (std::int64_t i = 0; !stop; ++i) {
      s.header().stamp_ns(i * 10'000'000);
      s.header().seq(static_cast<std::uint64_t>(i));
      s.data({0.5 * static_cast<double>(i), 1.0});
      writer->write(&s);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  });
  testing::internal::CaptureStderr();
  const int rc = run({"--live", "plot_test/ramp.data[0]", "--domain", std::to_string(kDomain), "--wait", "10",
                      "--count", "30", "--duration", "20", "-o", out});
  const int missing = run({"--live", "plot_test/nobody.data[0]", "--domain", std::to_string(kDomain), "--wait", "0.5",
                           "-o", dir + "/none.svg"});
  const std::string err = testing::internal::GetCapturedStderr();
  stop = true;
  publisher.join();
  EXPECT_EQ(rc, 0) << err;
  EXPECT_NE(err.find("plot_test/ramp: 30 sample(s)"), std::string::npos) << err;
  const std::string text = decoded_svg_text(out);
  EXPECT_NE(text.find("plot_test/ramp.data[0]"), std::string::npos);
  EXPECT_NE(text.find("header stamp (s)"), std::string::npos);
  EXPECT_EQ(missing, pliant::cli::kExitNotFound);
  EXPECT_NE(err.find("'plot_test/nobody.data[0]' names no field of a known topic"), std::string::npos) << err;
  EXPECT_NE(err.find("domain 136"), std::string::npos) << err;
  ::unlink(out.c_str());
  ::rmdir(dir.c_str());
}

}  // namespace
