#pragma once
// ComponentRunner: owns the DDS context, the clock, the system endpoints and the executor
// loop of one component process.

#include <atomic>
#include <map>
#include <mutex>
#include <memory>
#include <string>
#include <vector>

#include "pliant/runtime/component.hpp"
#include "pliant/runtime/dds.hpp"
#include "system.h"

namespace pliant::runtime {

struct RunnerOptions {
  std::string type;
  std::string description;
  std::string name;
  std::string deployment;
  std::string host;
  int domain = 0;
  ClockKind clock = ClockKind::kWall;
  bool clock_master = false;
  double real_time_factor = 1.0;
  double sim_step_s = 0.005;
  std::string qos_file;
  std::vector<std::pair<std::string, std::string>> params;  // in command-line order
  std::map<std::string, std::string> remaps;                // port -> topic
  std::map<std::string, std::string> qos;                   // port -> profile
  std::string log_level;
  bool autostart = false;
  bool describe = false;
};

class ComponentRunner {
 public:
  ComponentRunner(RunnerOptions options, const std::function<std::unique_ptr<Component>()>& factory);
  ~ComponentRunner();
  /// Runs until shutdown; returns the process exit code.
  int run();
  const Component& component() const { return *component_; }

  void publish_result(bool success, const std::vector<Figure>& figures, const std::string& message);
  void request_shutdown(const std::string& why);
  /// Called from the signal thread.
  void on_signal(int signo);
  /// New data on `port`, called on a DDS thread.
  void dispatch(PortBase& port);

 private:
  class ClockListener;
  class SystemListener;

  void open_system_endpoints();
  void close_system_endpoints();
  void publish_status();
  std::size_t unmatched_inputs() const;
  void set_state(pliant::system::LifecycleState state, const std::string& message = {});
  bool configure();
  bool activate();
  void deactivate();
  void finalize();
  void fail(const std::string& what);
  /// Runs `activity` (a port's drain or held delivery, i.e. its on-sample callbacks); an
  /// exception fails the component, naming the port. Returns false when it did.
  template <class Activity>
  bool run_port_activity(PortBase& port, Activity&& activity);
  void handle_lifecycle_commands();
  void handle_stop_commands();
  void run_due_timers();
  void advance_master_clock();
  void schedule_timers();
  std::int64_t next_wall_deadline_ns() const;

  RunnerOptions options_;
  Clock clock_;
  WakeSignal wake_;
  // Serialises every call into the component (executor thread and DDS threads). Recursive:
  // a component writing a topic it also reads gets the sample delivered synchronously.
  std::recursive_mutex component_mutex_;
  std::unique_ptr<Component> component_;
  std::unique_ptr<DdsContext> dds_;
  std::unique_ptr<ClockListener> clock_listener_;
  std::unique_ptr<SystemListener> system_listener_;

  eprosima::fastdds::dds::DataWriter* status_writer_ = nullptr;
  eprosima::fastdds::dds::DataWriter* result_writer_ = nullptr;
  eprosima::fastdds::dds::DataWriter* clock_writer_ = nullptr;
  eprosima::fastdds::dds::DataReader* lifecycle_reader_ = nullptr;
  eprosima::fastdds::dds::DataReader* stop_reader_ = nullptr;
  eprosima::fastdds::dds::DataReader* clock_reader_ = nullptr;

  pliant::system::LifecycleState state_ = pliant::system::LifecycleState::UNCONFIGURED;
  std::string status_message_;
  std::uint64_t heartbeat_ = 0;
  std::size_t published_unmatched_ = 0;
  std::uint64_t result_seq_ = 0;
  std::int64_t next_heartbeat_steady_ns_ = 0;
  std::int64_t next_master_tick_steady_ns_ = 0;
  std::int64_t master_sim_ns_ = 0;
  std::atomic<bool> shutdown_requested_{false};
  std::atomic<int> signal_received_{0};
  std::string shutdown_reason_;
  bool failed_ = false;
};

}  // namespace pliant::runtime
