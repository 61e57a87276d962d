// ComponentRunner (components/runtime/src/runner.hpp) in-process, against real Fast DDS
// participants: what a user of `pliant ps`, `pliant lifecycle`, `pliant stop` and `pliant param`
// relies on. Port faults reach the status within 1 s; the heartbeat flows through a long
// configure; run ids and deployments address commands; a shutdown stop finalizes; deactivate
// pauses activities, callbacks and outputs; dynamic parameters are listed, read and set with
// the checks of configure. Every test waits on samples or replies with a deadline.
//
// Domains 150-159 are this file's own (one per test; 159 is shared by the tests whose
// components have different names and topics). The component and the test's peer share
// the process, but talk over the transports as separate processes do: with Fast DDS's
// intra-process delivery an acknowledgment does not mean the reader can take the sample yet,
// and the tests order their commands by acknowledgments.
#include <gtest/gtest.h>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastrtps/xmlparser/XMLProfileManager.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "pliant/idl/dlo_traits.hpp"
#include "pliant/idl/system_traits.hpp"
#include "pliant/runtime/system_topics.hpp"
#include "runner.hpp"

namespace {

namespace rt = pliant::runtime;
namespace dds = eprosima::fastdds::dds;
using pliant::common::VectorStamped;
using pliant::system::ComponentStatus;
using pliant::system::LifecycleCommand;
using pliant::system::LifecycleState;
using pliant::system::LifecycleTransition;
using pliant::system::ParameterOperation;
using pliant::system::ParameterReply;
using pliant::system::ParameterRequest;
using pliant::system::Stop;
using pliant::system::TaskResult;
using Steady = std::chrono::steady_clock;

const bool kIntraProcessOff = [] {
  eprosima::fastrtps::LibrarySettingsAttributes settings;
  settings.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
  eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(settings);
  return true;
}();

// A component with one of everything the tests drive.
class Probe : public rt::Component {
 public:
  Probe() {
    out_ = &declare_output<VectorStamped>("out", "probe/out", "[tick] per period; [-1] on deactivation (a hold)");
    in_ = &declare_input<VectorStamped>("in", "probe/in", "counted by the on-sample activity");
    rate_ = declare_parameter("rate", 10.0, "publish rate").range(0.5, 1000.0).unit("Hz").dynamic();
    gain_ = declare_parameter("gain", 1.0, "a gain; 7 is refused by the component")
                .range(0.0, 10.0)
                .on_change([this](const double& g) {
                  if (g == 7.0) throw std::runtime_error("7 is unlucky");
                  last_gain = g;
                  ++gain_changes;
                });
    mode_ = declare_parameter("mode", "a", "read at configure").choices({"a", "b"});
    block_configure_ = declare_parameter("block_configure", false, "on_configure waits for release_configure()");
    result_on_activate_ = declare_parameter("result_on_activate", false, "publish a task result on activation");
    busy_ms_ = declare_parameter("busy_ms", 0.0, "each publish run takes this long (overrun tests)").range(0, 1000).unit("ms");
    add_periodic("publish", rate_, [this] {
      if (*busy_ms_ > 0) std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(*busy_ms_));
      VectorStamped s;
      s.data({static_cast<double>(++ticks)});
      out_->write(s);
    });
    add_on_sample("count", *in_, [this](const VectorStamped&) { ++received; });
  }

  void release_configure() {
    std::lock_guard<std::mutex> lock(mutex_);
    released_ = true;
    cv_.notify_all();
  }
  /// A write from outside the component's activities (e.g. its own worker thread).
  bool write_from_outside() {
    VectorStamped s;
    s.data({-2.0});
    return out_->write(s);
  }
  const rt::OutputPort<VectorStamped>& out() const { return *out_; }

  std::atomic<int> ticks{0};
  std::atomic<int> received{0};
  std::atomic<int> gain_changes{0};
  std::atomic<double> last_gain{0.0};
  std::atomic<int> stops{0};
  std::atomic<bool> finalized{false};

 private:
  void on_configure() override {
    if (!*block_configure_) return;
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait_for(lock, std::chrono::seconds(30), [&] { return released_; });  // bounded: a broken test ends
  }
  void on_activate() override {
    if (*result_on_activate_) publish_result(true, {{"answer", 42.0, "1"}}, "probe activated");
  }
  void on_deactivate() override {
    VectorStamped hold;
    hold.data({-1.0});
    out_->write(hold);  // must go out: actuators command their hold here
  }
  void on_stop(bool, const std::string&) override { ++stops; }
  void on_finalize() override { finalized = true; }

  rt::OutputPort<VectorStamped>* out_;
  rt::InputPort<VectorStamped>* in_;
  rt::Param<double> rate_;
  rt::Param<double> gain_;
  rt::Param<std::string> mode_;
  rt::Param<bool> block_configure_;
  rt::Param<bool> result_on_activate_;
  rt::Param<double> busy_ms_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool released_ = false;
};

