#include "tools/pliant/topic/status_watch.hpp"

#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include <thread>

#include "pliant/idl/system_traits.hpp"
#include "pliant/runtime/system_topics.hpp"
#include "tools/pliant/topic/signals.hpp"

namespace pliant::topic {

namespace dds = eprosima::fastdds::dds;
using pliant::system::ComponentStatus;

StatusWatch::StatusWatch(GraphMonitor& graph) : graph_(graph) {
  // Transient-local, reliable, and instance limits sized for a deployment's worth of
  // components: the profile the components' own status readers use.
  runtime::DdsContext& d = graph.dds();
  reader_ = d.create_reader(d.topic<ComponentStatus>(runtime::topics::kStatus), "latched", nullptr,
                            dds::StatusMask::none());
}

StatusWatch::~StatusWatch() { graph_.dds().delete_reader(reader_); }

void StatusWatch::poll() {
  ComponentStatus s;
  dds::SampleInfo info;
  while (reader_->take_next_sample(&s, &info) == ReturnCode_t::RETCODE_OK) {
    if (info.valid_data) {
      writers_heard_.insert(info.publication_handle);
      names_[info.instance_handle] = s.name();
      instances_[s.name()] = StatusInstance{s, info.instance_state == dds::ALIVE_INSTANCE_STATE};
    } else if (auto it = names_.find(info.instance_handle); it != names_.end()) {
      instances_[it->second].alive = false;  // disposed, or its last writer went away
    }
  }
}

const StatusInstance* StatusWatch::find(const std::string& name) const {
  auto it = instances_.find(name);
  return it != instances_.end() && it->second.alive ? &it->second : nullptr;
}

void StatusWatch::collect(std::chrono::nanoseconds wait) {
  const auto end = std::chrono::steady_clock::now() + wait;
  auto status_writers = [&] {
    std::size_t n = 0;
    for (const auto& e : graph_.endpoints(runtime::topics::kStatus)) n += e.kind == EndpointKind::kWriter ? 1 : 0;
    return n;
  };
  while (!stop_requested()) {
    poll();
    const auto now = std::chrono::steady_clock::now();
    if (now >= end + wait || (now >= end && writers_heard_.size() >= status_writers())) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

bool StatusWatch::wait_until(const std::function<bool(const std::map<std::string, StatusInstance>&)>& done,
                             std::chrono::nanoseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    poll();
    if (done(instances_)) return true;
    if (stop_requested() || std::chrono::steady_clock::now() >= end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

}  // namespace pliant::topic
