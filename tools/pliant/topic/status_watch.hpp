#pragma once
// The component instances of a domain as their pliant/status samples describe them (latched
// and keyed by instance name, so a late reader gets every instance's last status at once).
// Shared by `pliant ps` and the control commands (stop, lifecycle, param), which wait on it
// for the states their commands lead to.

#include <fastdds/dds/subscriber/DataReader.hpp>

#include <chrono>
#include <functional>
#include <map>
#include <set>
#include <string>

#include "system.h"
#include "tools/pliant/topic/graph.hpp"

namespace pliant::topic {

struct StatusInstance {
  pliant::system::ComponentStatus status;  ///< the newest sample
  bool alive = true;                       ///< its writer is still there (false: the process is gone)
};

class StatusWatch {
 public:
  /// A reader on pliant/status in `graph`'s participant with the components' own "latched"
  /// profile. Throws runtime::DdsError.
  explicit StatusWatch(GraphMonitor& graph);
  ~StatusWatch();
  StatusWatch(const StatusWatch&) = delete;
  StatusWatch& operator=(const StatusWatch&) = delete;

  /// Takes every sample received so far into instances(). Not thread-safe: one caller.
  void poll();
  /// By instance name, updated by poll().
  const std::map<std::string, StatusInstance>& instances() const { return instances_; }
  /// A live instance of that name, or null.
  const StatusInstance* find(const std::string& name) const;

  /// Collects for `wait` (there is no way to know how many components exist), then, for at
  /// most another `wait`, until every status writer discovered so far has been heard: a
  /// component found late in the window is not missing. Returns early on SIGINT/SIGTERM.
  void collect(std::chrono::nanoseconds wait);

  /// Polls every 20 ms until `done(instances())` holds or `timeout` passes (or a stop
  /// signal); returns whether it held.
  bool wait_until(const std::function<bool(const std::map<std::string, StatusInstance>&)>& done,
                  std::chrono::nanoseconds timeout);

 private:
  GraphMonitor& graph_;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  std::map<std::string, StatusInstance> instances_;
  std::map<eprosima::fastrtps::rtps::InstanceHandle_t, std::string> names_;
  std::set<eprosima::fastrtps::rtps::InstanceHandle_t> writers_heard_;
};

}  // namespace pliant::topic
