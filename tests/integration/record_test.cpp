// `pliant record`, `pliant play`, `pliant bag` end to end: the tool and its publishers as
// processes on their own DDS domains (180-186; 98 the launch --record case), the files checked
// with the MCAP reader and the samples decoded with the generated types.

#include <fcntl.h>
#include <gtest/gtest.h>

#include "tests/support/child_process.hpp"
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "pliant/idl/common_traits.hpp"
#include "pliant/idl/system_traits.hpp"
#include "tools/pliant/bag/mcap_reader.hpp"
#include "tools/pliant/bag/mcap_writer.hpp"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using Steady = std::chrono::steady_clock;

fs::path scratch();

class SuiteEnvironment : public ::testing::Environment {
 public:
  void TearDown() override {
    if (std::system("fastdds shm clean > /dev/null 2>&1") != 0) std::fprintf(stderr, "note: 'fastdds shm clean' failed\n");
    // The recordings and logs stay for a look when something failed.
    if (::testing::UnitTest::GetInstance()->Passed()) fs::remove_all(scratch());
  }
};
const auto* const g_env = ::testing::AddGlobalTestEnvironment(new SuiteEnvironment);

fs::path scratch() {
  static const fs::path dir = [] {
    fs::path d = fs::temp_directory_path() / ("pliant_record_test_" + std::to_string(::getpid()));
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

/// A child process with stdout and stderr in the scratch directory (tests/support/child_process.hpp).
class Child : public pliant::testing::ChildProcess {
 public:
  Child(const std::string& name, std::vector<std::string> args) : ChildProcess(scratch(), name, std::move(args)) {}
};

std::string tool() { return PLIANT_TOOL_PATH; }
std::string publisher_bin() { return PLIANT_RECORD_TEST_PUBLISHER; }
std::string bin(const char* name) { return std::string(PLIANT_BIN_DIR) + "/" + name; }

int run_tool(const std::string& name, const std::vector<std::string>& args, std::string* out = nullptr,
             std::string* err = nullptr) {
  std::vector<std::string> a{tool()};
  a.insert(a.end(), args.begin(), args.end());
  Child c(name, a);
  const int rc = c.wait(30s);
  if (out) *out = c.out();
  if (err) *err = c.err();
  return rc;
}

std::unique_ptr<Child> recorder(const std::string& name, int domain, const std::vector<std::string>& extra) {
  std::vector<std::string> a{tool(), "record", "--domain", std::to_string(domain), "--quiet"};
  a.insert(a.end(), extra.begin(), extra.end());
  return std::make_unique<Child>(name, a);
}

std::unique_ptr<Child> publisher(const std::string& name, int domain, const std::vector<std::string>& extra) {
  std::vector<std::string> a{publisher_bin(), "--domain", std::to_string(domain)};
  a.insert(a.end(), extra.begin(), extra.end());
  return std::make_unique<Child>(name, a);
}

struct Recorded {
  std::map<std::string, std::vector<pliant::common::VectorStamped>> samples;
  std::map<std::string, std::vector<std::vector<std::uint8_t>>> payloads;
  std::map<std::string, std::vector<std::pair<std::uint64_t, std::uint64_t>>> times;  // log, publish
};

Recorded read_vectors(const std::string& path) {
  Recorded r;
  pliant::bag::McapReader reader(path);
  pliant::idl::TypeTraits<pliant::common::VectorStamped>::PubSubType codec;
  reader.read_messages([&](const pliant::bag::Channel& c, const pliant::bag::MessageView& m) {
    r.payloads[c.topic].emplace_back(m.data, m.data + m.size);
    r.times[c.topic].emplace_back(m.log_time, m.publish_time);
    const auto sc = reader.summary().schemas.find(c.schema_id);
    if (sc == reader.summary().schemas.end() || sc->second.name != "pliant::common::VectorStamped") return;
    eprosima::fastrtps::rtps::SerializedPayload_t p(static_cast<std::uint32_t>(m.size));
    std::copy(m.data, m.data + m.size, p.data);
    p.length = static_cast<std::uint32_t>(m.size);
    pliant::common::VectorStamped v;
    EXPECT_TRUE(codec.deserialize(&p, &v)) << c.topic;
    r.samples[c.topic].push_back(v);
  });
  return r;
}

std::string check_errors(const std::string& path) {
  pliant::bag::McapReader r(path);
  const auto rep = r.check();
  std::string out;
  for (const auto& e : rep.errors) out += e + "\n";
  return out;
}

std::map<std::string, std::string> record_metadata(const std::string& path) {
  pliant::bag::McapReader r(path);
  for (const auto& m : r.metadata()) {
    if (m.name == "pliant.record") return m.metadata;
  }
  return {};
}

TEST(Record, EverySampleOfEveryTopicAsItCameOffTheWire) {
  const int d = 180;
  const std::string file = (scratch() / "all.mcap").string();
  auto rec = recorder("rec_all", d, {"--all", "--exclude", "^pliant/", "-o", file, "--compression", "lz4"});
  auto pub = publisher("pub_all", d, {"--topics", "3", "--prefix", "rec/t", "--count", "300", "--rate", "300",
                                      "--size", "256", "--wait-readers", "10", "--linger", "0.5"});
  ASSERT_EQ(pub->wait(20s), 0) << pub->err();
  rec->signal(SIGINT);
  ASSERT_EQ(rec->wait(10s), 0) << rec->err() << rec->out();
  EXPECT_EQ(check_errors(file), "");
  const auto r = read_vectors(file);
  ASSERT_EQ(r.samples.size(), 3u);  // the pliant/ topics are excluded
  for (const auto& [topic, samples] : r.samples) {
    EXPECT_NE(pub->out().find("published " + topic + " 300 "), std::string::npos) << pub->out();
    ASSERT_EQ(samples.size(), 300u) << topic;
    for (std::size_t i = 0; i < samples.size(); ++i) {
      ASSERT_EQ(samples[i].header().seq(), i) << topic;
      ASSERT_EQ(samples[i].data()[0], static_cast<double>(i)) << topic;
    }
    // CDR as on the wire: the encapsulation header (CDR little endian) leads the payload.
    const auto& p = r.payloads.at(topic).front();
    ASSERT_GE(p.size(), 256u - 16);
    EXPECT_EQ(p[0], 0);
    EXPECT_EQ(p[1], 1);
    for (const auto& [log, pub_t] : r.times.at(topic)) {
      ASSERT_LE(pub_t, log + 2'000'000) << "publish time after log time";
      ASSERT_LT(log - pub_t, 1'000'000'000u) << "a sample took more than 1 s";
    }
  }
  pliant::bag::McapReader reader(file);
  for (const auto& [id, c] : reader.summary().channels) {
    EXPECT_EQ(c.message_encoding, "cdr");
    EXPECT_EQ(c.metadata.at("reliability"), "RELIABLE");
    EXPECT_EQ(c.metadata.at("durability"), "VOLATILE");
    EXPECT_EQ(reader.summary().schemas.at(c.schema_id).encoding, "omgidl");
  }
  const auto meta = record_metadata(file);
  EXPECT_EQ(meta.at("lost"), "0");
  EXPECT_EQ(meta.at("received.rec/t1"), "300");
  EXPECT_NE(rec->out().find("rec/t2"), std::string::npos);
}

TEST(Record, LatchedSampleOfAnEarlierWriterIsRecorded) {
  const int d = 181;
  const std::string file = (scratch() / "latched.mcap").string();
  auto pub = publisher("pub_latched", d, {"--topic", "rec/latched", "--count", "1", "--profile", "latched", "--linger", "30"});
  ASSERT_TRUE(pub->wait_for("ready", 10s));
  std::this_thread::sleep_for(500ms);  // published before the recorder exists
  auto rec = recorder("rec_latched", d, {"rec/latched", "-o", file, "--duration", "3"});
  ASSERT_EQ(rec->wait(15s), 0) << rec->err();
  const auto r = read_vectors(file);
  ASSERT_EQ(r.samples.count("rec/latched"), 1u);
  ASSERT_EQ(r.samples.at("rec/latched").size(), 1u);
  EXPECT_EQ(r.samples.at("rec/latched")[0].header().seq(), 0u);
  pliant::bag::McapReader reader(file);
  EXPECT_EQ(reader.summary().channels.at(0).metadata.at("durability"), "TRANSIENT_LOCAL");
}

TEST(Record, SigintGivesACompleteFileAndAKilledRecordersFileIsRepaired) {
  const int d = 182;
  const std::string clean = (scratch() / "sigint.mcap").string();
  const std::string killed = (scratch() / "killed.mcap").string();
  const std::string fixed = (scratch() / "fixed.mcap").string();
  auto pub = publisher("pub_sig", d, {"--topic", "rec/stream", "--count", "0", "--rate", "500", "--size", "512"});
  ASSERT_TRUE(pub->wait_for("ready", 10s));
  auto a = recorder("rec_sig", d, {"rec/stream", "-o", clean});
  auto b = recorder("rec_kill", d, {"rec/stream", "-o", killed});
  std::this_thread::sleep_for(3s);
  const auto t0 = Steady::now();
  a->signal(SIGINT);
  b->signal(SIGKILL);
  EXPECT_EQ(a->wait(10s), 0) << a->err();
  EXPECT_LT(Steady::now() - t0, 5s);
  EXPECT_EQ(b->wait(5s), 128 + SIGKILL);
  EXPECT_EQ(check_errors(clean), "");
  EXPECT_GT(read_vectors(clean).samples.at("rec/stream").size(), 500u);

  EXPECT_THROW(pliant::bag::McapReader{killed}, pliant::bag::McapError);
  std::string out, err;
  EXPECT_EQ(run_tool("check_killed", {"bag", "check", killed}, &out, &err), 65);
  EXPECT_NE(err.find(": Footer: no Footer and closing magic"), std::string::npos) << err;
  EXPECT_EQ(run_tool("recover", {"bag", "check", "--recover", killed, "-o", fixed}, &out, &err), 0) << err;
  EXPECT_EQ(check_errors(fixed), "");
  // Chunks reach the file at least once a second: a 3 s recording kept most of its samples.
  const auto n = read_vectors(fixed).samples.at("rec/stream").size();
  EXPECT_GT(n, 400u) << out;
  EXPECT_EQ(run_tool("check_fixed", {"bag", "check", fixed}, &out), 0) << out;
}

TEST(Record, SplitFilesAreEachCompleteAndAddUp) {
  const int d = 183;
  const std::string base = (scratch() / "split.mcap").string();
  auto rec = recorder("rec_split", d, {"rec/s", "-o", base, "--split-duration", "0.5", "--compression", "none"});
  auto pub = publisher("pub_split", d, {"--topic", "rec/s", "--count", "600", "--rate", "300", "--wait-readers", "10", "--linger", "0.3"});
  ASSERT_EQ(pub->wait(20s), 0) << pub->err();
  rec->signal(SIGINT);
  ASSERT_EQ(rec->wait(10s), 0) << rec->err();
  std::size_t total = 0, files = 0;
  std::uint64_t expect_seq = 0;
  for (int k = 0; fs::exists(scratch() / ("split_" + std::to_string(k) + ".mcap")); ++k) {
    const std::string f = (scratch() / ("split_" + std::to_string(k) + ".mcap")).string();
    EXPECT_EQ(check_errors(f), "") << f;
    const auto r = read_vectors(f);
    if (r.samples.count("rec/s") == 0) continue;
    const auto& s = r.samples.at("rec/s");
    EXPECT_LT(r.times.at("rec/s").back().first - r.times.at("rec/s").front().first, 500'000'000u) << f;
    for (const auto& v : s) EXPECT_EQ(v.header().seq(), expect_seq++);
    total += s.size();
    ++files;
  }
  EXPECT_EQ(total, 600u);
  EXPECT_GE(files, 3u);  // 2 s of samples, 0.5 s per file
}

TEST(Record, LaunchRecordsAWallClockDeploymentFromItsFirstSample) {
  // A wall-clock deployment starts writing as soon as its components are active: with
  // --record the launcher activates them only once the recorder matched every output, so the
  // file starts at each writer's first sample: the talker read by the listener, and "lonely",
  // whose only reader is the recorder (without the gate it is active right after configure).
  const int d = 98;
  const fs::path dir = scratch() / "launch_wall";
  fs::create_directories(dir);
  const std::string xml = (dir / "wall.xml").string();
  std::ofstream(xml) << "<deployment name=\"rec_wall_" << ::getpid() << "\" domain=\"" << d << "\">\n"
                     << R"(  <component name="talker" type="test_talker"><param name="rate" value="200"/></component>
  <component name="lonely" type="test_talker">
    <param name="rate" value="200"/>
    <port name="out" topic="rec/lonely"/>
  </component>
  <component name="listener" type="test_listener"><param name="expect" value="100"/></component>
</deployment>
)";
  const std::string file = (dir / "wall.mcap").string();
  const auto t0 = Steady::now();
  std::string out, err;
  ASSERT_EQ(run_tool("launch_wall", {"launch", xml, "--record", file, "--duration", "20"}, &out, &err), 0) << out << err;
  std::printf("launch --record of the wall-clock deployment: %.2f s\n",
              std::chrono::duration<double>(Steady::now() - t0).count());
  EXPECT_EQ(err.find("still miss"), std::string::npos) << err;  // every output matched the recorder in time
  EXPECT_EQ(check_errors(file), "");
  const auto r = read_vectors(file);
  for (const std::string topic : {"chatter", "rec/lonely"}) {
    ASSERT_EQ(r.samples.count(topic), 1u) << topic << "\n" << out << err;
    const auto& s = r.samples.at(topic);
    ASSERT_GE(s.size(), 50u) << topic;
    for (std::size_t i = 0; i < s.size(); ++i) {
      ASSERT_EQ(s[i].header().seq(), i) << topic << ": the recording must start at the writer's first sample";
      ASSERT_EQ(s[i].data()[0], static_cast<double>(i)) << topic;
    }
  }
  EXPECT_GE(r.samples.at("chatter").size(), 100u);  // up to the listener's 100th sample at least
  // The task result is in the file too (latched, written before the launcher stops the recorder).
  ASSERT_EQ(r.payloads.count("pliant/task_result"), 1u) << out;
  const auto& res = r.payloads.at("pliant/task_result").back();
  pliant::idl::TypeTraits<pliant::system::TaskResult>::PubSubType codec;
  eprosima::fastrtps::rtps::SerializedPayload_t p(static_cast<std::uint32_t>(res.size()));
  std::copy(res.begin(), res.end(), p.data);
  p.length = static_cast<std::uint32_t>(res.size());
  pliant::system::TaskResult result;
  ASSERT_TRUE(codec.deserialize(&p, &result));
  EXPECT_TRUE(result.success());
}

TEST(Play, ReplaysIntoAComponentWithTheRecordedTimingAndBytes) {
  const int d = 184, replay = 185;
  const std::string file = (scratch() / "chatter.mcap").string();
  const std::string again = (scratch() / "chatter_again.mcap").string();
  {
    auto rec = recorder("rec_chat", d, {"chatter", "-o", file});
    auto pub = publisher("pub_chat", d, {"--topic", "chatter", "--count", "200", "--rate", "100", "--size", "56", "--wait-readers", "10", "--linger", "0.3"});
    ASSERT_EQ(pub->wait(20s), 0) << pub->err();
    rec->signal(SIGINT);
    ASSERT_EQ(rec->wait(10s), 0) << rec->err();
  }
  // The component under test: test_listener succeeds once it counted 200 samples without gap.
  Child listener("listener", {bin("test_listener"), "--name", "replayed", "--domain", std::to_string(replay),
                              "--autostart", "--param", "expect=200", "--param", "timeout=25"});
  auto rec2 = recorder("rec_again", replay, {"chatter", "-o", again});
  std::this_thread::sleep_for(1s);
  std::string out, err;
  ASSERT_EQ(run_tool("play", {"play", file, "--domain", std::to_string(replay), "--wait", "2", "--quiet"}, &out, &err), 0) << err;
  EXPECT_NE(out.find("published 200 messages on 1 topics"), std::string::npos) << out;
  ASSERT_EQ(run_tool("echo_result", {"topic", "echo", "pliant/task_result", "--domain", std::to_string(replay), "--count",
                                     "1", "--timeout", "10"}, &out, &err), 0) << err;
  const auto result = nlohmann::json::parse(out.substr(0, out.find('\n')));
  EXPECT_EQ(result["success"], true) << out;
  for (const auto& f : result["figures"]) {
    if (f["name"] == "received") {
      EXPECT_EQ(f["value"], 200.0);
    }
    if (f["name"] == "gaps") {
      EXPECT_EQ(f["value"], 0.0);
    }
  }
  rec2->signal(SIGINT);
  ASSERT_EQ(rec2->wait(10s), 0) << rec2->err();
  const auto a = read_vectors(file), b = read_vectors(again);
  ASSERT_EQ(b.payloads.at("chatter").size(), 200u);
  EXPECT_EQ(a.payloads.at("chatter"), b.payloads.at("chatter"));  // byte for byte
  const double span_a = (a.times.at("chatter").back().first - a.times.at("chatter").front().first) * 1e-9;
  const double span_b = (b.times.at("chatter").back().first - b.times.at("chatter").front().first) * 1e-9;
  EXPECT_NEAR(span_b, span_a, 0.1 * span_a) << "recorded timing not kept";
}

TEST(Play, ClockServesTheRecordedSimTime) {
  const int d = 186;
  // A recording of a free-mode master: sim 10 s at wall 1000 s, rtf 4; log times on the same wall clock.
  const std::string file = (scratch() / "clock.mcap").string();
  {
    pliant::bag::McapWriter w(file);
    const auto ch = w.add_channel(0, "pliant/clock", "cdr", {{"dds_type", "pliant::system::Clock"}});
    pliant::idl::TypeTraits<pliant::system::Clock>::PubSubType codec;
    for (int k = 0; k <= 40; ++k) {
      pliant::system::Clock c;
      const std::int64_t wall = 1'000'000'000'000 + k * 100'000'000LL;
      c.ns(10'000'000'000 + 4 * k * 100'000'000LL);
      c.real_time_factor(4);
      c.mode(pliant::system::ClockMode::CLOCK_FREE);
      c.wall_ns(wall);
      eprosima::fastrtps::rtps::SerializedPayload_t p(codec.getSerializedSizeProvider(&c)());
      ASSERT_TRUE(codec.serialize(&c, &p));
      w.write(ch, static_cast<std::uint32_t>(k), static_cast<std::uint64_t>(wall), static_cast<std::uint64_t>(wall), p.data, p.length);
    }
  }
  Child echo("clock_echo", {tool(), "topic", "echo", "pliant/clock", "--domain", std::to_string(d), "--count", "6",
                            "--timeout", "15", "--wait", "10"});
  // A sim-time component follows the file's clock: its stamps are the recorded sim time.
  Child talker("clock_talker", {bin("test_talker"), "--name", "follower", "--domain", std::to_string(d), "--clock", "sim",
                                "--autostart", "--param", "rate=50"});
  Child stamps("clock_stamps", {tool(), "topic", "echo", "chatter", "--domain", std::to_string(d), "--count", "20",
                                "--timeout", "15", "--wait", "10"});
  // The recording lasts 4 s: the follower must be up before it starts, or its first samples
  // come after the recording's end (a busy host takes seconds to start a process).
  ASSERT_TRUE(talker.wait_for_log("active", 20s)) << talker.err();
  Child play("clock_play", {tool(), "play", file, "--clock", "--domain", std::to_string(d), "--wait", "1", "--quiet"});
  ASSERT_EQ(echo.wait(20s), 0) << echo.err();
  EXPECT_EQ(play.wait(20s), 0) << play.err();
  std::istringstream lines(echo.out());
  int n = 0;
  std::int64_t last = 0;
  for (std::string line; std::getline(lines, line);) {
    const auto j = nlohmann::json::parse(line);
    EXPECT_EQ(j["mode"], "CLOCK_FREE");
    const std::int64_t ns = j["ns"];
    // 4 s of sim per second of recording, from 10 s: within [10, 26] s, advancing.
    EXPECT_GE(ns, 10'000'000'000);
    EXPECT_LE(ns, 26'000'000'000);
    EXPECT_GE(ns, last);
    EXPECT_NEAR(j["real_time_factor"].get<double>(), 4.0, 0.05);
    last = ns;
    ++n;
  }
  EXPECT_EQ(n, 6);
  EXPECT_GT(last, 10'400'000'000);  // 6 references at 5 Hz: over 1 s of the recording played
  ASSERT_EQ(stamps.wait(20s), 0) << stamps.err();
  std::istringstream samples(stamps.out());
  int m = 0;
  std::int64_t prev = 0;
  for (std::string line; std::getline(samples, line);) {
    const std::int64_t stamp = nlohmann::json::parse(line)["header"]["stamp_ns"];
    EXPECT_GE(stamp, 10'000'000'000) << line;
    EXPECT_LE(stamp, 26'000'000'000) << line;
    EXPECT_GT(stamp, prev);
    prev = stamp;
    ++m;
  }
  EXPECT_EQ(m, 20);
}

TEST(Play, ForeignAndTruncatedFilesAreRefusedNamingOffsetAndRecord) {
  const std::string text = (scratch() / "notes.mcap").string();
  std::ofstream(text) << "just some text, no MCAP\n";
  std::string out, err;
  EXPECT_EQ(run_tool("play_foreign", {"play", text, "--domain", "186"}, &out, &err), 65);
  EXPECT_NE(err.find("offset 0: magic: not an MCAP file"), std::string::npos) << err;
  EXPECT_EQ(run_tool("info_foreign", {"bag", "info", text}, &out, &err), 65);
  EXPECT_NE(err.find("offset 0: magic"), std::string::npos) << err;
  // A good file cut in its summary.
  const std::string cut = (scratch() / "cut.mcap").string();
  {
    pliant::bag::McapWriter w(cut);
    const auto ch = w.add_channel(0, "x", "cdr");
    const std::uint8_t b[8] = {0, 1, 0, 0, 1, 2, 3, 4};
    for (int i = 0; i < 10; ++i) w.write(ch, i, i, i, b, sizeof b);
  }
  fs::resize_file(cut, fs::file_size(cut) - 20);
  EXPECT_EQ(run_tool("play_cut", {"play", cut, "--domain", "186"}, &out, &err), 65);
  EXPECT_NE(err.find(": Footer: no Footer and closing magic"), std::string::npos) << err;
  EXPECT_NE(err.find("--recover"), std::string::npos) << err;
}

}  // namespace