// An image output: a sample over the type's bound is a write DDS refuses.
class Imager : public rt::Component {
 public:
  Imager() { out_ = &declare_output<pliant::sensing::Image>("image", "probe/image", "frames", "large"); }
  bool write_oversized() {
    pliant::sensing::Image img;
    img.width(1);
    img.height(1);
    img.step(1);
    img.encoding("mono8");
    img.data().resize(pliant::sensing::IMAGE_MAX_BYTES + 65536);
    return out_->write(img);
  }

 private:
  rt::OutputPort<pliant::sensing::Image>* out_;
};

// The component under test, running on its own thread as in its own process.
template <class C>
class Running {
 public:
  explicit Running(rt::RunnerOptions o) {
    o.type = "probe";
    if (o.name.empty()) o.name = "probe";
    runner_ = std::make_unique<rt::ComponentRunner>(o, [this] {
      auto c = std::make_unique<C>();
      component_ = c.get();
      return c;
    });
    thread_ = std::thread([this] {
      exit_code_ = runner_->run();
      done_ = true;
    });
  }
  ~Running() {
    runner_->request_shutdown("test over");
    if (thread_.joinable()) thread_.join();
  }
  C& component() { return *component_; }
  rt::ComponentRunner& runner() { return *runner_; }
  /// Waits for run() to return; its exit code, or nullopt on timeout.
  std::optional<int> wait_exit(double timeout_s) {
    const auto deadline = Steady::now() + std::chrono::duration<double>(timeout_s);
    while (!done_ && Steady::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    if (!done_) return std::nullopt;
    thread_.join();
    return exit_code_.load();
  }

 private:
  std::unique_ptr<rt::ComponentRunner> runner_;
  C* component_ = nullptr;
  std::thread thread_;
  std::atomic<int> exit_code_{-1};
  std::atomic<bool> done_{false};
};

rt::RunnerOptions options(int domain) {
  rt::RunnerOptions o;
  o.domain = domain;
  o.deployment = "dep";
  o.run_id = "run-A";
  return o;
}

bool eventually(const std::function<bool()>& condition, double timeout_s) {
  const auto deadline = Steady::now() + std::chrono::duration<double>(timeout_s);
  while (Steady::now() < deadline) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return condition();
}

// The test's own participant: the launcher's / the CLI's side of the system topics.
class Peer {
 public:
  explicit Peer(int domain, const std::string& profiles_file = {}) {
    rt::DdsOptions o;
    o.domain = domain;
    o.profiles_file = profiles_file;
    o.participant_name = "test-peer";
    dds_ = std::make_unique<rt::DdsContext>(o);
    status_ = dds_->create_reader(dds_->topic<ComponentStatus>(rt::topics::kStatus), "latched");
    lifecycle_ = dds_->create_writer(dds_->topic<LifecycleCommand>(rt::topics::kLifecycle), "reliable");
    stop_ = dds_->create_writer(dds_->topic<Stop>(rt::topics::kStop), "latched");
    result_ = dds_->create_reader(dds_->topic<TaskResult>(rt::topics::kTaskResult), "latched");
    request_ = dds_->create_writer(dds_->topic<ParameterRequest>(rt::topics::kParameterRequest), "reliable");
    reply_ = dds_->create_reader(dds_->topic<ParameterReply>(rt::topics::kParameterReply), "reliable");
  }
  rt::DdsContext& dds() { return *dds_; }

  /// Takes samples of `reader` until one satisfies `pred`.
  template <class T>
  static std::optional<T> wait_for(dds::DataReader* reader, const std::function<bool(const T&)>& pred,
                                   double timeout_s) {
    const auto deadline = Steady::now() + std::chrono::duration<double>(timeout_s);
    for (;;) {
      T sample;
      dds::SampleInfo info;
      while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
        if (info.valid_data && pred(sample)) return sample;
      }
      if (Steady::now() >= deadline) return std::nullopt;
      reader->wait_for_unread_message(eprosima::fastrtps::Duration_t(0, 50'000'000));
    }
  }
  std::optional<ComponentStatus> status(const std::function<bool(const ComponentStatus&)>& pred, double timeout_s = 10) {
    return wait_for<ComponentStatus>(status_, pred, timeout_s);
  }
  std::optional<ComponentStatus> state(LifecycleState state, double timeout_s = 10) {
    return status([&](const ComponentStatus& s) { return s.state() == state; }, timeout_s);
  }
  std::optional<TaskResult> result(double timeout_s = 10) {
    return wait_for<TaskResult>(result_, [](const TaskResult&) { return true; }, timeout_s);
  }

