// `pliant stop | lifecycle | param | topic pub` end to end: real deployments started with
// `pliant launch`, the control commands run as processes, and a probe participant in this test
// that reads the components' status and output to see what the commands did.
//
// Every wait is on a sample (a state in pliant/status, a count of output samples, the
// component's own send stamps), never on a sleep: "no output while inactive" is judged over
// four heartbeats of the component, i.e. over time that passed in the component itself.

#include <algorithm>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <nlohmann/json.hpp>

#include "pliant/idl/system_traits.hpp"
#include "pliant/runtime/dds.hpp"
#include "pliant/runtime/system_topics.hpp"
#include "tools/pliant/launch/deployment_process.hpp"

namespace {

namespace fs = std::filesystem;
namespace dds = eprosima::fastdds::dds;
using pliant::system::ComponentStatus;
using pliant::system::LifecycleState;
using Clock = std::chrono::steady_clock;

// Domains 160..169: this suite's own range (no other suite draws from it). One per test, so
// that ctest may run the cases in parallel; 169 stays empty (pliant_completion_test uses it too).
int domain(int index) {
  int base = 160;
  if (const char* env = std::getenv("PLIANT_CONTROL_TEST_DOMAIN_BASE")) base = std::atoi(env);
  return base + index;
}

class SuiteEnvironment : public ::testing::Environment {
 public:
  void TearDown() override { pliant::launch::clean_shared_memory(); }
};
const auto* const g_env = ::testing::AddGlobalTestEnvironment(new SuiteEnvironment);

struct ToolRun {
  int code = -1;
  std::string out;  ///< stdout and stderr, merged in order
  bool has(const std::string& text) const { return out.find(text) != std::string::npos; }
  /// Lines starting with `prefix`, in order.
  std::vector<std::string> lines_starting(const std::string& prefix) const {
    std::vector<std::string> v;
    std::size_t start = 0;
    while (start < out.size()) {
      auto nl = out.find('\n', start);
      if (nl == std::string::npos) nl = out.size();
      const std::string line = out.substr(start, nl - start);
      if (line.rfind(prefix, 0) == 0) v.push_back(line);
      start = nl + 1;
    }
    return v;
  }
};

/// A DDS participant of the test on a deployment's domain: the newest status of every
/// instance, and every sample of one VectorStamped topic, kept by listeners.
class Probe : public dds::DataReaderListener {
 public:
  Probe(int domain, const std::string& topic) {
    pliant::runtime::DdsOptions o;
    o.domain = domain;
    o.participant_name = "control_test probe";
    dds_ = std::make_unique<pliant::runtime::DdsContext>(o);
    status_reader_ = dds_->create_reader(dds_->topic<ComponentStatus>(pliant::runtime::topics::kStatus), "latched",
                                         this, dds::StatusMask::data_available());
    data_reader_ = dds_->create_reader(dds_->topic<pliant::common::VectorStamped>(topic), "reliable", this,
                                       dds::StatusMask::data_available());
  }
  ~Probe() override {
    dds_->delete_reader(status_reader_);
    dds_->delete_reader(data_reader_);
  }

  void on_data_available(dds::DataReader* reader) override {
    dds::SampleInfo info;
    std::lock_guard<std::mutex> lock(mutex_);
    if (reader == status_reader_) {
      ComponentStatus s;
      while (reader->take_next_sample(&s, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        status_[s.name()] = s;
        if (s.state() == LifecycleState::FINALIZED) finalized_[s.name()] = true;
      }
    } else {
      pliant::common::VectorStamped v;
      while (reader->take_next_sample(&v, &info) == ReturnCode_t::RETCODE_OK) {
        if (info.valid_data) samples_.push_back(v);
      }
    }
    changed_.notify_all();
  }

  /// Waits until pred() (called under the lock) holds; false at the timeout.
  bool wait(const std::function<bool()>& pred, double timeout_s) {
    std::unique_lock<std::mutex> lock(mutex_);
    return changed_.wait_for(lock, std::chrono::duration<double>(timeout_s), pred);
  }
  bool wait_state(const std::string& name, LifecycleState state, double timeout_s = 30) {
    return wait([&] { return status_.count(name) && status_[name].state() == state; }, timeout_s);
  }
  /// The instance's newest status (under the lock; call from pred or with no listener racing).
  std::optional<ComponentStatus> status(const std::string& name) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = status_.find(name);
    return it == status_.end() ? std::nullopt : std::optional<ComponentStatus>(it->second);
  }
  bool saw_finalized(const std::string& name) {
    std::lock_guard<std::mutex> lock(mutex_);
    return finalized_.count(name) != 0;
  }
  std::size_t sample_count() {
    std::lock_guard<std::mutex> lock(mutex_);
    return samples_.size();
  }
  std::vector<pliant::common::VectorStamped> samples() {
    std::lock_guard<std::mutex> lock(mutex_);
    return samples_;
  }
  /// Waits until `n` more samples than `from` arrived.
  bool wait_samples(std::size_t from, std::size_t n, double timeout_s) {
    return wait([&] { return samples_.size() >= from + n; }, timeout_s);
  }
  /// Waits until the instance's heartbeat counter passed `beats` beyond its current value:
  /// that much time (beats x 0.5 s) has passed in the component.
  bool wait_heartbeats(const std::string& name, std::uint64_t beats, double timeout_s) {
    std::uint64_t start = 0;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      start = status_.count(name) ? status_[name].heartbeat() : 0;
    }
    return wait([&] { return status_.count(name) && status_[name].heartbeat() >= start + beats; }, timeout_s);
  }

 private:
  std::unique_ptr<pliant::runtime::DdsContext> dds_;
  dds::DataReader* status_reader_ = nullptr;
  dds::DataReader* data_reader_ = nullptr;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::map<std::string, ComponentStatus> status_;
  std::map<std::string, bool> finalized_;
  std::vector<pliant::common::VectorStamped> samples_;
};

class ControlTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(fs::exists(PLIANT_TOOL_PATH)) << PLIANT_TOOL_PATH << " is not built";
    char tmpl[] = "/tmp/pliant_control_test_XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override {
    launches_.clear();  // still running: stopped (SIGINT ladder) before the files go
    std::error_code ec;
    if (!HasFailure()) fs::remove_all(dir_, ec);
  }

  /// A deployment file with `body`; its name is the stem plus the pid (two runs of this suite
  /// on one machine address only their own deployments). Sets *name.
  std::string write_deployment(const std::string& stem, int dom, const std::string& body, std::string* name) {
    *name = stem + "_" + std::to_string(::getpid());
    const fs::path p = dir_ / (stem + ".xml");
    std::ofstream(p) << "<deployment name=\"" << *name << "\" domain=\"" << dom << "\">\n" << body << "</deployment>\n";
    return p.string();
  }

  pliant::launch::DeploymentProcess& launch(const std::string& file) {
    const std::string log = (dir_ / (fs::path(file).stem().string() + ".launch.log")).string();
    launches_.push_back(std::make_unique<pliant::launch::DeploymentProcess>(
        std::vector<std::string>{PLIANT_TOOL_PATH, "launch", file, "--duration", "120"}, log));
    return *launches_.back();
  }

  /// Runs `pliant args...` to its end (SIGINT after timeout_s) and returns its output.
  ToolRun tool(const std::vector<std::string>& args, double timeout_s = 30) {
    std::vector<std::string> argv{PLIANT_TOOL_PATH};
    argv.insert(argv.end(), args.begin(), args.end());
    return tool_raw(argv, timeout_s);
  }
  std::unique_ptr<pliant::launch::DeploymentProcess> start_tool(const std::vector<std::string>& args,
                                                                 const std::string& tag) {
    std::vector<std::string> argv{PLIANT_TOOL_PATH};
    argv.insert(argv.end(), args.begin(), args.end());
    return std::make_unique<pliant::launch::DeploymentProcess>(argv, (dir_ / (tag + ".log")).string());
  }

  /// What tools/completion/pliant.bash offers for a command line whose last word is the
  /// cursor's (one item per line).
  ToolRun complete(const std::vector<std::string>& words) {
    std::string array;
    for (const auto& w : words) array += " '" + w + "'";
    const fs::path script = dir_ / ("complete" + std::to_string(++tool_runs_) + ".sh");
    // Discovery on a loaded machine (ctest -j) can take longer than the interactive 1 s.
    std::ofstream(script) << "export PLIANT_COMPLETION_WAIT=3\nsource '" << PLIANT_COMPLETION_SCRIPT << "'\n"
                          << "COMP_WORDS=(" << array << ")\nCOMP_CWORD=" << words.size() - 1 << "\n"
                          << "_pliant\nprintf '%s\\n' \"${COMPREPLY[@]}\" | sed '/^$/d'\n";
    return tool_raw({"/bin/bash", script.string()});
  }
  ToolRun tool_raw(const std::vector<std::string>& argv, double timeout_s = 30) {
    pliant::launch::DeploymentProcess p(argv, (dir_ / ("tool" + std::to_string(++tool_runs_) + ".log")).string());
    ToolRun r;
    r.code = p.wait(timeout_s, 5.0);
    r.out = p.log();
    return r;
  }

  fs::path dir_;
  std::vector<std::unique_ptr<pliant::launch::DeploymentProcess>> launches_;
  int tool_runs_ = 0;
};