  void lifecycle(LifecycleTransition t, const std::string& run_id, const std::string& target = "probe") {
    ASSERT_TRUE(eventually([&] { return matched(lifecycle_); }, 10)) << "the component's lifecycle reader never matched";
    LifecycleCommand c;
    c.deployment("dep");
    c.target(target);
    c.transition(t);
    c.seq(++seq_);
    c.run_id(run_id);
    c.source("pliant lifecycle");
    ASSERT_TRUE(lifecycle_->write(&c));
  }
  /// Publishes a stop and waits until the component's reader has it (the topic is latched with
  /// depth 1: the next stop would otherwise replace it before it is read).
  /// `component_running`: false for a stop published before the component exists.
  /// Waits until every stop published so far is in the component's reader.
  void stops_delivered() {
    ASSERT_TRUE(eventually([&] { return matched(stop_); }, 10)) << "the component's stop reader never matched";
    ASSERT_EQ(stop_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(5, 0)), ReturnCode_t::RETCODE_OK);
  }
  void stop(bool engaged, bool shutdown, const std::string& deployment, const std::string& run_id,
            bool component_running = true) {
    if (component_running) {
      ASSERT_TRUE(eventually([&] { return matched(stop_); }, 10)) << "the component's stop reader never matched";
    }
    Stop s;
    s.engaged(engaged);
    s.shutdown(shutdown);
    s.deployment(deployment);
    s.run_id(run_id);
    s.source("runner_test");
    s.reason("test");
    ASSERT_TRUE(stop_->write(&s));
    if (component_running) {
      ASSERT_EQ(stop_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(5, 0)), ReturnCode_t::RETCODE_OK);
    }
  }
  /// One parameter request/reply round trip.
  std::optional<ParameterReply> param(ParameterOperation op, const std::string& name = {},
                                      const std::string& value = {}, const std::string& target = "probe",
                                      std::string request_id = {}) {
    if (!eventually([&] { return matched(request_); }, 10)) return std::nullopt;
    ParameterRequest r;
    r.request_id(request_id.empty() ? "req-" + std::to_string(++seq_) : request_id);
    r.deployment("dep");
    r.target(target);
    r.operation(op);
    r.parameter(name);
    r.value(value);
    if (!request_->write(&r)) return std::nullopt;
    const std::string id = r.request_id();
    return wait_for<ParameterReply>(reply_, [&](const ParameterReply& p) { return p.request_id() == id; }, 10);
  }
  /// Every command sent before it has been taken by the component's executor once this returns
  /// (the executor handles lifecycle, stop, then parameter requests in each pass).
  void barrier() { ASSERT_TRUE(param(ParameterOperation::PARAMETER_GET, "gain")) << "no parameter reply"; }

 private:
  static bool matched(dds::DataWriter* w) {
    dds::PublicationMatchedStatus s;
    return w->get_publication_matched_status(s) == ReturnCode_t::RETCODE_OK && s.current_count > 0;
  }
  std::unique_ptr<rt::DdsContext> dds_;
  dds::DataReader* status_;
  dds::DataWriter* lifecycle_;
  dds::DataWriter* stop_;
  dds::DataReader* result_;
  dds::DataWriter* request_;
  dds::DataReader* reply_;
  std::uint64_t seq_ = 0;
};

const pliant::system::PortFaults* faults_of(const ComponentStatus& s, const std::string& port) {
  for (const auto& f : s.port_faults()) {
    if (f.port() == port) return &f;
  }
  return nullptr;
}

TEST(RunnerFaults, IncompatibleQosOnBothSidesIsInTheStatusWithinOneSecond) {
  constexpr int kDomain = 150;
  auto o = options(kDomain);
  o.autostart = true;
  o.qos["out"] = "sensor";  // best effort: a reliable reader cannot match it
  Running<Probe> probe(o);
  Peer peer(kDomain);
  ASSERT_TRUE(peer.state(LifecycleState::ACTIVE));

  // Raw Fast DDS endpoints with the opposite reliability of each port.
  dds::DataWriterQos wq = dds::DATAWRITER_QOS_DEFAULT;
  wq.reliability().kind = dds::BEST_EFFORT_RELIABILITY_QOS;
  dds::DataReaderQos rq = dds::DATAREADER_QOS_DEFAULT;
  rq.reliability().kind = dds::RELIABLE_RELIABILITY_QOS;
  const auto created = Steady::now();
  auto* writer = peer.dds().publisher()->create_datawriter(peer.dds().topic<VectorStamped>("probe/in"), wq);
  auto* reader = peer.dds().subscriber()->create_datareader(peer.dds().topic<VectorStamped>("probe/out"), rq);
  ASSERT_TRUE(writer && reader);

  auto s = peer.status(
      [](const ComponentStatus& st) {
        const auto* in = faults_of(st, "in");
        const auto* out = faults_of(st, "out");
        return in && in->incompatible_qos() > 0 && out && out->incompatible_qos() > 0;
      },
      5);
  const double after_s = std::chrono::duration<double>(Steady::now() - created).count();
  ASSERT_TRUE(s) << "no status with the incompatible-QoS faults of both ports";
  EXPECT_LT(after_s, 1.0) << "reported after " << after_s << " s";
  std::printf("incompatible QoS in the status %.0f ms after the peer's endpoints were created\n", after_s * 1e3);
  const auto* in = faults_of(*s, "in");
  EXPECT_EQ(in->topic(), "probe/in");
  EXPECT_NE(in->last_fault().find("RELIABILITY_QOS_POLICY"), std::string::npos) << in->last_fault();
  EXPECT_EQ(in->write_failures(), 0u);
  const auto* out = faults_of(*s, "out");
  EXPECT_NE(out->last_fault().find("RELIABILITY_QOS_POLICY"), std::string::npos) << out->last_fault();
  EXPECT_EQ(s->run_id(), "run-A");
  // The port keeps the count for the heartbeat and `pliant ps`.
  EXPECT_GE(probe.component().ports()[1]->faults().incompatible_qos, 1u);
  peer.dds().publisher()->delete_datawriter(writer);
  peer.dds().subscriber()->delete_datareader(reader);
}

TEST(RunnerFaults, RefusedWriteIsCountedAndReported) {
  constexpr int kDomain = 151;
  auto o = options(kDomain);
  o.autostart = true;
  Running<Imager> imager(o);
  Peer peer(kDomain);
  ASSERT_TRUE(peer.state(LifecycleState::ACTIVE));
  EXPECT_FALSE(imager.component().write_oversized());
  EXPECT_FALSE(imager.component().write_oversized());
  auto s = peer.status(
      [](const ComponentStatus& st) {
        const auto* f = faults_of(st, "image");
        return f && f->write_failures() == 2;
      },
      5);
  ASSERT_TRUE(s) << "no status with 2 write failures on port 'image'";
  EXPECT_NE(faults_of(*s, "image")->last_fault().find("write failed"), std::string::npos);
}

TEST(RunnerFaults, TimerOverrunsAreSummedInTheStatus) {
  constexpr int kDomain = 159;
  auto o = options(kDomain);
  o.autostart = true;
  o.params.emplace_back("rate", "100");
  o.params.emplace_back("busy_ms", "25");  // every run takes 2.5 periods
  o.name = "busy";                         // the domain is shared with RunnerResult
  Running<Probe> probe(o);
  Peer peer(kDomain);
  auto s = peer.status([](const ComponentStatus& st) { return st.name() == "busy" && st.timer_overruns() >= 5; }, 10);
  ASSERT_TRUE(s) << "overruns of a 25 ms run at 100 Hz are not in the status";
  EXPECT_EQ(s->state(), LifecycleState::ACTIVE);
  EXPECT_GE(probe.component().activities()[0].overruns, 5u);
}

// Test-only QoS profiles that provoke the faults DDS reports on a reader: a 50 ms deadline,
// and a reader that holds one sample (KEEP_ALL, max_samples 1) fed by a writer that keeps one.
// Only these profiles are in the file; the shipped file (participant and system profiles) is
// loaded first, so the shipped profiles stay as they are and a process may load both.
constexpr const char* kFaultProfilesXml = R"(<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <data_writer profile_name="test_deadline_50ms">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <deadline><period><sec>0</sec><nanosec>50000000</nanosec></period></deadline>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_writer>
    <data_reader profile_name="test_deadline_50ms">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <deadline><period><sec>0</sec><nanosec>50000000</nanosec></period></deadline>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_reader>
    <data_writer profile_name="test_keep_one">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_writer>
    <data_reader profile_name="test_hold_one">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>1</max_samples><max_instances>1</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance><allocated_samples>1</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_reader>
  </profiles>
</dds>
)";

/// Path of the test-only profiles file (written once per process), with the shipped file loaded.
std::string fault_profiles_file() {
  static const std::string path = [] {
    const std::string shipped = rt::default_profiles_file();
    if (dds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(shipped) != ReturnCode_t::RETCODE_OK)
      throw std::runtime_error("cannot load the shipped QoS profiles from '" + shipped + "'");
    const std::string file = ::testing::TempDir() + "runner_test_fault_qos_" + std::to_string(::getpid()) + ".xml";
    std::ofstream(file) << kFaultProfilesXml;
    return file;
  }();
  return path;
}

TEST(RunnerFaults, DeadlineMissedOnAnInputIsCountedInTheStatus) {
  constexpr int kDomain = 159;  // shared: component "deadline", topic probe/deadline_in
  const std::string qos_file = fault_profiles_file();
  auto o = options(kDomain);
  o.name = "deadline";
  o.autostart = true;
  o.qos_file = qos_file;
  o.remaps["in"] = "probe/deadline_in";
  o.qos["in"] = "test_deadline_50ms";
  Running<Probe> probe(o);
  Peer peer(kDomain, qos_file);
  auto* writer = peer.dds().create_writer(peer.dds().topic<VectorStamped>("probe/deadline_in"), "test_deadline_50ms");
  dds::PublicationMatchedStatus matched;
  ASSERT_TRUE(eventually(
      [&] {
        return probe.component().ports()[1]->matched() > 0 &&
               writer->get_publication_matched_status(matched) == ReturnCode_t::RETCODE_OK && matched.current_count > 0;
      },
      10))
      << "the input and the test's writer never matched";
  VectorStamped v;
  v.data({1.0});
  ASSERT_TRUE(writer->write(&v));
  // One sample, then silence: every 50 ms without a sample is a missed deadline.
  ASSERT_TRUE(eventually([&] { return probe.component().received.load() == 1; }, 5)) << "the sample never arrived";
  auto s = peer.status(
      [](const ComponentStatus& st) {
        const auto* f = faults_of(st, "in");
        return st.name() == "deadline" && f && f->deadlines_missed() >= 3;
      },
      5);
  ASSERT_TRUE(s) << "no status with 3 missed deadlines on port 'in'";
  const auto* f = faults_of(*s, "in");
  EXPECT_EQ(f->topic(), "probe/deadline_in");
  EXPECT_NE(f->last_fault().find("deadline"), std::string::npos) << f->last_fault();
  EXPECT_EQ(f->incompatible_qos(), 0u);
  EXPECT_EQ(f->samples_rejected(), 0u);
  EXPECT_GE(probe.component().ports()[1]->faults().deadlines_missed, 3u);
  peer.dds().delete_writer(writer);
}