/// Polls the launcher's log (every 50 ms, up to 10 s) for a line a component printed.
bool wait_log(const pliant::launch::DeploymentProcess& p, const std::string& text) {
  const auto end = Clock::now() + std::chrono::seconds(10);
  while (Clock::now() < end) {
    if (p.log().find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

std::string failed_log(const pliant::launch::DeploymentProcess& p) {
  const std::string log = p.log();
  return "\n---- " + p.log_path() + " ----\n" + (log.size() > 4000 ? log.substr(log.size() - 4000) : log);
}

// A task that never ends by itself: the listener expects more than the talker ever sends.
constexpr const char* kEndless = R"(
  <component name="talker" type="test_talker"><param name="rate" value="20"/></component>
  <component name="listener" type="test_listener">
    <param name="expect" value="1000000000"/><param name="timeout" value="100000"/>
  </component>
)";

TEST_F(ControlTest, StopShutsTheNamedDeploymentDownAndLeavesTheOtherRunning) {
  const int dom = domain(0);
  Probe probe(dom, "chatter");
  std::string a, b;
  auto& la = launch(write_deployment("stop_a", dom, kEndless, &a));
  // A second deployment on the same domain, under other instance names.
  auto& lb = launch(write_deployment("stop_b", dom, R"(
  <component name="other" type="test_talker"><param name="rate" value="5"/><port name="out" topic="other_chatter"/></component>
)", &b));
  ASSERT_TRUE(probe.wait_state("talker", LifecycleState::ACTIVE)) << failed_log(la);
  ASSERT_TRUE(probe.wait_state("listener", LifecycleState::ACTIVE)) << failed_log(la);
  ASSERT_TRUE(probe.wait_state("other", LifecycleState::ACTIVE)) << failed_log(lb);

  // --hold / --release: every component of `a` gets the stop without shutting down (the
  // runtime logs the change; no status field carries the hold), and stays active.
  ToolRun h = tool({"stop", "--hold", a, "--domain", std::to_string(dom)});
  EXPECT_EQ(h.code, 0) << h.out;
  EXPECT_TRUE(h.has("held talker (" + a + ")")) << h.out;
  EXPECT_TRUE(h.has("held listener (" + a + ")")) << h.out;
  EXPECT_TRUE(wait_log(la, "WARN  stop engaged by pliant stop")) << failed_log(la);
  h = tool({"stop", "--release", a, "--domain", std::to_string(dom)});
  EXPECT_EQ(h.code, 0) << h.out;
  EXPECT_TRUE(wait_log(la, "WARN  stop released by pliant stop")) << failed_log(la);
  EXPECT_EQ(lb.log().find("stop engaged"), std::string::npos) << "the hold of " << a << " reached " << b;
  EXPECT_TRUE(probe.wait_heartbeats("talker", 1, 10));
  EXPECT_EQ(probe.status("talker")->state(), LifecycleState::ACTIVE);

  const ToolRun r = tool({"stop", a, "--domain", std::to_string(dom), "--reason", "control test"});
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(r.lines_starting("stopped ").size(), 2u) << r.out;
  EXPECT_TRUE(r.has("stopped talker (" + a)) << r.out;
  EXPECT_TRUE(r.has("stopped listener (" + a)) << r.out;
  // The launcher ends the run with its documented code for a shutdown stop (pliant launch --help).
  EXPECT_EQ(la.wait(30), 4) << failed_log(la);
  EXPECT_NE(la.log().find("stopped by pliant stop"), std::string::npos) << failed_log(la);
  EXPECT_NE(la.log().find("control test"), std::string::npos) << failed_log(la);
  EXPECT_TRUE(probe.saw_finalized("talker"));
  EXPECT_TRUE(probe.saw_finalized("listener"));

  // The other deployment did not take the stop: still running, still active.
  EXPECT_FALSE(lb.poll().has_value()) << failed_log(lb);
  EXPECT_TRUE(probe.wait_heartbeats("other", 2, 10));
  EXPECT_EQ(probe.status("other")->state(), LifecycleState::ACTIVE);
  const ToolRun rb = tool({"stop", b, "--domain", std::to_string(dom)});
  EXPECT_EQ(rb.code, 0) << rb.out;
  EXPECT_EQ(lb.wait(30), 4) << failed_log(lb);
}

TEST_F(ControlTest, StopWithNothingRunningSaysSoAndExits1) {
  const ToolRun r = tool({"stop", "nosuch", "--domain", std::to_string(domain(1)), "--wait", "0.5"});
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_TRUE(r.has("no running component of deployment 'nosuch' on domain " + std::to_string(domain(1)))) << r.out;
}

TEST_F(ControlTest, LifecycleDeactivateSilencesTheOutputAndActivateResumesIt) {
  const int dom = domain(2);
  const std::string d = std::to_string(dom);
  Probe probe(dom, "chatter");
  std::string name;
  auto& l = launch(write_deployment("lifecycle", dom, R"(
  <component name="talker" type="test_talker"><param name="rate" value="50"/></component>
)", &name));
  ASSERT_TRUE(probe.wait_state("talker", LifecycleState::ACTIVE)) << failed_log(l);
  ASSERT_TRUE(probe.wait_samples(0, 10, 20)) << failed_log(l);

  ToolRun r = tool({"lifecycle", "talker", "deactivate", "--domain", d});
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(r.has("talker: inactive")) << r.out;
  ASSERT_TRUE(probe.wait_state("talker", LifecycleState::INACTIVE, 5));
  // One sample may still be in flight when the state is published.
  ASSERT_TRUE(probe.wait_heartbeats("talker", 1, 10));
  const std::size_t silent_from = probe.sample_count();
  // Two seconds in the talker: 100 samples at 50 Hz if it were still publishing.
  ASSERT_TRUE(probe.wait_heartbeats("talker", 4, 10));
  EXPECT_EQ(probe.sample_count(), silent_from) << "the talker published while inactive";
  r = tool({"lifecycle", "talker", "get", "--domain", d});
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(r.has("inactive\n")) << r.out;
  // Transitions the current state does not allow are refused, naming the state.
  r = tool({"lifecycle", "talker", "deactivate", "--domain", d});
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(r.has("talker: already inactive")) << r.out;

  // Bash completion offers the live names (tools/completion/pliant.bash).
  r = complete({PLIANT_TOOL_PATH, "lifecycle", "--domain", d, "ta"});
  EXPECT_EQ(r.out, "talker\n") << r.out;
  r = complete({PLIANT_TOOL_PATH, "topic", "echo", "--domain", d, "ch"});
  EXPECT_EQ(r.out, "chatter\n") << r.out;
  r = complete({PLIANT_TOOL_PATH, "stop", "--domain", d, ""});
  EXPECT_EQ(r.out, name + "\n") << r.out;

  r = tool({"lifecycle", "talker", "activate", "--domain", d});
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(r.has("talker: active")) << r.out;
  EXPECT_TRUE(probe.wait_samples(probe.sample_count(), 10, 10)) << "no output after activate";
  r = tool({"lifecycle", "talker", "configure", "--domain", d});
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_TRUE(r.has("cannot configure 'talker': it is active")) << r.out;
  r = tool({"lifecycle", "nobody", "get", "--domain", d, "--wait", "0.5"});
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_TRUE(r.has("no component 'nobody'")) << r.out;
  EXPECT_TRUE(r.has("talker")) << r.out;  // the components that are there

  // shutdown: the component finalises and its process exits.
  r = tool({"lifecycle", "talker", "shutdown", "--domain", d});
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(r.has("talker: finalized")) << r.out;
  EXPECT_TRUE(probe.saw_finalized("talker"));
}

TEST_F(ControlTest, ParamSetChangesADynamicRateAndRefusesAStaticOne) {
  const int dom = domain(3);
  const std::string d = std::to_string(dom);
  Probe probe(dom, "chatter");
  std::string name;
  auto& l = launch(write_deployment("param", dom, R"(
  <component name="pacer" type="control_test_pacer"><param name="rate" value="50"/></component>
)", &name));
  ASSERT_TRUE(probe.wait_state("pacer", LifecycleState::ACTIVE)) << failed_log(l);

  ToolRun r = tool({"param", "list", "pacer", "--domain", d});
  ASSERT_EQ(r.code, 0) << r.out;
  const auto rate_row = r.lines_starting("rate ");
  ASSERT_EQ(rate_row.size(), 1u) << r.out;
  EXPECT_NE(rate_row[0].find("'50'"), std::string::npos) << rate_row[0];
  EXPECT_NE(rate_row[0].find("[0.5, 1000]"), std::string::npos) << rate_row[0];
  EXPECT_NE(rate_row[0].find("yes"), std::string::npos) << rate_row[0];
  ASSERT_EQ(r.lines_starting("label ").size(), 1u) << r.out;
  EXPECT_NE(r.lines_starting("label ")[0].find(" no"), std::string::npos) << r.out;
  r = tool({"param", "list", "pacer", "--domain", d, "--json"});
  ASSERT_EQ(r.code, 0) << r.out;
  const auto listed = nlohmann::json::parse(r.out.substr(r.out.find('[')));
  ASSERT_EQ(listed.size(), 2u);
  EXPECT_EQ(listed[0]["name"], "rate");
  EXPECT_EQ(listed[0]["dynamic"], true);

  r = tool({"param", "set", "pacer", "rate", "5", "--domain", d});
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(r.out, "5\n");
  // The behaviour changed: the pacer's own send stamps are 0.2 s apart from now on. The median
  // of the intervals, not the span: a send that the scheduler delays (seen: ~70 ms at load 19)
  // lengthens one interval and shortens the next, and moved a 3-interval mean to 0.2225 s.
  const std::size_t after_set = probe.sample_count();
  ASSERT_TRUE(probe.wait_samples(after_set, 7, 20));
  const auto samples = probe.samples();
  std::vector<double> intervals;
  for (std::size_t i = after_set + 3; i < samples.size(); ++i) {
    const auto& a = samples[i - 1].data();
    const auto& b = samples[i].data();
    if (b[0] > a[0]) intervals.push_back((b[1] - a[1]) / (b[0] - a[0]));
  }
  ASSERT_GE(intervals.size(), 3u);
  std::nth_element(intervals.begin(), intervals.begin() + intervals.size() / 2, intervals.end());
  const double period = intervals[intervals.size() / 2];
  EXPECT_NEAR(period, 0.2, 0.02) << "median period after 'param set rate 5'";
  r = tool({"param", "get", "pacer", "rate", "--domain", d});
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(r.out, "5\n");

  r = tool({"param", "set", "pacer", "label", "x", "--domain", d});
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_TRUE(r.has("parameter 'label' is not dynamic")) << r.out;
  r = tool({"param", "set", "pacer", "rate", "5000", "--domain", d});
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_TRUE(r.has("rate")) << r.out;
  r = tool({"param", "get", "pacer", "rate", "--domain", d});
  EXPECT_EQ(r.out, "5\n") << "a refused value must leave the parameter as it was";
  r = tool({"param", "get", "pacer", "nosuch", "--domain", d});
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_TRUE(r.has("has no parameter 'nosuch'")) << r.out;
  r = tool({"param", "get", "nobody", "rate", "--domain", d, "--wait", "0.5"});
  EXPECT_EQ(r.code, 1) << r.out;
}

TEST_F(ControlTest, TopicPubReachesAComponentAndEchoPrintsWhatWasSent) {
  const int dom = domain(4);
  const std::string d = std::to_string(dom);
  std::string name;
  Probe probe(dom, "unused");
  auto& l = launch(write_deployment("pub", dom, R"(
  <component name="listener" type="test_listener">
    <param name="expect" value="3"/><port name="in" external="true"/>
  </component>
)", &name));
  ASSERT_TRUE(probe.wait_state("listener", LifecycleState::ACTIVE)) << failed_log(l);

  // The type comes from the graph (the listener's reader); three samples end its task.
  const std::string sample = R"({"header":{"frame_id":"pub","seq":7},"data":[41,0.5]})";
  ToolRun r = tool({"topic", "pub", "chatter", sample, "--count", "3", "--rate", "20", "--domain", d});
  ASSERT_EQ(r.code, 0) << r.out;
  ASSERT_EQ(r.lines_starting("publishing #").size(), 3u) << r.out;
  const std::string sent = r.lines_starting("publishing #1: ")[0].substr(std::string("publishing #1: ").size());
  EXPECT_EQ(nlohmann::json::parse(sent),
            nlohmann::json::parse(R"({"header":{"stamp_ns":0,"frame_id":"pub","seq":7},"data":[41.0,0.5]})"));
  EXPECT_EQ(l.wait(30), 0) << failed_log(l);
  const auto result = l.result();
  ASSERT_TRUE(result.found) << failed_log(l);
  EXPECT_TRUE(result.success);

  // What pub sends, echo prints: the same JSON line.
  auto echo = start_tool({"topic", "echo", "chatter", "--count", "1", "--wait", "20", "--domain", d}, "echo");
  auto pub = start_tool({"topic", "pub", "chatter", sample, "--rate", "10", "--type",
                         "pliant::common::VectorStamped", "--domain", d},
                        "pub_stream");
  EXPECT_EQ(echo->wait(30), 0) << echo->log();
  EXPECT_EQ(pub->stop(5), 0) << pub->log();
  std::string echoed;
  for (const auto& line : ToolRun{0, echo->log()}.lines_starting("{")) echoed = line;
  EXPECT_EQ(echoed, sent) << echo->log();

  // A sample that does not fit the type: exit 65, the member path named.
  r = tool({"topic", "pub", "chatter", R"({"data":[1,"x"]})", "--type", "pliant::common::VectorStamped", "--domain",
            d, "--wait", "0.2"});
  EXPECT_EQ(r.code, 65) << r.out;
  EXPECT_TRUE(r.has("data[1]: expected a number")) << r.out;
  r = tool({"topic", "pub", "chatter", R"({"dat":[]})", "--type", "pliant::common::VectorStamped", "--domain", d,
            "--wait", "0.2"});
  EXPECT_EQ(r.code, 65) << r.out;
  EXPECT_TRUE(r.has("dat: pliant::common::VectorStamped has no member 'dat' (members: header, data)")) << r.out;
}

TEST_F(ControlTest, UsageErrorsExit64InEveryCommand) {
  for (const auto& bad : std::vector<std::vector<std::string>>{{},
                                                               {"frobnicate"},
                                                               {"stop", "a", "b"},
                                                               {"stop", "--hold", "--release"},
                                                               {"stop", "--timeout", "x"},
                                                               {"lifecycle", "talker"},
                                                               {"lifecycle", "talker", "explode"},
                                                               {"param"},
                                                               {"param", "set", "pacer", "rate"},
                                                               {"param", "fetch", "pacer"},
                                                               {"topic", "pub", "chatter"},
                                                               {"topic", "pub", "x", "{}", "--type",
                                                                "pliant::common::VectorStamped", "--qos", "nosuch",
                                                                "--wait", "0.2", "--domain", std::to_string(domain(9))},
                                                               {"ps", "--frobnicate"},
                                                               {"launch"},
                                                               {"check"}}) {
    const ToolRun r = tool(bad);
    EXPECT_EQ(r.code, 64) << (bad.empty() ? "(no command)" : bad[0]) << ": " << r.out;
    EXPECT_TRUE(r.has("usage")) << r.out;
  }
  for (const char* command : {"stop", "lifecycle", "param", "topic", "ps"}) {
    const ToolRun r = tool({command, "--help"});
    EXPECT_EQ(r.code, 0) << command;
    EXPECT_TRUE(r.has("exit codes")) << command << ": " << r.out;
  }
}

}  // namespace