// Holds the executor inside its periodic activity while the test wants it busy (the runner's
// DDS threads then leave new samples in the reader), counting what its input receives.
class Blocker : public rt::Component {
 public:
  Blocker() {
    in_ = &declare_input<VectorStamped>("in", "probe/rejecter_in", "counted", "test_hold_one");
    add_periodic("work", 100.0, [this] {
      std::unique_lock<std::mutex> lock(mutex_);
      if (!block_) return;
      blocked_ = true;
      cv_.notify_all();
      cv_.wait_for(lock, std::chrono::seconds(20), [&] { return !block_; });  // bounded: a broken test ends
      blocked_ = false;
    });
    add_on_sample("count", *in_, [this](const VectorStamped&) { ++received; });
  }
  /// Returns once the executor is inside the activity and will stay there until release().
  bool hold_executor() {
    std::unique_lock<std::mutex> lock(mutex_);
    block_ = true;
    return cv_.wait_for(lock, std::chrono::seconds(5), [&] { return blocked_; });
  }
  void release() {
    std::lock_guard<std::mutex> lock(mutex_);
    block_ = false;
    cv_.notify_all();
  }
  std::atomic<int> received{0};

 private:
  rt::InputPort<VectorStamped>* in_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool block_ = false;
  bool blocked_ = false;
};

TEST(RunnerFaults, SamplesRejectedAndLostWhileTheReaderIsFullAreCountedInTheStatus) {
  constexpr int kDomain = 159;  // shared: component "rejecter", topic probe/rejecter_in
  const std::string qos_file = fault_profiles_file();
  auto o = options(kDomain);
  o.name = "rejecter";
  o.autostart = true;
  o.qos_file = qos_file;
  Running<Blocker> blocker(o);
  Peer peer(kDomain, qos_file);
  auto* writer = peer.dds().create_writer(peer.dds().topic<VectorStamped>("probe/rejecter_in"), "test_keep_one");
  ASSERT_TRUE(eventually([&] { return blocker.component().ports()[0]->matched() > 0; }, 10)) << "input never matched";
  dds::PublicationMatchedStatus matched;
  ASSERT_TRUE(eventually(
      [&] {
        return writer->get_publication_matched_status(matched) == ReturnCode_t::RETCODE_OK && matched.current_count > 0;
      },
      10));
  ASSERT_TRUE(blocker.component().hold_executor()) << "the executor never ran the activity";
  // The reader holds one sample; the others find it full (rejected) while the writer, keeping
  // only its newest, drops what the reader has not acknowledged (lost, once it learns so).
  for (int i = 1; i <= 5; ++i) {
    VectorStamped v;
    v.data({static_cast<double>(i)});
    ASSERT_TRUE(writer->write(&v));
  }
  auto s = peer.status(
      [](const ComponentStatus& st) {
        const auto* f = faults_of(st, "in");
        return st.name() == "rejecter" && f && f->samples_rejected() >= 1;
      },
      5);
  blocker.component().release();
  ASSERT_TRUE(s) << "no status with a rejected sample on port 'in' while the reader was full";
  const auto* f = faults_of(*s, "in");
  EXPECT_EQ(f->topic(), "probe/rejecter_in");
  EXPECT_NE(f->last_fault().find("probe/rejecter_in"), std::string::npos) << f->last_fault();  // rejected or lost
  EXPECT_EQ(f->deadlines_missed(), 0u);
  auto lost = peer.status(
      [](const ComponentStatus& st) {
        const auto* f = faults_of(st, "in");
        return st.name() == "rejecter" && f && f->samples_lost() >= 1;
      },
      5);
  ASSERT_TRUE(lost) << "no status with a lost sample: the writer kept only its newest of 5";
  // The held sample and the newest one reach the callback; the ones between are gone.
  ASSERT_TRUE(eventually([&] { return blocker.component().received.load() >= 2; }, 5));
  const auto counts = blocker.component().ports()[0]->faults();
  std::printf("rejected %u, lost %u, received %d of 5\n", counts.samples_rejected, counts.samples_lost,
              blocker.component().received.load());
  EXPECT_LE(blocker.component().received.load() + static_cast<int>(counts.samples_lost), 5);
  peer.dds().delete_writer(writer);
}

TEST(RunnerResult, RefusedWritesAreRetriedThenReportedLost) {
  constexpr int kDomain = 159;
  Peer peer(kDomain);
  {
    // Two refusals: the third try goes out.
    auto o = options(kDomain);
    o.autostart = true;
    o.params.emplace_back("result_on_activate", "true");
    o.inject_result_write_failures = 2;
    Running<Probe> probe(o);
    auto r = peer.result();
    ASSERT_TRUE(r) << "the retried task result never arrived";
    EXPECT_EQ(r->run_id(), "run-A");
    auto s = peer.status([](const ComponentStatus& st) { return st.name() == "probe" && st.state() == LifecycleState::ACTIVE; });
    ASSERT_TRUE(s);
    EXPECT_EQ(s->message(), "");
  }
  // Refused every time: the status says so, for the launcher to report.
  auto o = options(kDomain);
  o.name = "probe2";
  o.autostart = true;
  o.params.emplace_back("result_on_activate", "true");
  o.inject_result_write_failures = 5;
  Running<Probe> probe(o);
  auto s = peer.status(
      [](const ComponentStatus& st) { return st.name() == "probe2" && st.message().rfind("result lost:", 0) == 0; }, 10);
  ASSERT_TRUE(s) << "no status saying the result was lost";
  EXPECT_NE(s->message().find("answer=42"), std::string::npos) << s->message();
  EXPECT_FALSE(peer.result(0.3)) << "a lost result was published after all";
}

TEST(RunnerHeartbeat, FlowsWhileOnConfigureBlocks) {
  constexpr int kDomain = 152;
  auto o = options(kDomain);
  o.params.emplace_back("block_configure", "true");
  Running<Probe> probe(o);
  Peer peer(kDomain);
  peer.lifecycle(LifecycleTransition::CONFIGURE, "run-A");
  // Heartbeats with state unconfigured and message "configuring", spanning more than 1 s.
  std::optional<std::int64_t> first_wall;
  std::uint64_t first_beat = 0;
  auto last = peer.status(
      [&](const ComponentStatus& s) {
        if (s.state() != LifecycleState::UNCONFIGURED || s.message() != "configuring") return false;
        if (!first_wall) {
          first_wall = s.wall_ns();
          first_beat = s.heartbeat();
        }
        return s.wall_ns() - *first_wall > 1'200'000'000;
      },
      10);
  ASSERT_TRUE(last) << "the heartbeat stopped while on_configure ran";
  EXPECT_GE(last->heartbeat() - first_beat, 2u);
  probe.component().release_configure();
  auto inactive = peer.state(LifecycleState::INACTIVE);
  ASSERT_TRUE(inactive);
  EXPECT_EQ(inactive->message(), "");
}

TEST(RunnerRunId, CommandsAndStopsOfAnotherRunAreIgnored) {
  constexpr int kDomain = 153;
  auto o = options(kDomain);
  o.params.emplace_back("result_on_activate", "true");
  Running<Probe> probe(o);
  Peer peer(kDomain);
  // Another run's activate, then ours to configure: the first must not have been obeyed.
  peer.lifecycle(LifecycleTransition::ACTIVATE, "run-B");
  peer.lifecycle(LifecycleTransition::CONFIGURE, "run-A");
  auto s = peer.status([](const ComponentStatus& st) {
    return st.state() == LifecycleState::INACTIVE || st.state() == LifecycleState::ACTIVE;
  });
  ASSERT_TRUE(s);
  EXPECT_EQ(s->state(), LifecycleState::INACTIVE);
  EXPECT_EQ(s->run_id(), "run-A");
  peer.barrier();
  EXPECT_EQ(probe.runner().state(), LifecycleState::INACTIVE);

  // Another run's stops: neither the engaged hold nor the shutdown applies.
  peer.stop(true, true, "dep", "run-B");
  peer.barrier();
  EXPECT_EQ(probe.component().stops.load(), 0);
  EXPECT_FALSE(probe.component().stop_engaged());
  // Ours (run id "" = any run): the hold applies.
  peer.stop(true, false, "dep", "");
  peer.barrier();
  EXPECT_EQ(probe.component().stops.load(), 1);
  EXPECT_TRUE(probe.component().stop_engaged());

  // Still running: our activate works, and the task result carries the run id.
  peer.lifecycle(LifecycleTransition::ACTIVATE, "run-A");
  ASSERT_TRUE(peer.state(LifecycleState::ACTIVE));
  auto r = peer.result();
  ASSERT_TRUE(r);
  EXPECT_EQ(r->run_id(), "run-A");
  EXPECT_TRUE(r->success());
}

TEST(RunnerShutdownStop, FinalizesWhenAddressedAndIgnoresEarlierOrOtherStops) {
  constexpr int kDomain = 154;
  Peer peer(kDomain);
  // Latched from before this process started (an earlier run's `pliant stop`): not for us.
  peer.stop(false, true, "", "", false);
  auto o = options(kDomain);
  o.autostart = true;
  Running<Probe> probe(o);
  ASSERT_TRUE(peer.state(LifecycleState::ACTIVE));
  peer.stops_delivered();
  peer.barrier();
  EXPECT_EQ(probe.runner().state(), LifecycleState::ACTIVE);
  // Another deployment's shutdown.
  peer.stop(false, true, "other", "");
  peer.barrier();
  EXPECT_FALSE(probe.component().finalized.load());
  EXPECT_EQ(probe.runner().state(), LifecycleState::ACTIVE);
  // Ours.
  peer.stop(false, true, "dep", "run-A");
  const auto code = probe.wait_exit(10);
  ASSERT_TRUE(code) << "a shutdown stop did not end the run";
  EXPECT_EQ(*code, 0);
  EXPECT_TRUE(probe.component().finalized.load());
  EXPECT_TRUE(peer.state(LifecycleState::FINALIZED));
}

TEST(RunnerLifecycle, DeactivatePausesActivitiesCallbacksAndOutputsActivateResumes) {
  constexpr int kDomain = 155;
  Running<Probe> probe(options(kDomain));
  Peer peer(kDomain);
  auto* out = peer.dds().create_reader(peer.dds().topic<VectorStamped>("probe/out"), "reliable");
  auto* in = peer.dds().create_writer(peer.dds().topic<VectorStamped>("probe/in"), "reliable");
  peer.lifecycle(LifecycleTransition::ACTIVATE, "run-A");
  ASSERT_TRUE(peer.state(LifecycleState::ACTIVE));
  int seen = 0;
  ASSERT_TRUE(Peer::wait_for<VectorStamped>(out, [&](const VectorStamped& s) { return s.data()[0] > 0 && ++seen >= 3; }, 10));

  peer.lifecycle(LifecycleTransition::DEACTIVATE, "run-A");
  const auto inactive = peer.state(LifecycleState::INACTIVE);
  ASSERT_TRUE(inactive);
  // A loaded machine may have made a run late before the pause (a real overrun, counted).
  const std::uint64_t overruns_before_pause = inactive->timer_overruns();
  // The hold written by on_deactivate went out.
  ASSERT_TRUE(Peer::wait_for<VectorStamped>(out, [](const VectorStamped& s) { return s.data()[0] == -1.0; }, 5))
      << "the write from on_deactivate was not published";
  const int ticks = probe.component().ticks;
  ASSERT_TRUE(eventually([&] { return probe.component().out().matched() > 0; }, 5));
  VectorStamped sample;
  sample.data({1.0});
  ASSERT_TRUE(in->write(&sample));
  peer.barrier();
  EXPECT_EQ(probe.component().received.load(), 0) << "an on-sample callback ran while inactive";
  EXPECT_FALSE(probe.component().write_from_outside());
  EXPECT_EQ(probe.component().out().suppressed(), 1u);
  // Nothing is published while inactive (six periods at 10 Hz).
  EXPECT_FALSE(Peer::wait_for<VectorStamped>(out, [](const VectorStamped&) { return true; }, 0.6));
  EXPECT_EQ(probe.component().ticks.load(), ticks);

  peer.lifecycle(LifecycleTransition::ACTIVATE, "run-A");
  ASSERT_TRUE(peer.state(LifecycleState::ACTIVE));
  ASSERT_TRUE(Peer::wait_for<VectorStamped>(out, [](const VectorStamped& s) { return s.data()[0] > 0; }, 5));
  // The sample taken while inactive is handed over once on activation.
  EXPECT_TRUE(eventually([&] { return probe.component().received.load() == 1; }, 5));
  // Timers restart from the activation: the paused periods (six or more) are not counted as
  // overruns. A run made late by load after the resume is one or two.
  auto s = peer.status([](const ComponentStatus&) { return true; }, 2);
  ASSERT_TRUE(s);
  EXPECT_LT(s->timer_overruns() - overruns_before_pause, 3u)
      << "before the pause " << overruns_before_pause << ", after the resume " << s->timer_overruns();
  peer.dds().delete_reader(out);
  peer.dds().delete_writer(in);
}

const pliant::system::ParameterDescription* find(const ParameterReply& r, const std::string& name) {
  for (const auto& p : r.parameters()) {
    if (p.parameter() == name) return &p;
  }
  return nullptr;
}

TEST(RunnerParameters, ListGetSetWithTheChecksOfConfigure) {
  constexpr int kDomain = 156;
  auto o = options(kDomain);
  o.autostart = true;
  Running<Probe> probe(o);
  Peer peer(kDomain);
  ASSERT_TRUE(peer.state(LifecycleState::ACTIVE));

  auto list = peer.param(ParameterOperation::PARAMETER_LIST);
  ASSERT_TRUE(list);
  EXPECT_TRUE(list->ok());
  EXPECT_EQ(list->source(), "probe");
  ASSERT_EQ(list->parameters().size(), 6u);
  const auto* gain = find(*list, "gain");
  ASSERT_TRUE(gain);
  EXPECT_TRUE(gain->dynamic());
  EXPECT_EQ(gain->kind(), "real");
  EXPECT_EQ(gain->value(), "1");
  EXPECT_EQ(gain->range(), "[0, 10]");
  const auto* mode = find(*list, "mode");
  ASSERT_TRUE(mode);
  EXPECT_FALSE(mode->dynamic());
  EXPECT_EQ(mode->range(), "one of: a, b");
  EXPECT_EQ(find(*list, "rate")->unit(), "Hz");

  auto set = peer.param(ParameterOperation::PARAMETER_SET, "gain", "2.5");
  ASSERT_TRUE(set);
  EXPECT_TRUE(set->ok()) << set->error();
  EXPECT_EQ(probe.component().last_gain.load(), 2.5);
  EXPECT_EQ(probe.component().gain_changes.load(), 1);
  auto get = peer.param(ParameterOperation::PARAMETER_GET, "gain");
  ASSERT_TRUE(get && get->ok());
  ASSERT_EQ(get->parameters().size(), 1u);
  EXPECT_EQ(get->parameters()[0].value(), "2.5");
  // A resent request (same id, e.g. the first reply was lost) is answered, not applied again.
  auto first = peer.param(ParameterOperation::PARAMETER_SET, "gain", "3", "probe", "resent-1");
  auto again = peer.param(ParameterOperation::PARAMETER_SET, "gain", "3", "probe", "resent-1");
  ASSERT_TRUE(first && again);
  EXPECT_TRUE(first->ok() && again->ok());
  EXPECT_EQ(probe.component().gain_changes.load(), 2);
  ASSERT_TRUE(peer.param(ParameterOperation::PARAMETER_SET, "gain", "2.5"));
  ASSERT_EQ(probe.component().gain_changes.load(), 3);

  auto out_of_range = peer.param(ParameterOperation::PARAMETER_SET, "gain", "11");
  ASSERT_TRUE(out_of_range);
  EXPECT_FALSE(out_of_range->ok());
  EXPECT_NE(out_of_range->error().find("parameter 'gain' = '11'"), std::string::npos) << out_of_range->error();
  EXPECT_NE(out_of_range->error().find("range [0, 10]"), std::string::npos) << out_of_range->error();
  auto not_a_number = peer.param(ParameterOperation::PARAMETER_SET, "gain", "fast");
  ASSERT_TRUE(not_a_number);
  EXPECT_FALSE(not_a_number->ok());
  EXPECT_NE(not_a_number->error().find("not a real number"), std::string::npos) << not_a_number->error();

  auto refused = peer.param(ParameterOperation::PARAMETER_SET, "gain", "7");
  ASSERT_TRUE(refused);
  EXPECT_FALSE(refused->ok());
  EXPECT_NE(refused->error().find("7 is unlucky"), std::string::npos) << refused->error();
  EXPECT_EQ(probe.component().gain_changes.load(), 3);
  get = peer.param(ParameterOperation::PARAMETER_GET, "gain");
  ASSERT_TRUE(get && get->ok());
  EXPECT_EQ(get->parameters()[0].value(), "2.5") << "a refused change must restore the old value";

  auto static_one = peer.param(ParameterOperation::PARAMETER_SET, "mode", "b");
  ASSERT_TRUE(static_one);
  EXPECT_FALSE(static_one->ok());
  EXPECT_EQ(static_one->error(),
            "parameter 'mode' is not dynamic: it is read at configure; restart the component to change it");
  get = peer.param(ParameterOperation::PARAMETER_GET, "mode");
  ASSERT_TRUE(get);
  EXPECT_EQ(get->parameters()[0].value(), "a");

  auto unknown = peer.param(ParameterOperation::PARAMETER_SET, "nosuch", "1");
  ASSERT_TRUE(unknown);
  EXPECT_FALSE(unknown->ok());
  EXPECT_NE(unknown->error().find("no parameter 'nosuch'"), std::string::npos) << unknown->error();
  unknown = peer.param(ParameterOperation::PARAMETER_GET, "nosuch");
  ASSERT_TRUE(unknown);
  EXPECT_FALSE(unknown->ok());
}

TEST(RunnerParameters, DynamicRateReschedulesThePeriodicActivity) {
  constexpr int kDomain = 157;
  auto o = options(kDomain);
  o.autostart = true;
  o.params.emplace_back("rate", "1");
  Running<Probe> probe(o);
  Peer peer(kDomain);
  ASSERT_TRUE(peer.state(LifecycleState::ACTIVE));
  auto set = peer.param(ParameterOperation::PARAMETER_SET, "rate", "100");
  ASSERT_TRUE(set);
  ASSERT_TRUE(set->ok()) << set->error();
  const int before = probe.component().ticks;
  const auto t0 = Steady::now();
  // 20 periods: 0.2 s at the new rate, 20 s at the old one.
  ASSERT_TRUE(eventually([&] { return probe.component().ticks.load() - before >= 20; }, 3))
      << "the activity still runs at the old rate";
  EXPECT_LT(std::chrono::duration<double>(Steady::now() - t0).count(), 1.5);
  EXPECT_EQ(probe.component().activities()[0].rate_hz, 100.0);
  // A rate the activity cannot run at is refused like any out-of-range value.
  auto zero = peer.param(ParameterOperation::PARAMETER_SET, "rate", "0");
  ASSERT_TRUE(zero);
  EXPECT_FALSE(zero->ok());
}

TEST(RunnerParameters, NotConfiguredYetIsRefused) {
  constexpr int kDomain = 158;
  Running<Probe> probe(options(kDomain));
  Peer peer(kDomain);
  auto set = peer.param(ParameterOperation::PARAMETER_SET, "gain", "2");
  ASSERT_TRUE(set);
  EXPECT_FALSE(set->ok());
  EXPECT_NE(set->error().find("not configured yet"), std::string::npos) << set->error();
  EXPECT_EQ(probe.component().gain_changes.load(), 0);
}

}  // namespace
